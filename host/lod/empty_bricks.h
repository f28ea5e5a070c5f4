#pragma once
// Bricks of the fractal proved empty without making them (docs/lod.md): interval arithmetic over
// the brick's box in the slice shows that every point of it escapes within n iterations, so no
// voxel's escape value exceeds (n + 1) / (max_iterations + 1); when the transfer function gives
// no opacity up to there, no sample in the brick can matter, and the ray caster passes over it.
// Most of a view is such space (around the set, in front of the eye at fine levels), which would
// otherwise be made brick by brick only to be found empty.
#include <array>
#include <functional>

#include "host/render/lod_device.h"
#include "host/scene/scene.h"

namespace fracvol::lod {

class EmptyBrickTest {
public:
    // `highest_empty_value`: the largest field value below which the transfer function certainly
    // gives no opacity (lowestVisibleValue). Off (never proves anything) for the distance field
    // and the Mandelbrot formula.
    EmptyBrickTest(const FractalSettings& fractal, const FractalParams64& params64, double highest_empty_value);

    // Whether every point of the box [lo, hi] of slice coordinates certainly has a value at most
    // highest_empty_value, with a margin for the float kernels' rounding (one iteration, and an
    // escape radius 1 % beyond the bailout).
    bool provesEmpty(const std::array<double, 3>& lo, const std::array<double, 3>& hi) const;
    bool enabled() const { return last_iteration_ >= 1; }

private:
    FractalParams64 p_{};
    double bailout2_ = 0;
    int last_iteration_ = 0;  // the latest escape that still proves emptiness
};

// The largest value v with the transfer function's opacity certainly 0 on [0, v] (0 when it
// is visible from the start), by bisection on the emptiness test of host/render/macro_grid.h.
double lowestVisibleValue(const std::function<bool(float, float)>& cell_empty);

}  // namespace fracvol::lod
