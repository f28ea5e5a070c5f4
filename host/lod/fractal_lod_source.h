#pragma once
// The quaternion Julia set as a source of multi-resolution bricks (docs/lod.md): every level
// evaluated at its own resolution by the device's kernels (kernels/lod.cl), in float, or in double
// where float can no longer tell a level's voxels apart (fractal.precision); bricks of empty space
// are proved so by interval arithmetic (host/lod/empty_bricks.h) and never made.
#include <optional>
#include <string>

#include "host/lod/empty_bricks.h"
#include "host/lod/lod_source.h"
#include "host/scene/scene.h"

namespace fracvol::lod {

// The double parameters of kernels/shared/fractal_fp64.h for these settings.
FractalParams64 fractalParams64(const FractalSettings& fractal);

// What the store's bricks of the fractal depend on: the fractal, the lattice's box and level-0
// size, the brick size and precision, the payload's format, and for fractal.precision auto
// whether the device has doubles.
std::string fractalStoreKey(const Scene& scene, bool device_has_double);

// The job that makes brick `key` of `scene`'s fractal into `slot` (tests compare both devices).
LodBrickJob fractalJob(const Scene& scene, const Pyramid& pyramid, const FractalParams64& params64,
                       bool device_has_double, const BrickKey& key, int slot);

class FractalLodSource final : public LodSource {
public:
    // `highest_empty_value`: lowestVisibleValue of the render's transfer function.
    FractalLodSource(const Scene& scene, const Pyramid& pyramid, bool device_has_double, double highest_empty_value);
    bool provedEmpty(const BrickKey& key) const override;
    bool provedEmptyBlock(int level, const Dims64& first, const Dims64& last) const override;
    LodMade make(LodDevice& device, const std::vector<BrickKey>& keys, const std::vector<int>& slots) const override;
    LodBrickJob job(const BrickKey& key, int slot) const {
        return fractalJob(scene_, pyramid_, params64_, device_has_double_, key, slot);
    }

private:
    Scene scene_;
    Pyramid pyramid_;
    bool device_has_double_;
    FvFractalParams params_{};
    FractalParams64 params64_{};
    EmptyBrickTest empty_test_;
};

}  // namespace fracvol::lod
