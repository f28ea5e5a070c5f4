#pragma once
#include <string>

#include "host/cl/cl_include.h"

namespace fracvol::cl_util {

// "CL_OUT_OF_RESOURCES" for -5; "CL_UNKNOWN_ERROR(-1234)" for codes we do not know.
std::string clErrorName(int code);

// Message for a failed OpenCL call: the call, the symbolic error and what we were doing.
std::string describe(const cl::Error& e, const std::string& context);

// Throws RuntimeError, or InputError for the out-of-memory family when the
// caller says an allocation size came from user input.
[[noreturn]] void rethrow(const cl::Error& e, const std::string& context);

}  // namespace fracvol::cl_util
