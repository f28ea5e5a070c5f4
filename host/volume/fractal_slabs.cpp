#include "host/volume/fractal_slabs.h"

#include <algorithm>
#include <cstring>

#include "kernels/shared/brick.h"

namespace fracvol::volume {

FractalSlabs::FractalSlabs(RenderBackend& backend, const FvFractalParams& params, int brick_size)
    : backend_(backend), params_(params), layout_(brickLayout({params.dims_x, params.dims_y, params.dims_z}, brick_size)) {
    pool_ = backend_.createPool(layout_, layout_.bricks[0]);
    brick_bytes_.resize(std::size_t(layout_.slotVoxels()) * kPoolBytesPerVoxel + 1);
}

FractalSlabs::~FractalSlabs() {
    try {
        backend_.releasePool(pool_);
    } catch (...) {
        // a device that failed already said so; the pool goes with the backend
    }
}

void FractalSlabs::produce(int s, bool periods, FractalSlab& slab, const std::function<void(int)>& progress) {
    const int B = layout_.size(), e = shared::fv_slot_edge(layout_.shift);
    const int nx = layout_.dims[0], ny = layout_.dims[1], nz = layout_.dims[2];
    const auto [bx_count, by_count, bz_count] = layout_.bricks;
    // a brick's own voxels along an axis: B, and all up to the lattice's last for the last brick
    const auto own = [B](int b, int count, int n) { return b + 1 < count ? B : n - b * B; };
    slab.z0 = s * B;
    slab.planes = own(s, bz_count, nz);
    const std::size_t plane = std::size_t(nx) * std::size_t(ny);
    slab.values.resize(plane * std::size_t(slab.planes));
    slab.periods.resize(periods ? slab.values.size() : 0);
    const std::size_t voxels = std::size_t(layout_.slotVoxels());
    std::vector<BrickPlacement> row(static_cast<std::size_t>(bx_count));
    for (int by = 0; by < by_count; ++by) {
        for (int bx = 0; bx < bx_count; ++bx) row[std::size_t(bx)] = {bx + bx_count * (by + by_count * s), bx};
        backend_.produceFractalBricks(params_, pool_, row, layout_.shift);  // cells of a whole brick: the fewest
        const int py = own(by, by_count, ny);
        for (int bx = 0; bx < bx_count; ++bx) {
            backend_.readBrickInto(pool_, bx, brick_bytes_.data());
            const std::uint8_t* values = brick_bytes_.data();
            const std::uint8_t* brick_periods = brick_bytes_.data() + voxels * (sizeof(float) + sizeof(std::uint32_t));
            const int px = own(bx, bx_count, nx);
            for (int lz = 0; lz < slab.planes; ++lz)
                for (int ly = 0; ly < py; ++ly) {
                    const std::size_t from = std::size_t(lz * e + ly) * std::size_t(e);
                    const std::size_t to = std::size_t(lz) * plane + std::size_t(by * B + ly) * std::size_t(nx) +
                                           std::size_t(bx * B);
                    std::memcpy(slab.values.data() + to, values + from * sizeof(float), std::size_t(px) * sizeof(float));
                    if (periods) std::memcpy(slab.periods.data() + to, brick_periods + from, std::size_t(px));
                }
        }
        if (progress) progress(by + 1);
    }
}

}  // namespace fracvol::volume
