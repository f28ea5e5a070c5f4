#include "host/render/opencl_backend.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <deque>
#include <optional>

#include "host/cl/cl_error.h"
#include "host/cl/kernel_path.h"
#include "host/cl/launch.h"
#include "host/cl/program_cache.h"
#include "host/common/error.h"
#include "host/render/brick_pool.h"
#include "host/render/macro_grid.h"
#include "host/render/tiles.h"
#include "kernels/shared/brick_source.h"
#include "kernels/shared/macro_grid.h"
#include "kernels/sources.h"

namespace fracvol {
namespace {

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

constexpr int kFractalLanes = 16;  // FV_LANES of kernels/fractal.cl
// FV_LATTICE_PAIRS of kernels/fractal.cl: pairs of packets per work-item;
// 4 pairs (a work-item per 128 voxels) took 46 ms against 42 for 1 pair. On
// AVX2, 8 lanes and one packet at a time were measured too, and were slower
// (bench/README.md).
constexpr int kFractalPairs = 1;
constexpr int kFractalVoxelsPerItem = 2 * kFractalPairs * kFractalLanes;
// kernels/volume.cl, whose fractal kernels take them (the other kernels there ignore them)
const std::string kVolumeOptions =
    "-DFV_LANES=" + std::to_string(kFractalLanes) + " -DFV_LATTICE_PAIRS=" + std::to_string(kFractalPairs);
// One work-item per group: the kernel is already vectorised by hand (float16
// lanes), and larger groups make PoCL wrap it in work-item loops that ran
// slower in bench/fractal_bench (812 vs 578 M iterations/s at 4x16).
constexpr int kFractalGroup[2] = {1, 1};

int roundUp(int n, int m) { return (n + m - 1) / m * m; }


}  // namespace


// A pool of brick slots on the device (host/render/brick_pool.h).
struct DevicePool {
    BrickLayout layout;
    int slots = 0;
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
    cl::Buffer apron_values, apron_periods;  // produceFractalBricks' scratch
    std::size_t apron_capacity = 0;          // voxels
    DeviceFrame frame;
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

    cl::Program& volumeProgram() { return programs->get(kernels::kvolumeSource, "volume.cl", kVolumeOptions); }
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

OpenClBackend::OpenClBackend(const std::string& device_selector, const std::string& extra_build_options)
    : s_(std::make_unique<State>()) {
    s_->info = cl_util::selectDevice(device_selector);
    cl_util::requireDeviceCanRunKernels(s_->info);
    try {
        s_->context = cl::Context(s_->info.device);
        // profiling: a tile's kernel time without waiting for it (tiles are enqueued back to back)
        s_->queue = cl::CommandQueue(s_->context, s_->info.device, CL_QUEUE_PROFILING_ENABLE);
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "creating a context and queue on " + s_->info.name);
    }
    s_->programs.emplace(s_->context, s_->info.device, extra_build_options);
}

OpenClBackend::~OpenClBackend() = default;

void OpenClBackend::checkLatticeFits(const std::array<int, 3>& dims) const {
    checkLatticeFitsMemory(dims, s_->info.global_mem_bytes, s_->info.max_alloc_bytes, "device " + s_->info.name,
                           s_->brick_size);
}

void OpenClBackend::configureBricks(int brick_size, int pool_slots) {
    brickShift(brick_size);  // validates
    if (pool_slots < 0) throw InputError("brick pool slots " + std::to_string(pool_slots) + ": expected >= 0");
    if (s_->dims[0] != 0) {
        // refused before anything changes
        checkLatticeFitsMemory(s_->dims, s_->info.global_mem_bytes, s_->info.max_alloc_bytes,
                               "device " + s_->info.name, brick_size);
        poolSlots(brickLayout(s_->dims, brick_size), pool_slots);
    }
    s_->brick_size = brick_size;
    s_->pool_request = pool_slots;
    if (s_->dims[0] != 0) s_->buildBricks();
}

std::string OpenClBackend::kernelPath() { return cl_util::kernelPathName(s_->kernelPath()); }
double OpenClBackend::kernelBuildSeconds() const { return s_->programs->buildSeconds(); }

std::string OpenClBackend::deviceName() const { return s_->info.platform + " / " + s_->info.name; }
const cl_util::DeviceInfo& OpenClBackend::device() const { return s_->info; }

LatticeStats OpenClBackend::generateFractal(const FvFractalParams& p, const ProgressFn& progress) {
    s_->allocate({p.dims_x, p.dims_y, p.dims_z});
    cl::Program& program = s_->volumeProgram();
    const int packets = (p.dims_x + kFractalVoxelsPerItem - 1) / kFractalVoxelsPerItem;  // work-items along x
    const std::size_t items = std::size_t(packets) * p.dims_y * p.dims_z;
    LatticeStats stats;
    stats.voxels = std::uint64_t(p.dims_x) * p.dims_y * p.dims_z;
    try {
        cl::Kernel k(program, "fv_fractal_lattice");
        cl::Buffer params(s_->context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof p,
                          const_cast<FvFractalParams*>(&p));
        cl::Buffer iterations(s_->context, CL_MEM_WRITE_ONLY, items * sizeof(cl_uint));
        s_->queue.finish();
        const auto t0 = Clock::now();
        // in z slabs, so that a long generation shows progress
        const int slab = std::max(1, p.dims_z / 16);
        for (int z0 = 0; z0 < p.dims_z; z0 += slab) {
            const int nz = std::min(slab, p.dims_z - z0);
            cl_util::launch(s_->queue, k,
                            cl::NDRange(roundUp(packets, kFractalGroup[0]), roundUp(p.dims_y, kFractalGroup[1]), nz),
                            cl::NDRange(kFractalGroup[0], kFractalGroup[1], 1), params, s_->values, s_->periods,
                            iterations, z0);
            if (progress) {
                s_->queue.finish();
                progress(double(z0 + nz) / p.dims_z);
            }
        }
        s_->queue.finish();
        stats.seconds = secondsSince(t0);
        std::vector<cl_uint> its(items);
        s_->queue.enqueueReadBuffer(iterations, CL_TRUE, 0, items * sizeof(cl_uint), its.data());
        for (auto v : its) stats.iterations += v;
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "kernel fv_fractal_lattice");
    }
    stats.gradient_seconds = s_->computeGradients();
    stats.brick_seconds = s_->buildBricks();
    return stats;
}

RenderBackend::PointResults OpenClBackend::evaluateFractal(const FvFractalParams& p,
                                                          const std::vector<float4>& points) {
    PointResults r;
    const int count = static_cast<int>(points.size());
    if (count == 0) return r;
    r.values.resize(count);
    r.periods.resize(count);
    r.iterations.resize(count);
    try {
        cl::Kernel k(s_->volumeProgram(), "fv_fractal_points");
        auto& ctx = s_->context;
        cl::Buffer params(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof p, const_cast<FvFractalParams*>(&p));
        cl::Buffer pts(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, points.size() * sizeof(float4),
                       const_cast<float4*>(points.data()));
        cl::Buffer vals(ctx, CL_MEM_WRITE_ONLY, count * sizeof(float));
        cl::Buffer pers(ctx, CL_MEM_WRITE_ONLY, count * sizeof(int));
        cl::Buffer its(ctx, CL_MEM_WRITE_ONLY, count * sizeof(int));
        cl_util::launch(s_->queue, k, cl::NDRange((count + kFractalLanes - 1) / kFractalLanes), cl::NullRange, params,
                        pts, count, vals, pers, its);
        s_->queue.enqueueReadBuffer(vals, CL_FALSE, 0, count * sizeof(float), r.values.data());
        s_->queue.enqueueReadBuffer(pers, CL_FALSE, 0, count * sizeof(int), r.periods.data());
        s_->queue.enqueueReadBuffer(its, CL_TRUE, 0, count * sizeof(int), r.iterations.data());
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "kernel fv_fractal_points");
    }
    return r;
}

void OpenClBackend::setLattice(const HostLattice& lattice) {
    const std::size_t voxels = std::size_t(lattice.dims[0]) * lattice.dims[1] * lattice.dims[2];
    if (lattice.values.size() != voxels || lattice.periods.size() != voxels)
        throw RuntimeError("setLattice: value/period arrays do not match the lattice dimensions");
    s_->allocate(lattice.dims);
    try {
        s_->queue.enqueueWriteBuffer(s_->values, CL_TRUE, 0, voxels * sizeof(float), lattice.values.data());
        s_->queue.enqueueWriteBuffer(s_->periods, CL_TRUE, 0, voxels, lattice.periods.data());
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "uploading the lattice");
    }
    s_->computeGradients();
    s_->buildBricks();
}

HostLattice OpenClBackend::readLattice() {
    HostLattice l;
    l.dims = s_->dims;
    const std::size_t voxels = std::size_t(l.dims[0]) * l.dims[1] * l.dims[2];
    l.values.resize(voxels);
    l.periods.resize(voxels);
    l.gradients.resize(voxels);
    try {
        s_->queue.enqueueReadBuffer(s_->values, CL_TRUE, 0, voxels * sizeof(float), l.values.data());
        s_->queue.enqueueReadBuffer(s_->periods, CL_TRUE, 0, voxels, l.periods.data());
        s_->queue.enqueueReadBuffer(s_->gradients, CL_TRUE, 0, voxels * sizeof(float4), l.gradients.data());
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "reading the lattice back");
    }
    return l;
}

namespace {
// A batch of bricks produced at once: enough work-items to fill the device, little scratch memory
// (an apron block of bricks of 32 is 210 KiB).
constexpr int kProduceBatch = 32;
}  // namespace

int OpenClBackend::createPool(const BrickLayout& layout, int slots) {
    checkSlotIndexing(layout, slots);
    DevicePool pool;
    pool.layout = layout;
    pool.slots = slots;
    const std::size_t n = std::size_t(slots) * layout.slotVoxels();
    try {
        pool.values = cl::Buffer(s_->context, CL_MEM_READ_WRITE, n * sizeof(float));
        pool.gradients = cl::Buffer(s_->context, CL_MEM_READ_WRITE, n * sizeof(std::uint32_t));
        pool.periods = cl::Buffer(s_->context, CL_MEM_READ_WRITE, n + FV_BYTE_GATHER_PAD);
        pool.slot_periodic = cl::Buffer(s_->context, CL_MEM_READ_WRITE, std::size_t(slots) + FV_BYTE_GATHER_PAD);
        const cl_uchar zero = 0;
        s_->queue.enqueueFillBuffer(pool.slot_periodic, zero, 0, std::size_t(slots) + FV_BYTE_GATHER_PAD);
        s_->queue.enqueueFillBuffer(pool.periods, zero, n, FV_BYTE_GATHER_PAD);
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "allocating a brick pool (" + std::to_string(slots) + " slots, " +
                                formatGiB(poolBytes(layout, slots)) + ")");
    }
    s_->pools.push_back(std::move(pool));
    return static_cast<int>(s_->pools.size()) - 1;
}

void OpenClBackend::releasePool(int id) {
    if (id == 0) throw RuntimeError("releasePool: pool 0 is the lattice's");
    s_->pool(id) = DevicePool{};
}

ProducedBricks OpenClBackend::produceFractalBricks(const FvFractalParams& p, int pool_id,
                                                   const std::vector<BrickPlacement>& placements, int cell_shift) {
    DevicePool& target = s_->pool(pool_id);
    const BrickLayout& layout = target.layout;
    if (cell_shift < 1 || cell_shift > layout.shift)
        throw RuntimeError("produceFractalBricks: cell shift " + std::to_string(cell_shift) + " outside [1, " +
                           std::to_string(layout.shift) + "]");
    ProducedBricks out;
    const int per = shared::fv_brick_cells_along(layout.shift, cell_shift);
    const std::size_t cells = std::size_t(per) * per * per;
    out.cell_minmax.resize(2 * cells * placements.size());
    if (placements.empty()) return out;
    const int apron = shared::fv_apron_voxels(layout.shift);
    const int packets = (apron + kFractalLanes - 1) / kFractalLanes;
    const int e = shared::fv_slot_edge(layout.shift);
    auto& q = s_->queue;
    try {
        const std::size_t scratch = std::size_t(kProduceBatch) * apron;
        if (s_->apron_capacity < scratch) {
            s_->apron_values = cl::Buffer(s_->context, CL_MEM_READ_WRITE, scratch * sizeof(float));
            s_->apron_periods = cl::Buffer(s_->context, CL_MEM_READ_WRITE, scratch);
            s_->apron_capacity = scratch;
        }
        cl::Buffer params(s_->context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof p, const_cast<FvFractalParams*>(&p));
        cl::Buffer bricks(s_->context, CL_MEM_READ_ONLY, kProduceBatch * sizeof(cl_int));
        cl::Buffer slots(s_->context, CL_MEM_READ_ONLY, kProduceBatch * sizeof(cl_int));
        cl::Buffer iterations(s_->context, CL_MEM_WRITE_ONLY, std::size_t(kProduceBatch) * packets * sizeof(cl_uint));
        cl::Buffer minmax(s_->context, CL_MEM_WRITE_ONLY, std::size_t(kProduceBatch) * 2 * cells * sizeof(float));
        cl::Kernel apron_kernel(s_->volumeProgram(), "fv_fractal_apron");
        cl::Kernel clear_kernel(s_->volumeProgram(), "fv_clear_slot_flags");
        cl::Kernel fill_kernel(s_->volumeProgram(), "fv_bricks_from_apron");
        cl::Kernel minmax_kernel(s_->volumeProgram(), "fv_slot_cells_minmax");
        std::vector<cl_uint> its(std::size_t(kProduceBatch) * packets);
        q.finish();
        const auto t0 = Clock::now();
        for (std::size_t first = 0; first < placements.size(); first += kProduceBatch) {
            const int count = static_cast<int>(std::min<std::size_t>(kProduceBatch, placements.size() - first));
            std::vector<cl_int> b(count), sl(count);
            for (int k = 0; k < count; ++k) {
                const BrickPlacement& pl = placements[first + k];
                if (pl.brick < 0 || pl.brick >= layout.count() || pl.slot < 0 || pl.slot >= target.slots)
                    throw RuntimeError("produceFractalBricks: brick " + std::to_string(pl.brick) + " in slot " +
                                       std::to_string(pl.slot) + " is outside the pool");
                b[k] = pl.brick;
                sl[k] = pl.slot;
            }
            q.enqueueWriteBuffer(bricks, CL_FALSE, 0, count * sizeof(cl_int), b.data());
            q.enqueueWriteBuffer(slots, CL_FALSE, 0, count * sizeof(cl_int), sl.data());
            cl_util::launch(q, apron_kernel, cl::NDRange(packets, count), cl::NDRange(1, 1), params, bricks, count,
                            layout.shift, s_->apron_values, s_->apron_periods, iterations);
            cl_util::launch(q, clear_kernel, cl::NDRange(count), cl::NullRange, slots, count, target.slot_periodic);
            cl_util::launch(q, fill_kernel, cl::NDRange(std::size_t(e) * e, count), cl::NullRange,
                            s_->apron_values, s_->apron_periods, layout.dims[0], layout.dims[1], layout.dims[2],
                            layout.shift, bricks, slots, count, target.values, target.gradients, target.periods,
                            target.slot_periodic);
            cl_util::launch(q, minmax_kernel, cl::NDRange(cells, count), cl::NullRange, target.values,
                            layout.dims[0], layout.dims[1], layout.dims[2], layout.shift, bricks, slots, count,
                            cell_shift, minmax);
            q.enqueueReadBuffer(minmax, CL_FALSE, 0, 2 * cells * count * sizeof(float),
                                out.cell_minmax.data() + 2 * cells * first);
            q.enqueueReadBuffer(iterations, CL_TRUE, 0, std::size_t(count) * packets * sizeof(cl_uint), its.data());
            for (int k = 0; k < count; ++k) {
                std::uint64_t brick = 0;
                for (int i = 0; i < packets; ++i) brick += its[std::size_t(k) * packets + i];
                out.brick_iterations.push_back(brick);
                out.iterations += brick;
            }
        }
        out.seconds = secondsSince(t0);
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "producing fractal bricks");
    }
    return out;
}

void OpenClBackend::copyBrick(int from_pool, int from_slot, int to_pool, int to_slot) {
    DevicePool& a = s_->pool(from_pool);
    DevicePool& b = s_->pool(to_pool);
    if (a.layout.shift != b.layout.shift || a.layout.dims != b.layout.dims)
        throw RuntimeError("copyBrick: the pools hold bricks of different layouts");
    if (from_slot < 0 || from_slot >= a.slots || to_slot < 0 || to_slot >= b.slots)
        throw RuntimeError("copyBrick: slot outside its pool");
    const std::size_t v = a.layout.slotVoxels();
    try {
        auto& q = s_->queue;
        q.enqueueCopyBuffer(a.values, b.values, from_slot * v * sizeof(float), to_slot * v * sizeof(float),
                            v * sizeof(float));
        q.enqueueCopyBuffer(a.gradients, b.gradients, from_slot * v * sizeof(std::uint32_t),
                            to_slot * v * sizeof(std::uint32_t), v * sizeof(std::uint32_t));
        q.enqueueCopyBuffer(a.periods, b.periods, from_slot * v, to_slot * v, v);
        q.enqueueCopyBuffer(a.slot_periodic, b.slot_periodic, from_slot, to_slot, 1);
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "copying a brick between pools");
    }
}

MacroGrid& OpenClBackend::latticeMacroGrid(int shift) {
    if (s_->dims[0] == 0) throw RuntimeError("render: no lattice has been generated or set");
    s_->buildMacroGrid(shift);
    return s_->grid;
}

int OpenClBackend::brickSize() const { return s_->brick_size; }
RenderBackend::Memory OpenClBackend::memory() const {
    return {s_->info.global_mem_bytes, s_->info.max_alloc_bytes, "device " + s_->info.name};
}

void OpenClBackend::prepareKernels(const FvRenderParams& p) {
    s_->volumeProgram();
    s_->raycastProgram(shared::fv_march_of(&p));
}

void OpenClBackend::beginFrame(const FvRenderParams& p, const std::vector<FvLutEntry>& lut,
                               const std::vector<float4>& palette, const FrameSkipping& skipping) {
    DeviceFrame& f = s_->frame;
    f = DeviceFrame{};
    f.params = p;
    f.params.skip_empty = skipping.occupancy.empty() ? 0 : p.skip_empty;  // frameOccupancy: nothing to skip
    const std::size_t pixels = std::size_t(p.width) * p.height;
    auto& ctx = s_->context;
    try {
        f.kernel = cl::Kernel(s_->raycastProgram(shared::fv_march_of(&p)), "fv_render");
        std::vector<std::uint8_t> occupancy = skipping.occupancy.empty() ? std::vector<std::uint8_t>(1, 1)
                                                                         : skipping.occupancy;
        std::vector<std::uint32_t> sub_masks = skipping.sub_masks;  // read when fv_sub_bits > 0
        occupancy.resize(occupancy.size() + FV_BYTE_GATHER_PAD, 0);
        sub_masks.resize(sub_masks.size() + FV_SUB_MASK_WORDS, 0);  // no empty buffer; pairs gathered
        f.occupancy = cl::Buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, occupancy.size(), occupancy.data());
        f.sub_masks = cl::Buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR,
                                 sub_masks.size() * sizeof(std::uint32_t), sub_masks.data());
        f.params_buf = cl::Buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof f.params, &f.params);
        std::vector<std::uint32_t> lut_words = packLut(lut);
        f.lut = cl::Buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, lut_words.size() * sizeof(std::uint32_t),
                           lut_words.data());
        std::vector<float4> pal = palette.empty() ? std::vector<float4>(1) : palette;  // a valid buffer
        f.palette = cl::Buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, pal.size() * sizeof(float4), pal.data());
        f.rgba = cl::Buffer(ctx, CL_MEM_WRITE_ONLY, pixels * sizeof(float4));
        f.depth = cl::Buffer(ctx, CL_MEM_WRITE_ONLY, pixels * sizeof(float));
        f.counts = cl::Buffer(ctx, CL_MEM_WRITE_ONLY, 3 * pixels * sizeof(cl_uint));
        f.status = cl::Buffer(ctx, CL_MEM_READ_WRITE, sizeof(cl_uint));
        const cl_uint zero = 0;
        s_->queue.enqueueFillBuffer(f.status, zero, 0, sizeof zero);
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "setting up the frame's buffers");
    }
    f.active = true;
}

void OpenClBackend::enqueueTile(const Tile& tile, int pool_id, const std::vector<int>& page_table,
                                bool record_touched) {
    DeviceFrame& f = s_->frame;
    if (!f.active) throw RuntimeError("enqueueTile: no frame has begun");
    DevicePool& src = s_->pool(pool_id);
    const int count = src.layout.count();
    if (static_cast<int>(page_table.size()) != count)
        throw RuntimeError("enqueueTile: a page table of " + std::to_string(page_table.size()) + " entries for " +
                           std::to_string(count) + " bricks");
    auto t = std::make_unique<DeviceFrame::PendingTile>();
    t->tile = tile;
    t->record = record_touched;
    t->counts.resize(3 * std::size_t(tile.width) * tile.height);
    auto& q = s_->queue;
    const cl_uchar zero_byte = 0;
    try {
        if (f.table_bricks != count) {
            if (f.table_bricks >= 0) throw RuntimeError("enqueueTile: pools of different layouts in one frame");
            f.page_table = cl::Buffer(s_->context, CL_MEM_READ_ONLY, std::size_t(count) * sizeof(cl_int));
            f.frame_touched = cl::Buffer(s_->context, CL_MEM_READ_WRITE, std::size_t(count));
            f.tile_touched = cl::Buffer(s_->context, CL_MEM_READ_WRITE, std::size_t(count));
            q.enqueueFillBuffer(f.frame_touched, zero_byte, 0, std::size_t(count));
            f.touched_union.assign(std::size_t(count), 0);
            f.table_bricks = count;
            f.uploaded_table.clear();
        }
        if (f.uploaded_table != page_table) {
            // blocking: the next change must not overwrite what the queue has yet to read
            q.enqueueWriteBuffer(f.page_table, CL_TRUE, 0, std::size_t(count) * sizeof(cl_int), page_table.data());
            f.uploaded_table = page_table;
        }
        if (record_touched) q.enqueueFillBuffer(f.tile_touched, zero_byte, 0, std::size_t(count));
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "uploading a tile's page table");
    }
    // one work-item per block of pixels (a packet of rays)
    try {
        cl_util::setKernelArgs(f.kernel, f.params_buf, f.lut, f.palette, src.values, src.gradients, src.periods,
                               src.slot_periodic, f.page_table, src.layout.shift,
                               record_touched ? f.tile_touched : f.frame_touched, f.status, f.occupancy, f.sub_masks,
                               f.rgba, f.depth, f.counts, tile.x, tile.y, tile.width, tile.height);
        q.enqueueNDRangeKernel(f.kernel, cl::NullRange,
                               cl::NDRange((tile.width + FV_PACKET_W - 1) / FV_PACKET_W,
                                           (tile.height + FV_PACKET_H - 1) / FV_PACKET_H),
                               cl::NDRange(1, 1), nullptr, &t->kernel);
        const std::size_t pixel_bytes = 3 * sizeof(cl_uint);
        q.enqueueReadBufferRect(f.counts, CL_FALSE, {tile.x * pixel_bytes, std::size_t(tile.y), 0}, {0, 0, 0},
                                {tile.width * pixel_bytes, std::size_t(tile.height), 1},
                                std::size_t(f.params.width) * pixel_bytes, 0, tile.width * pixel_bytes, 0,
                                t->counts.data(), nullptr, &t->read);
        if (record_touched) {
            t->touched.resize(std::size_t(count));
            q.enqueueReadBuffer(f.tile_touched, CL_TRUE, 0, t->touched.size(), t->touched.data());
        }
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "kernel fv_render");
    }
    f.pending.push_back(std::move(t));
}

TileCounts OpenClBackend::takeTile() {
    DeviceFrame& f = s_->frame;
    if (f.pending.empty()) throw RuntimeError("takeTile: no tile is pending");
    std::unique_ptr<DeviceFrame::PendingTile> t = std::move(f.pending.front());
    f.pending.pop_front();
    TileCounts out;
    try {
        t->read.wait();
        out.seconds = double(t->kernel.getProfilingInfo<CL_PROFILING_COMMAND_END>() -
                             t->kernel.getProfilingInfo<CL_PROFILING_COMMAND_START>()) * 1e-9;
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "kernel fv_render");
    }
    for (std::size_t i = 0; i < t->counts.size(); i += 3) {
        out.samples += t->counts[i + 0];
        out.skipped += t->counts[i + 1];
        out.cells += t->counts[i + 2];
    }
    if (t->record)
        for (int b = 0; b < static_cast<int>(t->touched.size()); ++b)
            if (t->touched[b]) {
                out.touched.push_back(b);
                f.touched_union[b] = 1;
            }
    return out;
}

std::uint64_t OpenClBackend::finishFrame(Image& out) {
    DeviceFrame& f = s_->frame;
    if (!f.active) throw RuntimeError("finishFrame: no frame has begun");
    if (!f.pending.empty()) throw RuntimeError("finishFrame: tiles are pending (takeTile)");
    const std::size_t pixels = std::size_t(f.params.width) * f.params.height;
    std::vector<float4> rgba(pixels);
    std::vector<float> depth(pixels);
    std::vector<std::uint8_t> touched(f.touched_union.size());
    cl_uint status = 0;
    try {
        s_->queue.enqueueReadBuffer(f.rgba, CL_FALSE, 0, pixels * sizeof(float4), rgba.data());
        s_->queue.enqueueReadBuffer(f.depth, CL_FALSE, 0, pixels * sizeof(float), depth.data());
        if (!touched.empty()) s_->queue.enqueueReadBuffer(f.frame_touched, CL_FALSE, 0, touched.size(), touched.data());
        s_->queue.enqueueReadBuffer(f.status, CL_TRUE, 0, sizeof status, &status);
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "reading the frame back");
    }
    if (status & FV_STATUS_BRICK_MISSING)
        throw RuntimeError("render: the ray caster met a brick that is not resident (page table -1)");
    if (status & FV_STATUS_WRONG_MARCH)
        throw RuntimeError("render: the ray caster was built for another march than the frame's (FV_MARCH)");
    std::uint64_t bricks_touched = 0;
    for (std::size_t b = 0; b < touched.size(); ++b) bricks_touched += (touched[b] | f.touched_union[b]) ? 1 : 0;
    out.width = f.params.width;
    out.height = f.params.height;
    out.rgba.resize(pixels * 4);
    for (std::size_t i = 0; i < pixels; ++i) {
        out.rgba[4 * i + 0] = rgba[i].x;
        out.rgba[4 * i + 1] = rgba[i].y;
        out.rgba[4 * i + 2] = rgba[i].z;
        out.rgba[4 * i + 3] = rgba[i].w;
    }
    out.depth = std::move(depth);
    f = DeviceFrame{};
    return bricks_touched;
}

std::vector<unsigned> OpenClBackend::probeLayout() {
    std::vector<cl_uint> out(32, 0);
    try {
        cl::Kernel k(s_->programs->get(kernels::klayout_probeSource, "layout_probe.cl"), "fv_layout_probe");
        cl::Buffer buf(s_->context, CL_MEM_WRITE_ONLY, out.size() * sizeof(cl_uint));
        cl_util::launch(s_->queue, k, cl::NDRange(1), cl::NullRange, buf);
        s_->queue.enqueueReadBuffer(buf, CL_TRUE, 0, out.size() * sizeof(cl_uint), out.data());
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "kernel fv_layout_probe");
    }
    return {out.begin(), out.end()};
}

HostBrickPool OpenClBackend::readBrickPool(int pool_id) {
    if (pool_id == 0 && s_->dims[0] == 0) throw RuntimeError("readBrickPool: no lattice has been generated or set");
    const DevicePool& pool = s_->pool(pool_id);
    HostBrickPool p;
    p.layout = pool.layout;
    p.slots = pool.slots;
    residentAll(p.layout, p.slots, p.page_table, p.slot_brick);  // as buildBricks uploaded them (pool 0)
    const std::size_t n = std::size_t(p.slots) * p.layout.slotVoxels();
    p.values.resize(n);
    p.gradients.resize(n);
    p.periods.resize(n);
    p.slot_periodic.resize(std::size_t(p.slots) + FV_BYTE_GATHER_PAD);
    try {
        s_->queue.enqueueReadBuffer(pool.values, CL_FALSE, 0, n * sizeof(float), p.values.data());
        s_->queue.enqueueReadBuffer(pool.gradients, CL_FALSE, 0, n * sizeof(std::uint32_t), p.gradients.data());
        s_->queue.enqueueReadBuffer(pool.periods, CL_FALSE, 0, n, p.periods.data());
        s_->queue.enqueueReadBuffer(pool.slot_periodic, CL_TRUE, 0, p.slot_periodic.size(), p.slot_periodic.data());
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "reading the brick pool back");
    }
    return p;
}

std::vector<float> OpenClBackend::macroMinMax(int shift) {
    if (s_->dims[0] == 0) throw RuntimeError("macroMinMax: no lattice has been generated or set");
    return s_->minmaxAt(shift);
}

}  // namespace fracvol
