#include "host/render/opencl_backend.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <optional>

#include "host/cl/cl_error.h"
#include "host/cl/kernel_path.h"
#include "host/cl/program_cache.h"
#include "host/common/error.h"
#include "host/render/brick_pool.h"
#include "host/render/macro_grid.h"
#include "host/render/tiles.h"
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
constexpr int kTileSize = 128;
// One work-item per group: the kernel is already vectorised by hand (float16
// lanes), and larger groups make PoCL wrap it in work-item loops that ran
// slower in bench/fractal_bench (812 vs 578 M iterations/s at 4x16).
constexpr int kFractalGroup[2] = {1, 1};

int roundUp(int n, int m) { return (n + m - 1) / m * m; }


}  // namespace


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
    // the brick pool and its page table (host/render/brick_pool.h)
    int brick_size = kDefaultBrickSize, pool_request = 0;
    BrickLayout layout;
    int slots = 0;
    cl::Buffer pool_values, pool_gradients, pool_periods, slot_periodic, page_table, touched, status;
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
            k.setArg(0, values);
            k.setArg(1, mm);
            k.setArg(2, dims[0]);
            k.setArg(3, dims[1]);
            k.setArg(4, dims[2]);
            k.setArg(5, shift);
            queue.enqueueNDRangeKernel(k, cl::NullRange, cl::NDRange(cells[0], cells[1], cells[2]));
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

    // (Re)builds the pool from the staging lattice: all bricks resident. Returns seconds.
    double buildBricks() {
        const auto t0 = Clock::now();
        layout = brickLayout(dims, brick_size);
        slots = poolSlots(layout, pool_request);
        std::vector<int> table, slot_brick;
        residentAll(layout, slots, table, slot_brick);
        const std::size_t n = std::size_t(slots) * layout.slotVoxels();
        try {
            pool_values = cl::Buffer(context, CL_MEM_READ_WRITE, n * sizeof(float));
            pool_gradients = cl::Buffer(context, CL_MEM_READ_WRITE, n * sizeof(std::uint32_t));
            pool_periods = cl::Buffer(context, CL_MEM_READ_WRITE, n + FV_BYTE_GATHER_PAD);
            slot_periodic = cl::Buffer(context, CL_MEM_READ_WRITE, std::size_t(slots) + FV_BYTE_GATHER_PAD);
        } catch (const cl::Error& e) {
            cl_util::rethrow(e, "allocating the brick pool (" + std::to_string(slots) + " slots, " +
                                    formatGiB(poolBytes(layout, slots)) + ")");
        }
        try {
            page_table = cl::Buffer(context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, table.size() * sizeof(int),
                                    table.data());
            cl::Buffer sb(context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, slot_brick.size() * sizeof(int),
                          slot_brick.data());
            touched = cl::Buffer(context, CL_MEM_READ_WRITE, std::size_t(layout.count()));
            status = cl::Buffer(context, CL_MEM_READ_WRITE, sizeof(cl_uint));
            cl::Kernel k(volumeProgram(), "fv_build_bricks");
            int a = 0;
            k.setArg(a++, values);
            k.setArg(a++, gradients);
            k.setArg(a++, periods);
            k.setArg(a++, dims[0]);
            k.setArg(a++, dims[1]);
            k.setArg(a++, dims[2]);
            k.setArg(a++, layout.shift);
            k.setArg(a++, sb);
            k.setArg(a++, slots);
            k.setArg(a++, pool_values);
            k.setArg(a++, pool_gradients);
            k.setArg(a++, pool_periods);
            k.setArg(a++, slot_periodic);
            const cl_uchar zero = 0;
            queue.enqueueFillBuffer(slot_periodic, zero, 0, std::size_t(slots) + FV_BYTE_GATHER_PAD);
            const int e = shared::fv_slot_edge(layout.shift);
            queue.enqueueNDRangeKernel(k, cl::NullRange, cl::NDRange(std::size_t(e) * e, std::size_t(slots)));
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
            k.setArg(0, values);
            k.setArg(1, gradients);
            k.setArg(2, dims[0]);
            k.setArg(3, dims[1]);
            k.setArg(4, dims[2]);
            queue.enqueueNDRangeKernel(k, cl::NullRange, cl::NDRange(dims[0], dims[1], dims[2]));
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
        s_->queue = cl::CommandQueue(s_->context, s_->info.device);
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
        k.setArg(0, params);
        k.setArg(1, s_->values);
        k.setArg(2, s_->periods);
        k.setArg(3, iterations);
        s_->queue.finish();
        const auto t0 = Clock::now();
        // in z slabs, so that a long generation shows progress
        const int slab = std::max(1, p.dims_z / 16);
        for (int z0 = 0; z0 < p.dims_z; z0 += slab) {
            const int nz = std::min(slab, p.dims_z - z0);
            k.setArg(4, z0);
            s_->queue.enqueueNDRangeKernel(k, cl::NullRange,
                                           cl::NDRange(roundUp(packets, kFractalGroup[0]), roundUp(p.dims_y, kFractalGroup[1]), nz),
                                           cl::NDRange(kFractalGroup[0], kFractalGroup[1], 1));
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
        k.setArg(0, params);
        k.setArg(1, pts);
        k.setArg(2, count);
        k.setArg(3, vals);
        k.setArg(4, pers);
        k.setArg(5, its);
        s_->queue.enqueueNDRangeKernel(k, cl::NullRange, cl::NDRange((count + kFractalLanes - 1) / kFractalLanes));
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

FrameStats OpenClBackend::render(const FvRenderParams& p, const std::vector<FvLutEntry>& lut,
                                 const std::vector<float4>& palette, Image& out, const ProgressFn& progress) {
    if (s_->dims[0] == 0) throw RuntimeError("render: no lattice has been generated or set");
    const std::size_t pixels = std::size_t(p.width) * p.height;
    FrameStats stats;
    stats.rays = pixels;
    std::vector<float4> rgba(pixels);
    std::vector<float> depth(pixels);
    std::vector<cl_uint> counts(3 * pixels);
    std::vector<cl_uchar> touched(std::size_t(s_->layout.count()));
    cl_uint status = 0;
    try {
        const int march = shared::fv_march_of(&p);
        cl::Kernel k(s_->raycastProgram(march), "fv_render");
        auto& ctx = s_->context;
        // skip: occupancy of the macro cells under this transfer function
        std::vector<std::uint8_t> occupancy(1, 1);  // valid buffers when the kernel reads none
        std::vector<std::uint32_t> sub_masks;
        FvRenderParams kp = p;  // skip_empty off unless the frame skips (frameOccupancy)
        kp.skip_empty = 0;
        if (p.skip_empty) {
            const auto ts = Clock::now();
            s_->buildMacroGrid(p.macro_shift);
            const FrameSkipping& skipping = s_->grid.skipping.get(s_->grid, lut, p);
            if (!skipping.occupancy.empty()) {
                kp.skip_empty = 1;
                occupancy = skipping.occupancy;
                sub_masks = skipping.sub_masks;  // the kernel reads them when fv_sub_bits > 0
            }
            stats.skip_setup_seconds = secondsSince(ts);
        }
        occupancy.resize(occupancy.size() + FV_BYTE_GATHER_PAD, 0);
        sub_masks.resize(sub_masks.size() + FV_SUB_MASK_WORDS, 0);  // no empty buffer; pairs gathered
        cl::Buffer occ_buf(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, occupancy.size(), occupancy.data());
        cl::Buffer sub_buf(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sub_masks.size() * sizeof(std::uint32_t),
                           sub_masks.data());
        cl::Buffer params(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof kp, &kp);
        std::vector<std::uint32_t> lut_words = packLut(lut);
        cl::Buffer lut_buf(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, lut_words.size() * sizeof(std::uint32_t),
                           lut_words.data());
        // an empty palette still needs a valid buffer
        std::vector<float4> pal = palette.empty() ? std::vector<float4>(1) : palette;
        cl::Buffer pal_buf(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, pal.size() * sizeof(float4), pal.data());
        cl::Buffer rgba_buf(ctx, CL_MEM_WRITE_ONLY, pixels * sizeof(float4));
        cl::Buffer depth_buf(ctx, CL_MEM_WRITE_ONLY, pixels * sizeof(float));
        cl::Buffer counts_buf(ctx, CL_MEM_WRITE_ONLY, counts.size() * sizeof(cl_uint));
        const cl_uchar zero_byte = 0;
        const cl_uint zero = 0;
        s_->queue.enqueueFillBuffer(s_->touched, zero_byte, 0, std::size_t(s_->layout.count()));
        s_->queue.enqueueFillBuffer(s_->status, zero, 0, sizeof zero);
        int a = 0;
        for (const cl::Buffer* b : {&params, &lut_buf, &pal_buf, &s_->pool_values, &s_->pool_gradients,
                                    &s_->pool_periods, &s_->slot_periodic, &s_->page_table})
            k.setArg(a++, *b);
        k.setArg(a++, s_->layout.shift);
        for (const cl::Buffer* b : {&s_->touched, &s_->status, &occ_buf, &sub_buf, &rgba_buf, &depth_buf, &counts_buf})
            k.setArg(a++, *b);
        s_->queue.finish();
        const auto t0 = Clock::now();
        const auto tiles = cutIntoTiles(p.width, p.height, kTileSize);
        for (std::size_t t = 0; t < tiles.size(); ++t) {
            const Tile& tile = tiles[t];
            k.setArg(a + 0, tile.x);
            k.setArg(a + 1, tile.y);
            k.setArg(a + 2, tile.width);
            k.setArg(a + 3, tile.height);
            // one work-item per block of pixels (a packet of rays)
            s_->queue.enqueueNDRangeKernel(k, cl::NullRange,
                                           cl::NDRange((tile.width + FV_PACKET_W - 1) / FV_PACKET_W,
                                                       (tile.height + FV_PACKET_H - 1) / FV_PACKET_H),
                                           cl::NDRange(1, 1));
            if (progress) {
                s_->queue.finish();
                progress(double(t + 1) / tiles.size());
            }
        }
        s_->queue.finish();
        stats.seconds = secondsSince(t0);
        s_->queue.enqueueReadBuffer(rgba_buf, CL_FALSE, 0, pixels * sizeof(float4), rgba.data());
        s_->queue.enqueueReadBuffer(depth_buf, CL_FALSE, 0, pixels * sizeof(float), depth.data());
        s_->queue.enqueueReadBuffer(counts_buf, CL_FALSE, 0, counts.size() * sizeof(cl_uint), counts.data());
        s_->queue.enqueueReadBuffer(s_->touched, CL_FALSE, 0, touched.size(), touched.data());
        s_->queue.enqueueReadBuffer(s_->status, CL_TRUE, 0, sizeof status, &status);
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "kernel fv_render");
    }
    out.width = p.width;
    out.height = p.height;
    out.rgba.resize(pixels * 4);
    for (std::size_t i = 0; i < pixels; ++i) {
        out.rgba[4 * i + 0] = rgba[i].x;
        out.rgba[4 * i + 1] = rgba[i].y;
        out.rgba[4 * i + 2] = rgba[i].z;
        out.rgba[4 * i + 3] = rgba[i].w;
        stats.samples += counts[3 * i + 0];
        stats.samples_skipped += counts[3 * i + 1];
        stats.cells_visited += counts[3 * i + 2];
    }
    out.depth = std::move(depth);
    if (status & FV_STATUS_BRICK_MISSING)
        throw RuntimeError("render: the ray caster met a brick that is not resident (page table -1)");
    if (status & FV_STATUS_WRONG_MARCH)
        throw RuntimeError("render: the ray caster was built for another march than the frame's (FV_MARCH)");
    stats.bricks = std::uint64_t(s_->layout.count());
    for (auto t : touched) stats.bricks_touched += t ? 1 : 0;
    return stats;
}

std::vector<unsigned> OpenClBackend::probeLayout() {
    std::vector<cl_uint> out(32, 0);
    try {
        cl::Kernel k(s_->programs->get(kernels::klayout_probeSource, "layout_probe.cl"), "fv_layout_probe");
        cl::Buffer buf(s_->context, CL_MEM_WRITE_ONLY, out.size() * sizeof(cl_uint));
        k.setArg(0, buf);
        s_->queue.enqueueNDRangeKernel(k, cl::NullRange, cl::NDRange(1));
        s_->queue.enqueueReadBuffer(buf, CL_TRUE, 0, out.size() * sizeof(cl_uint), out.data());
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "kernel fv_layout_probe");
    }
    return {out.begin(), out.end()};
}

HostBrickPool OpenClBackend::readBrickPool() {
    if (s_->dims[0] == 0) throw RuntimeError("readBrickPool: no lattice has been generated or set");
    HostBrickPool p;
    p.layout = s_->layout;
    p.slots = s_->slots;
    residentAll(p.layout, p.slots, p.page_table, p.slot_brick);  // as buildBricks uploaded them
    const std::size_t n = std::size_t(p.slots) * p.layout.slotVoxels();
    p.values.resize(n);
    p.gradients.resize(n);
    p.periods.resize(n);
    p.slot_periodic.resize(std::size_t(p.slots) + FV_BYTE_GATHER_PAD);
    try {
        s_->queue.enqueueReadBuffer(s_->pool_values, CL_FALSE, 0, n * sizeof(float), p.values.data());
        s_->queue.enqueueReadBuffer(s_->pool_gradients, CL_FALSE, 0, n * sizeof(std::uint32_t), p.gradients.data());
        s_->queue.enqueueReadBuffer(s_->pool_periods, CL_FALSE, 0, n, p.periods.data());
        s_->queue.enqueueReadBuffer(s_->slot_periodic, CL_TRUE, 0, p.slot_periodic.size(), p.slot_periodic.data());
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
