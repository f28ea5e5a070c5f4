#pragma once
// Building embedded kernel sources.
#include <string>

#include "host/cl/cl_include.h"

namespace fracvol::cl_util {

// Every program is OpenCL C 1.2 with warnings as errors; `extra` adds defines.
std::string buildOptions(const std::string& extra = {});

// Builds `source` for `device`. A compile failure throws RuntimeError with the
// program name, the options and the whole build log.
cl::Program buildProgram(const cl::Context& context, const cl::Device& device, const char* source,
                         const std::string& name, const std::string& extra_options = {});

}  // namespace fracvol::cl_util
