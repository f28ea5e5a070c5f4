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
    t.points = {
        {0.00, {0.05, 0.05, 0.20, 0.00}}, {0.30, {0.10, 0.20, 0.60, 0.00}},
        {0.40, {0.15, 0.35, 0.85, 0.02}}, {0.48, {0.20, 0.45, 0.95, 0.00}},
        {0.60, {0.90, 0.55, 0.15, 0.00}}, {0.68, {1.00, 0.65, 0.20, 0.06}},
        {0.76, {1.00, 0.70, 0.25, 0.00}}, {0.90, {0.95, 0.95, 0.90, 0.00}},
        {0.97, {1.00, 1.00, 1.00, 0.50}}, {1.00, {1.00, 1.00, 1.00, 1.00}},
    };
    // Colour of period 1, 2, 3, ... for voxels inside the set.
    t.period_palette = {
        {0.85, 0.25, 0.20}, {0.95, 0.75, 0.20}, {0.30, 0.75, 0.35}, {0.25, 0.55, 0.95},
        {0.70, 0.35, 0.90}, {0.95, 0.45, 0.70}, {0.40, 0.85, 0.85}, {0.90, 0.90, 0.90},
    };
    return scene;
}

}  // namespace fracvol
