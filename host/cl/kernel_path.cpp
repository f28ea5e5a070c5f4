#include "host/cl/kernel_path.h"

#include "host/cl/cl_error.h"
#include "host/cl/program.h"
#include "host/common/error.h"
#include "kernels/sources.h"

namespace fracvol::cl_util {

const char* kernelPathName(KernelPath path) {
    switch (path) {
        case KernelPath::portable: return "portable";
        case KernelPath::avx2: return "avx2";
        case KernelPath::avx512: return "avx512";
    }
    return "unknown";
}

KernelPath queryKernelPath(const cl::Context& context, const cl::Device& device, const std::string& extra_options) {
    cl::Program program = buildProgram(context, device, kernels::kkernel_pathSource, "kernel_path.cl", extra_options);
    cl::CommandQueue queue;
    try {
        queue = cl::CommandQueue(context, device);
    } catch (const cl::Error& e) {
        rethrow(e, "creating a queue for the kernel-path probe");
    }
    return runKernelPathProbe(context, queue, program);
}

KernelPath runKernelPathProbe(const cl::Context& context, const cl::CommandQueue& queue, const cl::Program& program) {
    cl_uint path = 0;
    try {
        cl::Kernel k(program, "fv_kernel_path");
        cl::Buffer out(context, CL_MEM_WRITE_ONLY, sizeof path);
        k.setArg(0, out);
        queue.enqueueNDRangeKernel(k, cl::NullRange, cl::NDRange(1), cl::NDRange(1));
        queue.enqueueReadBuffer(out, CL_TRUE, 0, sizeof path, &path);
    } catch (const cl::Error& e) {
        rethrow(e, "kernel fv_kernel_path");
    }
    if (path > cl_uint(KernelPath::avx512))
        throw RuntimeError("kernel fv_kernel_path reported an unknown kernel path " + std::to_string(path));
    return KernelPath(path);
}

}  // namespace fracvol::cl_util
