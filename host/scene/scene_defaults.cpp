#include "host/scene/scene.h"

namespace fracvol {

// The look of the default scene lives here, in one place, so it can be tuned
// without touching the schema. Escape-time field: values rise towards 1 near
// the set, so the low control points are faint outer shells and the top of the
// range is the opaque core; the zero-opacity points between the bumps keep the
// shells apart.
Scene defaultScene() {
    Scene scene{};
    TransferSettings& t = scene.transfer;
    t.domain = {0.0, 1.0};
    // Shells at smooth escape counts nu = 3.7, 6.1 and 8.9 (value nu / 17 for
    // 16 iterations); the core is everything that has not escaped by 16.
    t.points = {
        {0.0000, {0.10, 0.20, 0.60, 0.00}}, {0.1882, {0.10, 0.30, 0.90, 0.00}},
        {0.2176, {0.20, 0.40, 1.00, 0.02}}, {0.2471, {0.20, 0.50, 1.00, 0.00}},
        {0.3294, {0.20, 0.80, 0.80, 0.00}}, {0.3588, {0.30, 0.90, 0.80, 0.05}},
        {0.3882, {0.30, 0.90, 0.70, 0.00}}, {0.4941, {1.00, 0.60, 0.20, 0.00}},
        {0.5235, {1.00, 0.60, 0.20, 0.12}}, {0.5529, {1.00, 0.70, 0.30, 0.00}},
        {0.8529, {1.00, 0.95, 0.85, 0.00}}, {0.9294, {1.00, 0.95, 0.90, 0.70}},
        {1.0000, {1.00, 1.00, 1.00, 1.00}},
    };
    // Colour of period 1, 2, 3, ... for voxels inside the set.
    t.period_palette = {
        {0.85, 0.25, 0.20}, {0.95, 0.75, 0.20}, {0.95, 0.62, 0.30}, {0.25, 0.55, 0.95},
        {0.70, 0.35, 0.90}, {0.95, 0.45, 0.70}, {0.40, 0.85, 0.85}, {0.90, 0.90, 0.90},
    };
    return scene;
}

}  // namespace fracvol
