#include "host/reference/reference_backend.h"

#include <algorithm>
#include <cstring>
#include <atomic>
#include <deque>
#include <chrono>
#include <mutex>
#include <thread>


#include "host/common/error.h"
#include "host/common/host_memory.h"
#include "host/render/brick_pool.h"
#include "host/render/frame_params.h"
#include "host/render/macro_grid.h"
#include "host/render/tiles.h"
#include "kernels/shared/brick_source.h"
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
    const Memory m = memory();
    checkLatticeFitsMemory(dims, m.total_bytes, m.max_buffer_bytes, m.where, brick_size_);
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
    pools_[0] = buildBrickPool(lattice_, brick_size_, pool_request_, threads_);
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

RenderBackend::Memory ReferenceBackend::memory() const {
    // the twin holds its bricks in host memory; leave half of it to everything else
    const std::uint64_t host = hostMemoryBytes();
    return {host / 2, host / 2, "the host (half of its memory)"};
}

HostBrickPool& ReferenceBackend::pool(int id) {
    if (id < 0 || id >= static_cast<int>(pools_.size()) || pools_[id].slots == 0)
        throw RuntimeError("brick pool " + std::to_string(id) + " does not exist");
    return pools_[id];
}

const HostBrickPool& ReferenceBackend::brickPool(int id) const {
    return const_cast<ReferenceBackend*>(this)->pool(id);
}

int ReferenceBackend::createPool(const BrickLayout& layout, int slots) {
    checkSlotIndexing(layout, slots);
    HostBrickPool p;
    p.layout = layout;
    p.slots = slots;
    const std::size_t n = std::size_t(slots) * layout.slotVoxels();
    p.values.assign(n, 0.0f);
    p.gradients.assign(n, FV_GRADIENT_ZERO);
    p.periods.assign(n + FV_BYTE_GATHER_PAD, 0);
    p.slot_periodic.assign(std::size_t(slots) + FV_BYTE_GATHER_PAD, 0);
    pools_.push_back(std::move(p));
    return static_cast<int>(pools_.size()) - 1;
}

void ReferenceBackend::releasePool(int id) {
    if (id == 0) throw RuntimeError("releasePool: pool 0 is the lattice's");
    pool(id) = HostBrickPool{};
}

ProducedBricks ReferenceBackend::produceFractalBricks(const FvFractalParams& p, int pool_id,
                                                      const std::vector<BrickPlacement>& placements, int cell_shift) {
    HostBrickPool& target = pool(pool_id);
    const BrickLayout& layout = target.layout;
    checkProduction(layout, target.slots, placements, cell_shift);
    const auto t0 = Clock::now();
    ProducedBricks out;
    const int per = shared::fv_brick_cells_along(layout.shift, cell_shift);
    const std::size_t cells = std::size_t(per) * per * per;
    out.cell_minmax.resize(2 * cells * placements.size());
    const int nx = layout.dims[0], ny = layout.dims[1], nz = layout.dims[2], shift = layout.shift;
    const int E = shared::fv_apron_edge(shift), e = shared::fv_slot_edge(shift);
    std::vector<std::uint64_t> iterations(placements.size(), 0);
    parallelFor(threads_, static_cast<int>(placements.size()), [&](int k) {
        const BrickPlacement pl = placements[k];
        const shared::FvBrickId id = shared::fv_brick_id(pl.brick, nx, ny, nz, shift);
        const int ox = shared::fv_brick_origin(id.x, shift, 0), oy = shared::fv_brick_origin(id.y, shift, 0),
                  oz = shared::fv_brick_origin(id.z, shift, 0);
        std::vector<float> values(std::size_t(E) * E * E);
        std::vector<std::uint8_t> periods(values.size());
        std::uint64_t its = 0;
        for (int jz = 0; jz < E; ++jz)
            for (int jy = 0; jy < E; ++jy)
                for (int jx = 0; jx < E; ++jx) {
                    // the expressions of fv_fractal_apron (and so of the flat lattice), one lane
                    const int gx = shared::fv_apron_voxel(ox, jx, nx), gy = shared::fv_apron_voxel(oy, jy, ny),
                              gz = shared::fv_apron_voxel(oz, jz, nz);
                    const auto f = shared::fv_fractal_lanes(&p, p.box_min.x + float(gx) * p.spacing.x,
                                                            p.box_min.y + float(gy) * p.spacing.y,
                                                            p.box_min.z + float(gz) * p.spacing.z);
                    const std::size_t i = std::size_t(jx) + std::size_t(E) * (jy + std::size_t(E) * jz);
                    values[i] = f.value;
                    periods[i] = static_cast<std::uint8_t>(std::min(f.period, 255));
                    its += static_cast<std::uint64_t>(f.iterations);
                }
        iterations[k] = its;
        target.slot_periodic[pl.slot] = 0;
        for (int lz = 0; lz < e; ++lz)
            for (int ly = 0; ly < e; ++ly)
                shared::fv_brick_fill_row_from_apron(values.data(), periods.data(), nx, ny, nz, shift, pl.brick,
                                                     pl.slot, ly, lz, target.values.data(), target.gradients.data(),
                                                     target.periods.data(), target.slot_periodic.data());
        float* mm = out.cell_minmax.data() + 2 * cells * k;
        for (int c = 0; c < static_cast<int>(cells); ++c) {
            mm[2 * c] = FV_INFINITY;
            mm[2 * c + 1] = -FV_INFINITY;
            shared::fv_slot_cell_minmax(target.values.data(), pl.slot, nx, ny, nz, shift, pl.brick, cell_shift,
                                        c % per, (c / per) % per, c / (per * per), &mm[2 * c], &mm[2 * c + 1]);
        }
    });
    for (auto v : iterations) out.iterations += v;
    out.brick_iterations = iterations;
    out.seconds = secondsSince(t0);
    return out;
}

void ReferenceBackend::copyBrick(int from_pool, int from_slot, int to_pool, int to_slot) {
    HostBrickPool& a = pool(from_pool);
    HostBrickPool& b = pool(to_pool);
    if (a.layout.shift != b.layout.shift || a.layout.dims != b.layout.dims)
        throw RuntimeError("copyBrick: the pools hold bricks of different layouts");
    if (from_slot < 0 || from_slot >= a.slots || to_slot < 0 || to_slot >= b.slots)
        throw RuntimeError("copyBrick: slot outside its pool");
    const std::size_t v = a.layout.slotVoxels();
    std::copy_n(a.values.begin() + from_slot * v, v, b.values.begin() + to_slot * v);
    std::copy_n(a.gradients.begin() + from_slot * v, v, b.gradients.begin() + to_slot * v);
    std::copy_n(a.periods.begin() + from_slot * v, v, b.periods.begin() + to_slot * v);
    b.slot_periodic[to_slot] = a.slot_periodic[from_slot];
}

void ReferenceBackend::readBrickInto(int pool_id, int slot, std::uint8_t* bytes) {
    const HostBrickPool& p = pool(pool_id);
    if (slot < 0 || slot >= p.slots) throw RuntimeError("readBrick: slot outside its pool");
    const std::size_t v = p.layout.slotVoxels();
    std::memcpy(bytes, p.values.data() + slot * v, v * sizeof(float));
    std::memcpy(bytes + v * 4, p.gradients.data() + slot * v, v * sizeof(std::uint32_t));
    std::memcpy(bytes + v * 8, p.periods.data() + slot * v, v);
    bytes[v * 9] = p.slot_periodic[slot];
}

void ReferenceBackend::writeBrick(int pool_id, int slot, std::vector<std::uint8_t> data, std::size_t offset) {
    if (offset > data.size()) throw RuntimeError("writeBrick: offset past the bytes");
    const std::uint8_t* bytes = data.data() + offset;
    const std::size_t size = data.size() - offset;
    HostBrickPool& p = pool(pool_id);
    if (slot < 0 || slot >= p.slots) throw RuntimeError("writeBrick: slot outside its pool");
    const std::size_t v = p.layout.slotVoxels();
    if (size != v * kPoolBytesPerVoxel + 1)
        throw RuntimeError("writeBrick: " + std::to_string(size) + " bytes for a brick of " +
                           std::to_string(v * kPoolBytesPerVoxel + 1));
    std::memcpy(p.values.data() + slot * v, bytes, v * sizeof(float));
    std::memcpy(p.gradients.data() + slot * v, bytes + v * 4, v * sizeof(std::uint32_t));
    std::memcpy(p.periods.data() + slot * v, bytes + v * 8, v);
    p.slot_periodic[slot] = bytes[v * 9];
}

MacroGrid& ReferenceBackend::latticeMacroGrid(int shift) {
    if (lattice_.values.empty()) throw RuntimeError("render: no lattice has been generated or set");
    if (grid_.shift != shift) grid_ = buildMacroGrid(lattice_.values, lattice_.dims, shift);
    return grid_;
}

void ReferenceBackend::beginFrame(const FvRenderParams& p, const std::vector<FvLutEntry>& lut,
                                  const std::vector<float4>& palette, const FrameSkipping& skipping) {
    frame_ = Frame{};
    frame_.params = p;
    frame_.lut_words = packLut(lut);
    frame_.palette = palette;
    frame_.skipping = skipping;
    frame_.cells.shift = p.macro_shift;
    frame_.cells.cells = macroCells({p.dims_x, p.dims_y, p.dims_z}, p.macro_shift);
    frame_.image.width = p.width;
    frame_.image.height = p.height;
    frame_.image.rgba.assign(std::size_t(p.width) * p.height * 4, 0.0f);
    frame_.image.depth.assign(std::size_t(p.width) * p.height, 0.0f);
    frame_.active = true;
}

void ReferenceBackend::enqueueTile(const Tile& tile, int pool_id, const std::vector<int>& page_table,
                                   bool record_touched) {
    if (!frame_.active) throw RuntimeError("enqueueTile: no frame has begun");
    const HostBrickPool& src = pool(pool_id);
    const int count = src.layout.count();
    if (static_cast<int>(page_table.size()) != count)
        throw RuntimeError("enqueueTile: a page table of " + std::to_string(page_table.size()) + " entries for " +
                           std::to_string(count) + " bricks");
    const auto t0 = Clock::now();
    const FvRenderParams& p = frame_.params;
    std::vector<std::uint8_t> touched(std::size_t(count), 0);
    unsigned status = 0;
    std::mutex merge_mutex;
    std::vector<std::uint64_t> row_samples(tile.height, 0), row_skipped(tile.height, 0), row_cells(tile.height, 0);
    Image& img = frame_.image;
    parallelFor(threads_, tile.height, [&](int row) {
        // per row: the view's touched flags and status are written without atomics
        std::vector<std::uint8_t> row_touched(std::size_t(count) + FV_BYTE_GATHER_PAD, 0);
        unsigned row_status = 0;
        shared::FvVolumeView view = brickedView(src, row_touched.data(), &row_status);
        view.page_table = page_table.data();
        const auto& occupancy = frame_.skipping.occupancy;
        const auto& sub_masks = frame_.skipping.sub_masks;
        // without occupancy in the view the march takes every sample (as the kernel with skip_empty 0)
        if (!occupancy.empty() && p.skip_empty)
            view = skippingView(view, frame_.cells, occupancy.data(), sub_masks.empty() ? nullptr : sub_masks.data());
        const int py = tile.y + row;
        for (int px = tile.x; px < tile.x + tile.width; ++px) {
            const auto pix = renderPixel(p, frame_.lut_words, frame_.palette, view, px, py);
            const std::size_t i = std::size_t(px) + std::size_t(p.width) * py;
            img.rgba[4 * i + 0] = pix.rgba.x;
            img.rgba[4 * i + 1] = pix.rgba.y;
            img.rgba[4 * i + 2] = pix.rgba.z;
            img.rgba[4 * i + 3] = pix.rgba.w;
            img.depth[i] = pix.depth;
            row_samples[row] += pix.samples;
            row_skipped[row] += pix.skipped;
            row_cells[row] += pix.cells;
        }
        std::lock_guard lock(merge_mutex);
        status |= row_status;
        for (int b = 0; b < count; ++b) touched[b] |= row_touched[b];
    });
    frame_.status |= status;
    TileCounts out;
    for (int r = 0; r < tile.height; ++r) {
        out.samples += row_samples[r];
        out.skipped += row_skipped[r];
        out.cells += row_cells[r];
    }
    if (frame_.touched.size() < touched.size()) frame_.touched.resize(touched.size(), 0);
    for (int b = 0; b < count; ++b)
        if (touched[b]) {
            frame_.touched[b] = 1;
            if (record_touched) out.touched.push_back(b);
        }
    out.seconds = secondsSince(t0);
    frame_.pending.push_back(std::move(out));
}

TileCounts ReferenceBackend::takeTile() {
    if (frame_.pending.empty()) throw RuntimeError("takeTile: no tile is pending");
    TileCounts c = std::move(frame_.pending.front());
    frame_.pending.pop_front();
    return c;
}

std::uint64_t ReferenceBackend::finishFrame(Image& out, std::vector<std::uint8_t>* touched_flags) {
    if (!frame_.active) throw RuntimeError("finishFrame: no frame has begun");
    if (!frame_.pending.empty()) throw RuntimeError("finishFrame: tiles are pending (takeTile)");
    const unsigned status = frame_.status;
    const std::uint64_t touched = std::uint64_t(std::count(frame_.touched.begin(), frame_.touched.end(), 1));
    out = std::move(frame_.image);
    if (touched_flags) *touched_flags = frame_.touched;
    frame_ = Frame{};
    if (status & FV_STATUS_BRICK_MISSING)
        throw RuntimeError("render: the ray caster met a brick that is not resident (page table -1)");
    return touched;
}

}  // namespace fracvol
