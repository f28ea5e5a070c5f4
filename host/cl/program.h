#pragma once
// Building embedded kernel sources.
#include <string>

#include "host/cl/cl_include.h"

namespace fracvol::cl_util {

// Every program is OpenCL C 1.2; `extra` adds defines.
std::string buildOptions(const std::string& extra = {});

// "'NAME' (OpenCL VERSION, driver VERSION)": the device and its compiler
// target as the driver names them (PoCL's version string carries the target).
std::string describeDevice(const cl::Device& device);

// Builds `source` for `device`. A compile failure throws RuntimeError with the
// program name, the device and its target, the options, the whole build log
// and a hint.
cl::Program buildProgram(const cl::Context& context, const cl::Device& device, const char* source,
                         const std::string& name, const std::string& extra_options = {});

}  // namespace fracvol::cl_util
