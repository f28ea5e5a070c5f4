#pragma once
// The fractal's lattice a z-slab at a time, for exports of lattices larger than memory: each slab
// is made from bricks the backend produces by id (RenderBackend::produceFractalBricks), one
// y-row of bricks at a time into a pool of one row's slots, so memory is a slab and a row of
// bricks, never the lattice. Values and periods equal the flat path's (generateFractal +
// readLattice) bit for bit, bricks being bit-identical to the flat pool's (docs/volume.md).
#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include "host/render/backend.h"
#include "host/render/brick_pool.h"

namespace fracvol::volume {

// Slab s of a lattice in bricks of B: z-planes [s·B, s·B + B), the last one up to the lattice's
// last plane (so B + 1 planes when dims_z − 1 is a multiple of B).
struct FractalSlab {
    int z0 = 0;
    int planes = 0;
    std::vector<float> values;          // dims_x × dims_y × planes, x fastest
    std::vector<std::uint8_t> periods;  // the same; empty when not asked for
};

class FractalSlabs {
public:
    // InputError for a brick size that is not a power of two in [2, 64].
    FractalSlabs(RenderBackend& backend, const FvFractalParams& params, int brick_size);
    ~FractalSlabs();
    FractalSlabs(const FractalSlabs&) = delete;
    FractalSlabs& operator=(const FractalSlabs&) = delete;

    int count() const { return layout_.bricks[2]; }
    // The rows of bricks a slab is made of (bricks_y).
    int rowsPerSlab() const { return layout_.bricks[1]; }
    const BrickLayout& layout() const { return layout_; }
    // Slab `s` (0 ≤ s < count()) into `slab`, its buffers reused; periods too when `periods`.
    // `progress(rows)` after each row of bricks, with the rows of this slab done so far.
    void produce(int s, bool periods, FractalSlab& slab, const std::function<void(int rows)>& progress = {});

private:
    RenderBackend& backend_;
    FvFractalParams params_;
    BrickLayout layout_;
    int pool_ = -1;
    std::vector<std::uint8_t> brick_bytes_;  // one slot as readBrickInto gives it
};

}  // namespace fracvol::volume
