#pragma once
// Large buffers of a CPU device in host memory of ours: 2 MiB aligned and advised as huge pages.
// A brick pool is touched slot by slot as bricks arrive, and in a virtual machine each first touch
// of a 4 KiB page costs microseconds (and the ray casters' gathers over a pool of a GiB miss the
// TLB far less often in 2 MiB pages).
#include <cstddef>
#include <cstdlib>
#include <memory>

#include "host/cl/cl_include.h"

namespace fracvol::cl_util {

struct HostMemory {
    void* p = nullptr;
    ~HostMemory() { std::free(p); }
};

// A read-write buffer of `bytes`: on a CPU device (`in_host_memory`) over memory that `holder`
// then owns (it must outlive the buffer's use), else an ordinary device buffer. RuntimeError
// when the host memory cannot be had; cl::Error from the buffer's creation.
cl::Buffer hostBackedBuffer(const cl::Context& context, std::size_t bytes, bool in_host_memory,
                            std::shared_ptr<HostMemory>& holder);

}  // namespace fracvol::cl_util
