#pragma once
// Transfer-function presets and colormaps for scanner and simulation volumes (docs/formats.md):
// a preset chooses the value window (fixed in Hounsfield units for CT, or from the data's
// histogram) and an opacity curve over it; a colormap gives the colours.
#include <array>
#include <string>
#include <utility>
#include <vector>

#include "host/scene/scene.h"
#include "host/volume/volume.h"
#include "host/volume/volume_stats.h"

namespace fracvol::volume {

struct Colormap {
    std::string name;
    std::vector<std::pair<double, Vec3>> points;  // t in [0, 1], ascending; rgb in [0, 1]
    Vec3 at(double t) const;                      // linear between the points, clamped
};
// One of scene_io::kColormapNames, or a ParaView colormap file (*.json: its first map's
// RGBPoints, rescaled onto [0, 1]). InputError naming the name or the file otherwise.
Colormap colormapNamed(const std::string& name_or_path);

struct ResolvedPreset {
    std::string name;                     // the preset used ("auto" resolved to one)
    std::array<double, 2> window{0, 1};   // [lo, hi] of the physical values mapped onto [0, 1]
    std::vector<TransferPoint> points;    // over [0, 1]
};
// The preset `name` (one of scene_io::kPresetNames except "none") for a volume with this header
// and these values; `window_override` [level, width] replaces the preset's window; `colormap`
// (empty: the preset's own colours) replaces its colours.
ResolvedPreset resolvePreset(const std::string& name, const VolumeHeader& header, const VolumeStats& stats,
                             const std::optional<std::array<double, 2>>& window_override,
                             const std::string& colormap);

}  // namespace fracvol::volume
