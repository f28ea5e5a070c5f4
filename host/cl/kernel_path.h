#pragma once
// Which ISA-specific branches of the kernels a device's compiler takes
// (FV_KERNEL_PATH in kernels/shared/interop.h), asked of the device itself.
#include <string>

#include "host/cl/cl_include.h"

namespace fracvol::cl_util {

enum class KernelPath { portable = 0, avx2 = 1, avx512 = 2 };

// "portable", "avx2", "avx512".
const char* kernelPathName(KernelPath path);

// Builds kernels/kernel_path.cl for `device` with the same extra options as
// every other program and runs it. Throws RuntimeError as buildProgram does.
KernelPath queryKernelPath(const cl::Context& context, const cl::Device& device,
                           const std::string& extra_options = {});

// Runs fv_kernel_path of a program that holds it (kernel_path.cl, volume.cl) on `queue`.
KernelPath runKernelPathProbe(const cl::Context& context, const cl::CommandQueue& queue, const cl::Program& program);

}  // namespace fracvol::cl_util
