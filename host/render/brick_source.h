#pragma once
// Where a render's bricks come from (../shared/ARCHITECTURE.md, "volume_source"): the fractal's
// kernels, or a volume read from a file (host/volume/file_brick_source.h). Either makes a batch of
// bricks by id straight into slots of a backend's pool, with the min/max of their cells for
// empty-space skipping, so the nodes and the MPI ranks need not know which it is.
#include <vector>

#include "host/render/backend.h"

namespace fracvol {

class BrickSource {
public:
    virtual ~BrickSource() = default;
    // The bricks of `placements` into their slots of `pool`, as RenderBackend::produceFractalBricks.
    virtual ProducedBricks produce(RenderBackend& backend, int pool, const std::vector<BrickPlacement>& placements,
                                   int cell_shift) const = 0;
};

// The quaternion fractal, evaluated by the backend (kernels/brick_source.cl, or its twin).
class FractalBrickSource final : public BrickSource {
public:
    explicit FractalBrickSource(const FvFractalParams& params) : params_(params) {}
    ProducedBricks produce(RenderBackend& backend, int pool, const std::vector<BrickPlacement>& placements,
                           int cell_shift) const override {
        return backend.produceFractalBricks(params_, pool, placements, cell_shift);
    }
    const FvFractalParams& params() const { return params_; }

private:
    FvFractalParams params_;
};

}  // namespace fracvol
