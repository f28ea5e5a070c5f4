#pragma once
// The Khronos C++ bindings, pinned to OpenCL 1.2 so the code runs on any
// OpenCL 1.2+ device (PoCL, vendor GPU drivers). Exceptions are on: every
// failing call throws cl::Error, which callers turn into RuntimeError with
// the symbolic error name (see cl_error.h).
#define CL_HPP_TARGET_OPENCL_VERSION 120
#define CL_HPP_MINIMUM_OPENCL_VERSION 120
#define CL_HPP_ENABLE_EXCEPTIONS
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wignored-attributes"
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"
#include <CL/opencl.hpp>
#pragma GCC diagnostic pop
