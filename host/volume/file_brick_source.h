#pragma once
// A volume read from a file as a source of bricks (host/render/brick_source.h): each brick's apron
// block is filled from the voxels, mapped through the window onto [0, 1], and the slot is built
// from it by the same shared code the fractal's bricks use (kernels/shared/brick_source.h), so
// gradients are central differences of the mapped values (one-sided on the volume's faces) and
// periods are 0. Made on the host and written into the pool with RenderBackend::writeBrick.
#include <memory>

#include "host/render/brick_source.h"
#include "host/volume/volume.h"

namespace fracvol::volume {

// The stored-to-rendered value map: physical value v (rescale applied) -> (v - lo) / (hi - lo).
struct ValueWindow {
    double lo = 0.0;
    double hi = 1.0;
};

class FileBrickSource final : public BrickSource {
public:
    // `volume` must be at least 2 voxels along every axis and fit int indices (the scene checks).
    FileBrickSource(std::shared_ptr<const Volume> volume, ValueWindow window, int threads = 0);
    ProducedBricks produce(RenderBackend& backend, int pool, const std::vector<BrickPlacement>& placements,
                           int cell_shift) const override;

    // The mapped value of voxel (x, y, z), as the bricks hold it (for tests).
    float mappedValue(int x, int y, int z) const;

private:
    std::shared_ptr<const Volume> volume_;
    double scale_;   // mapped = scale_ * stored + offset_
    double offset_;
    int threads_;
};

}  // namespace fracvol::volume
