#pragma once
// The OpenCL backend's state, shared by its three files: opencl_backend.cpp (the device, the flat
// lattice and its pool), opencl_bricks.cpp (pools, bricks produced by id, copies) and
// opencl_frame.cpp (a frame in tiles). Internal to host/render.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <deque>
#include <memory>
#include <optional>

#include "host/cl/cl_error.h"
#include "host/cl/host_backed_buffer.h"
#include "host/cl/kernel_path.h"
#include "host/cl/launch.h"
#include "host/cl/program_cache.h"
#include "host/common/error.h"
#include "host/render/brick_pool.h"
#include "host/render/macro_grid.h"
#include "host/render/opencl_backend.h"
#include "host/render/tiles.h"
#include "kernels/shared/brick_source.h"
#include "kernels/shared/macro_grid.h"
#include "kernels/sources.h"

namespace fracvol {
namespace opencl_detail {

using Clock = std::chrono::steady_clock;
inline double secondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

constexpr int kFractalLanes = 16;  // FV_LANES of kernels/fractal.cl
// FV_LATTICE_PAIRS of kernels/fractal.cl: pairs of packets per work-item; more
// pairs, and on AVX2 8 lanes or one packet at a time, were slower (bench/README.md).
constexpr int kFractalPairs = 1;
constexpr int kFractalVoxelsPerItem = 2 * kFractalPairs * kFractalLanes;
// kernels/volume.cl, whose fractal kernels take them (the other kernels there ignore them)
const std::string kVolumeOptions =
    "-DFV_LANES=" + std::to_string(kFractalLanes) + " -DFV_LATTICE_PAIRS=" + std::to_string(kFractalPairs);
// One work-item per group: the kernel is already vectorised by hand (float16
// lanes), and larger groups make PoCL wrap it in work-item loops that ran
// slower in bench/fractal_bench (bench/README.md).
constexpr int kFractalGroup[2] = {1, 1};

inline int roundUp(int n, int m) { return (n + m - 1) / m * m; }


}  // namespace opencl_detail

using opencl_detail::Clock;
using opencl_detail::secondsSince;

// A pool of brick slots on the device (host/render/brick_pool.h).
struct DevicePool {
    BrickLayout layout;
    int slots = 0;
    // On a CPU device the buffers live in host memory of ours (CL_MEM_USE_HOST_PTR), so that
    // readBrickInto copies a slot straight out of it, without a command that would wait for the
    // device's worker threads to finish the tile they render; empty on other devices. Declared
    // before the buffers so that it is freed after them (releasePool also drains the queues).
    std::shared_ptr<cl_util::HostMemory> host_values, host_gradients, host_periods, host_flags;
    cl::Buffer values, gradients, periods, slot_periodic;
};

// What every tile of the frame being rendered reads, and its image buffers.
struct DeviceFrame {
    bool active = false;
    FvRenderParams params{};  // skip_empty off when the frame does not skip (frameOccupancy)
    cl::Kernel kernel;
    cl::Buffer params_buf, lut, palette, occupancy, sub_masks, rgba, depth, counts, status;
    // the page table the last tile read, and the touched flags, sized for its pool's bricks: the
    // frame's (cleared once) and a tile's own (cleared per tile, when it records them)
    cl::Buffer page_table, frame_touched, tile_touched;
    int table_bricks = -1;
    std::vector<int> uploaded_table;
    std::vector<std::uint8_t> touched_union;  // of the tiles that recorded their own
    // tiles enqueued and not yet taken, oldest first; heap-held, the reads write into them
    struct PendingTile {
        Tile tile;
        std::vector<cl_uint> counts;
        std::vector<cl_uchar> touched;
        std::vector<int> page_table;  // the table uploaded for it, when it changed
        bool record = false;
        cl::Event kernel, read;
    };
    std::deque<std::unique_ptr<PendingTile>> pending;
};

struct OpenClBackend::State {
    cl_util::DeviceInfo info;
    cl::Context context;
    cl::CommandQueue queue;
    // kernels/volume.cl (lattice, gradients, bricks, macro cells, kernel path), and the ray caster
    // once per march (FV_MARCH): a render builds only its own
    std::optional<cl_util::ProgramCache> programs;
    std::optional<cl_util::KernelPath> path;  // asked of the device when first needed
    std::array<int, 3> dims{0, 0, 0};
    cl::Buffer values, gradients, periods;  // flat staging lattice, from which the bricks are built
    int brick_size = kDefaultBrickSize, pool_request = 0;
    BrickLayout layout;  // of the lattice's pool, pools[0]
    // pools[0]: the lattice's, built from the flat lattice (every brick resident); the others
    // made by createPool
    std::vector<DevicePool> pools = std::vector<DevicePool>(1);
    // produceFractalBricks' kernels and scratch: made at its first call, grown when a layout needs
    // more, so that producing a few bricks at a time (on demand, a dynamic start) costs launches only
    struct Producer {
        bool made = false;
        cl::Kernel apron, clear, fill, minmax;
        cl::Buffer bricks, slots;                          // one batch's ids and slots
        cl::Buffer apron_values, apron_periods, iterations, cell_minmax;
        std::size_t apron_voxels = 0, apron_bytes = 0, iteration_words = 0, minmax_floats = 0;  // capacities
    } producer;
    // The producer, its scratch holding a batch of `batch` bricks of `apron` apron voxels,
    // `packets` iteration words and `cells` cells each.
    Producer& producerFor(int batch, std::size_t apron, std::size_t packets, std::size_t cells) {
        Producer& p = producer;
        if (!p.made) {
            p.apron = cl::Kernel(volumeProgram(), "fv_fractal_apron");
            p.clear = cl::Kernel(volumeProgram(), "fv_clear_slot_flags");
            p.fill = cl::Kernel(volumeProgram(), "fv_bricks_from_apron");
            p.minmax = cl::Kernel(volumeProgram(), "fv_slot_cells_minmax");
            p.bricks = cl::Buffer(context, CL_MEM_READ_ONLY, batch * sizeof(cl_int));
            p.slots = cl::Buffer(context, CL_MEM_READ_ONLY, batch * sizeof(cl_int));
            p.made = true;
        }
        const auto grow = [&](cl::Buffer& buffer, std::size_t& capacity, std::size_t need, std::size_t bytes_each) {
            if (capacity >= need) return;
            buffer = cl::Buffer(context, CL_MEM_READ_WRITE, need * bytes_each);
            capacity = need;
        };
        grow(p.apron_values, p.apron_voxels, batch * apron, sizeof(float));
        grow(p.apron_periods, p.apron_bytes, batch * apron, 1);
        grow(p.iterations, p.iteration_words, batch * packets, sizeof(cl_uint));
        grow(p.cell_minmax, p.minmax_floats, batch * 2 * cells, sizeof(float));
        return p;
    }
    DeviceFrame frame;
    // Bricks moving to and from other processes (readBrick, writeBrick). Reads go on a queue of
    // their own, so that an owner answering a request does not wait for the tile it is rendering;
    // writes go on `queue` after the tiles before them (the slot may be one a tile still reads),
    // without the host waiting: each keeps its bytes until done.
    std::optional<cl::CommandQueue> transfer_queue;
    struct PendingWrite {
        int pool, slot;
        std::vector<std::uint8_t> bytes;
        cl::Event done;
    };
    std::deque<PendingWrite> writes;
    MacroGrid grid;  // host copy of the lattice's macro min/max; shift -1 after a lattice change

    // Min/max per cell of 1 << shift voxels, computed on the device, read
    // back: 8 bytes per cell, about one byte per voxel for the sub-cells
    // (7 MiB at 192^3; not counted by checkLatticeFitsMemory).
    std::vector<float> minmaxAt(int shift) {
        const auto cells = macroCells(dims, shift);
        std::vector<float> minmax(2 * std::size_t(cells[0]) * cells[1] * cells[2]);
        try {
            cl::Kernel k(volumeProgram(), "fv_macro_minmax_cells");
            cl::Buffer mm(context, CL_MEM_WRITE_ONLY, minmax.size() * sizeof(float));
            cl_util::launch(queue, k, cl::NDRange(cells[0], cells[1], cells[2]), cl::NullRange, values, mm, dims[0],
                            dims[1], dims[2], shift);
            queue.enqueueReadBuffer(mm, CL_TRUE, 0, minmax.size() * sizeof(float), minmax.data());
        } catch (const cl::Error& e) {
            cl_util::rethrow(e, "kernel fv_macro_minmax_cells");
        }
        return minmax;
    }

    // The macro grid (fine cells and their sub-cells), as buildMacroGrid on the host.
    void buildMacroGrid(int shift) {
        if (grid.shift == shift) return;
        grid = assembleMacroGrid(dims, shift, [&](int s) { return minmaxAt(s); });
    }

    DevicePool& pool(int id) {
        if (id < 0 || id >= static_cast<int>(pools.size()) || pools[id].slots == 0)
            throw RuntimeError("brick pool " + std::to_string(id) + " does not exist");
        return pools[id];
    }

    // (Re)builds pool 0 from the staging lattice: all bricks resident. Returns seconds.
    double buildBricks() {
        const auto t0 = Clock::now();
        layout = brickLayout(dims, brick_size);
        DevicePool& p = pools[0];
        p = DevicePool{};
        p.layout = layout;
        p.slots = poolSlots(layout, pool_request);
        std::vector<int> table, slot_brick;
        residentAll(layout, p.slots, table, slot_brick);
        const std::size_t n = std::size_t(p.slots) * layout.slotVoxels();
        try {
            p.values = cl::Buffer(context, CL_MEM_READ_WRITE, n * sizeof(float));
            p.gradients = cl::Buffer(context, CL_MEM_READ_WRITE, n * sizeof(std::uint32_t));
            p.periods = cl::Buffer(context, CL_MEM_READ_WRITE, n + FV_BYTE_GATHER_PAD);
            p.slot_periodic = cl::Buffer(context, CL_MEM_READ_WRITE, std::size_t(p.slots) + FV_BYTE_GATHER_PAD);
        } catch (const cl::Error& e) {
            cl_util::rethrow(e, "allocating the brick pool (" + std::to_string(p.slots) + " slots, " +
                                    formatGiB(poolBytes(layout, p.slots)) + ")");
        }
        try {
            cl::Buffer sb(context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, slot_brick.size() * sizeof(int),
                          slot_brick.data());
            cl::Kernel k(volumeProgram(), "fv_build_bricks");
            const cl_uchar zero = 0;
            queue.enqueueFillBuffer(p.slot_periodic, zero, 0, std::size_t(p.slots) + FV_BYTE_GATHER_PAD);
            queue.enqueueFillBuffer(p.periods, zero, n, FV_BYTE_GATHER_PAD);
            const int e = shared::fv_slot_edge(layout.shift);
            cl_util::launch(queue, k, cl::NDRange(std::size_t(e) * e, std::size_t(p.slots)), cl::NullRange, values,
                            gradients, periods, dims[0], dims[1], dims[2], layout.shift, sb, p.slots, p.values,
                            p.gradients, p.periods, p.slot_periodic);
            queue.finish();
        } catch (const cl::Error& e) {
            cl_util::rethrow(e, "kernel fv_build_bricks");
        }
        return secondsSince(t0);
    }

    cl_util::KernelPath kernelPath() {
        if (!path) path = cl_util::runKernelPathProbe(context, queue, volumeProgram());
        return *path;
    }

    cl::Program& volumeProgram() { return programs->get(kernels::kvolumeSource, "volume.cl", opencl_detail::kVolumeOptions); }
    cl::Program& raycastProgram(int march) {
        return programs->get(kernels::kraycastSource, "raycast.cl", "-DFV_MARCH=" + std::to_string(march));
    }

    void allocate(const std::array<int, 3>& d) {
        checkLatticeFitsMemory(d, info.global_mem_bytes, info.max_alloc_bytes, info.name, brick_size);
        const std::size_t voxels = std::size_t(d[0]) * d[1] * d[2];
        if (dims == d) return;
        try {
            values = cl::Buffer(context, CL_MEM_READ_WRITE, voxels * sizeof(float));
            gradients = cl::Buffer(context, CL_MEM_READ_WRITE, voxels * sizeof(float4));
            periods = cl::Buffer(context, CL_MEM_READ_WRITE, voxels);
        } catch (const cl::Error& e) {
            cl_util::rethrow(e, "allocating the lattice buffers (" + formatGiB(voxels * kBytesPerVoxel) + ")");
        }
        dims = d;
    }

    double computeGradients() {
        grid.shift = -1;  // the values changed
        const auto t0 = Clock::now();
        try {
            cl::Kernel k(volumeProgram(), "fv_voxel_gradients");
            cl_util::launch(queue, k, cl::NDRange(dims[0], dims[1], dims[2]), cl::NullRange, values, gradients, dims[0],
                            dims[1], dims[2]);
            queue.finish();
        } catch (const cl::Error& e) {
            cl_util::rethrow(e, "kernel fv_voxel_gradients");
        }
        return secondsSince(t0);
    }
};


}  // namespace fracvol
