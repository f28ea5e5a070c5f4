#pragma once
#include <vector>

namespace fracvol {

// A rendered frame. Pixels row-major, row 0 is the TOP of the image. Colour is premultiplied
// linear RGBA (float), depth is the distance along the ray in world units, +infinity where
// nothing was hit.
struct Image {
    int width = 0, height = 0;
    std::vector<float> rgba;   // 4 * width * height
    std::vector<float> depth;  // width * height
};

}  // namespace fracvol
