#include "host/cl/host_backed_buffer.h"

#include <sys/mman.h>

#include <string>

#include "host/common/error.h"

namespace fracvol::cl_util {

cl::Buffer hostBackedBuffer(const cl::Context& context, std::size_t bytes, bool in_host_memory,
                            std::shared_ptr<HostMemory>& holder) {
    if (!in_host_memory) return cl::Buffer(context, CL_MEM_READ_WRITE, bytes);
    constexpr std::size_t kPage = 2 << 20;
    holder = std::make_shared<HostMemory>();
    const std::size_t rounded = (bytes + kPage - 1) / kPage * kPage;
    holder->p = std::aligned_alloc(kPage, rounded);
    if (!holder->p)
        throw RuntimeError("out of host memory for a buffer of " + std::to_string(bytes >> 20) + " MiB");
    madvise(holder->p, rounded, MADV_HUGEPAGE);  // advice: failure is harmless
    return cl::Buffer(context, CL_MEM_READ_WRITE | CL_MEM_USE_HOST_PTR, bytes, holder->p);
}

}  // namespace fracvol::cl_util
