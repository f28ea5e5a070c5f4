#pragma once
// Kernel arguments set from one typed parameter list, in the order the
// kernel declares them: each launch wrapper (host/render/opencl_kernels.h)
// names its parameters once, so there is no setArg(a++) list to drift from
// the kernel's signature.
#include <string>

#include "host/cl/cl_error.h"
#include "host/cl/cl_include.h"

namespace fracvol::cl_util {

template <typename... Args>
void setKernelArgs(cl::Kernel& kernel, const Args&... args) {
    cl_uint index = 0;
    (kernel.setArg(index++, args), ...);
}

// Sets the arguments and enqueues `global` work-items in groups of `local`;
// an OpenCL failure names the kernel.
template <typename... Args>
void launch(cl::CommandQueue& queue, cl::Kernel& kernel, const cl::NDRange& global, const cl::NDRange& local,
            const Args&... args) {
    try {
        setKernelArgs(kernel, args...);
        queue.enqueueNDRangeKernel(kernel, cl::NullRange, global, local);
    } catch (const cl::Error& e) {
        rethrow(e, "kernel " + kernel.getInfo<CL_KERNEL_FUNCTION_NAME>());
    }
}

}  // namespace fracvol::cl_util
