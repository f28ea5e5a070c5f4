#pragma once
// What `fracvol info` reports about the values, and what the automatic window is chosen from.
#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "host/volume/volume.h"

namespace fracvol::volume {

struct VolumeStats {
    double min = 0, max = 0, mean = 0;
    std::uint64_t non_finite = 0;  // NaN or infinite voxels (float types)
    std::int64_t first_non_finite = -1;
    // kHistogramBins bins over [min, max] of the physical values (rescale applied)
    std::vector<std::uint64_t> histogram;
    // the value below which `fraction` of the voxels lie (from the histogram: within a bin)
    double percentile(double fraction) const;
    // Otsu's threshold between background and object (maximises the between-class variance)
    double otsuThreshold() const;
};
inline constexpr int kHistogramBins = 256;

VolumeStats volumeStats(const Volume& volume);

// The smallest index box [lo, hi] (inclusive, per axis) holding every voxel whose physical value is
// at least `threshold`; nullopt when none is.
std::optional<std::array<std::array<std::int64_t, 3>, 2>> contentBox(const Volume& volume, double threshold);

}  // namespace fracvol::volume
