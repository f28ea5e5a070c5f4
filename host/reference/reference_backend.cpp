#include "host/reference/reference_backend.h"

#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>

#include <unistd.h>

#include "host/common/error.h"
#include "host/render/brick_pool.h"
#include "host/render/frame_params.h"
#include "host/render/macro_grid.h"
#include "host/render/tiles.h"
#include "kernels/shared/fractal.h"
#include "kernels/shared/raycast_lanes.h"

namespace fracvol {
namespace {

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Runs body(i) for i in [0, n) on `threads` threads, handing out indices on demand.
template <typename Body>
void parallelFor(int threads, int n, Body&& body) {
    std::atomic<int> next{0};
    auto worker = [&] {
        for (int i = next++; i < n; i = next++) body(i);
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
    worker();
    for (auto& th : pool) th.join();
}

// One pixel, as the kernel computes it: front-to-back compositing runs the
// packet code with a packet of one ray (the twin's lanes are scalars), the
// other modes the per-pixel code.
shared::FvPixel renderPixel(const FvRenderParams& p, const std::vector<std::uint32_t>& lut,
                            const std::vector<float4>& palette, const shared::FvVolumeView& view, int px, int py) {
    if (!shared::fv_uses_packets(&p))
        return shared::fv_render_pixel(&p, lut.data(), palette.data(), &view, px, py);
    const shared::FvPixelLanes l =
        shared::fv_march_front_to_back_lanes(&p, lut.data(), palette.data(), &view, px, py, FV_MASK_TRUE);
    return shared::fv_pixel_of_lane(l.r, l.g, l.b, l.a, l.depth, l.samples, l.skipped, l.cells);
}

}  // namespace

ReferenceBackend::ReferenceBackend(int threads)
    : threads_(threads > 0 ? threads : std::max(1u, std::thread::hardware_concurrency())) {}

std::string ReferenceBackend::deviceName() const {
    return "C++ reference on " + std::to_string(threads_) + " host thread(s)";
}

void ReferenceBackend::checkLatticeFits(const std::array<int, 3>& dims) const {
    // the twin holds the lattice in host memory; leave half of it to everything else
    const std::uint64_t host = std::uint64_t(sysconf(_SC_PHYS_PAGES)) * std::uint64_t(sysconf(_SC_PAGE_SIZE));
    checkLatticeFitsMemory(dims, host / 2, host / 2, "the host (half of its memory)", brick_size_);
}

void ReferenceBackend::configureBricks(int brick_size, int pool_slots) {
    brickShift(brick_size);  // validates
    if (pool_slots < 0) throw InputError("brick pool slots " + std::to_string(pool_slots) + ": expected >= 0");
    if (!lattice_.values.empty()) poolSlots(brickLayout(lattice_.dims, brick_size), pool_slots);  // refused before anything changes
    brick_size_ = brick_size;
    pool_request_ = pool_slots;
    if (!lattice_.values.empty()) buildBricks();
}

double ReferenceBackend::buildBricks() {
    const auto t0 = Clock::now();
    pool_ = buildBrickPool(lattice_, brick_size_, pool_request_, threads_);
    return secondsSince(t0);
}

LatticeStats ReferenceBackend::generateFractal(const FvFractalParams& p, const ProgressFn& progress) {
    checkLatticeFits({p.dims_x, p.dims_y, p.dims_z});
    const auto t0 = Clock::now();
    const std::uint64_t voxels = std::uint64_t(p.dims_x) * p.dims_y * p.dims_z;
    lattice_.dims = {p.dims_x, p.dims_y, p.dims_z};
    lattice_.values.assign(voxels, 0.0f);
    lattice_.periods.assign(voxels, 0);
    std::vector<std::uint64_t> row_iterations(std::size_t(p.dims_y) * p.dims_z, 0);
    std::mutex progress_mutex;
    int slices_done = 0;
    parallelFor(threads_, p.dims_y * p.dims_z, [&](int row) {
        const int y = row % p.dims_y, z = row / p.dims_y;
        std::uint64_t its = 0;
        for (int x = 0; x < p.dims_x; ++x) {
            // same expressions as kernels/fractal.cl, with one lane
            const float px = p.box_min.x + (float(x) + FV_LANE_INDEX) * p.spacing.x;
            const auto f = shared::fv_fractal_lanes(&p, px, FV_LANEF(p.box_min.y + float(y) * p.spacing.y),
                                                    FV_LANEF(p.box_min.z + float(z) * p.spacing.z));
            const std::size_t i = std::size_t(x) + std::size_t(p.dims_x) * row;
            lattice_.values[i] = f.value;
            lattice_.periods[i] = static_cast<std::uint8_t>(std::min(f.period, 255));
            its += static_cast<std::uint64_t>(f.iterations);
        }
        row_iterations[row] = its;
        if (progress && y == p.dims_y - 1) {
            std::lock_guard lock(progress_mutex);
            progress(double(++slices_done) / p.dims_z);
        }
    });
    LatticeStats s;
    s.voxels = voxels;
    for (auto v : row_iterations) s.iterations += v;
    s.seconds = secondsSince(t0);
    const auto t1 = Clock::now();
    computeGradients();
    s.gradient_seconds = secondsSince(t1);
    s.brick_seconds = buildBricks();
    return s;
}

RenderBackend::PointResults ReferenceBackend::evaluateFractal(const FvFractalParams& p,
                                                             const std::vector<float4>& points) {
    PointResults r;
    for (const auto& q : points) {
        const auto f = shared::fv_fractal_lanes(&p, q.x, q.y, q.z);
        r.values.push_back(f.value);
        r.periods.push_back(f.period);
        r.iterations.push_back(f.iterations);
    }
    return r;
}

void ReferenceBackend::setLattice(const HostLattice& lattice) {
    const std::size_t voxels = std::size_t(lattice.dims[0]) * lattice.dims[1] * lattice.dims[2];
    if (lattice.values.size() != voxels || lattice.periods.size() != voxels)
        throw RuntimeError("setLattice: value/period arrays do not match the lattice dimensions");
    lattice_ = lattice;
    computeGradients();
    buildBricks();
}

void ReferenceBackend::computeGradients() {
    grid_.shift = -1;  // the values changed
    const int nx = lattice_.dims[0], ny = lattice_.dims[1], nz = lattice_.dims[2];  // captured below: no bindings (clang < 16)
    lattice_.gradients.assign(lattice_.values.size(), float4{});
    parallelFor(threads_, ny * nz, [&](int row) {
        const int y = row % ny, z = row / ny;
        for (int x = 0; x < nx; ++x)
            lattice_.gradients[std::size_t(x) + std::size_t(nx) * row] =
                shared::fv_voxel_gradient(lattice_.values.data(), nx, ny, nz, x, y, z);
    });
}

FrameStats ReferenceBackend::render(const FvRenderParams& p, const std::vector<FvLutEntry>& lut,
                                    const std::vector<float4>& palette, Image& out, const ProgressFn& progress) {
    if (lattice_.values.empty()) throw RuntimeError("render: no lattice has been generated or set");
    const auto t0 = Clock::now();
    out.width = p.width;
    out.height = p.height;
    out.rgba.assign(std::size_t(p.width) * p.height * 4, 0.0f);
    out.depth.assign(std::size_t(p.width) * p.height, 0.0f);

    // skip: occupancy of the macro cells under this transfer function
    const FrameSkipping none;
    const FrameSkipping* skipping = &none;  // empty tables: the frame does not skip
    double skip_setup = 0;
    if (p.skip_empty) {
        const auto ts = Clock::now();
        if (grid_.shift != p.macro_shift) grid_ = buildMacroGrid(lattice_.values, lattice_.dims, p.macro_shift);
        skipping = &grid_.skipping.get(grid_, lut, p);
        skip_setup = secondsSince(ts);
    }
    const std::vector<std::uint8_t>& occupancy = skipping->occupancy;
    const std::vector<std::uint32_t>& sub_masks = skipping->sub_masks;
    const std::vector<std::uint32_t> lut_words = packLut(lut);
    std::vector<std::uint8_t> touched(std::size_t(pool_.layout.count()), 0);
    unsigned status = 0;
    shared::FvVolumeView view = brickedView(pool_, touched.data(), &status);
    // without occupancy in the view the march takes every sample (as the kernel with skip_empty 0)
    if (!occupancy.empty()) view = skippingView(view, grid_, occupancy.data(), sub_masks.empty() ? nullptr : sub_masks.data());
    const auto tiles = cutIntoTiles(p.width, p.height, 32);
    std::atomic<std::uint64_t> samples{0}, skipped{0}, visited{0};
    std::atomic<int> done{0};
    std::mutex progress_mutex;
    parallelFor(threads_, static_cast<int>(tiles.size()), [&](int t) {
        const Tile& tile = tiles[t];
        std::uint64_t local = 0, local_skipped = 0, local_cells = 0;
        for (int py = tile.y; py < tile.y + tile.height; ++py)
            for (int px = tile.x; px < tile.x + tile.width; ++px) {
                const auto pix = renderPixel(p, lut_words, palette, view, px, py);
                const std::size_t i = std::size_t(px) + std::size_t(p.width) * py;
                out.rgba[4 * i + 0] = pix.rgba.x;
                out.rgba[4 * i + 1] = pix.rgba.y;
                out.rgba[4 * i + 2] = pix.rgba.z;
                out.rgba[4 * i + 3] = pix.rgba.w;
                out.depth[i] = pix.depth;
                local += pix.samples;
                local_skipped += pix.skipped;
                local_cells += pix.cells;
            }
        samples += local;
        skipped += local_skipped;
        visited += local_cells;
        const int finished = ++done;
        if (progress) {
            std::lock_guard lock(progress_mutex);
            progress(double(finished) / tiles.size());
        }
    });
    FrameStats s;
    s.rays = std::uint64_t(p.width) * p.height;
    s.samples = samples;
    s.samples_skipped = skipped;
    s.cells_visited = visited;
    s.seconds = secondsSince(t0) - skip_setup;
    s.skip_setup_seconds = skip_setup;
    if (status & FV_STATUS_BRICK_MISSING)
        throw RuntimeError("render: the ray caster met a brick that is not resident (page table -1)");
    s.bricks = std::uint64_t(pool_.layout.count());
    for (auto t : touched) s.bricks_touched += t ? 1 : 0;
    return s;
}

}  // namespace fracvol
