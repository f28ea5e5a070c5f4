#pragma once
// A scene for a volume read from a file: its lattice is the volume's grid, placed in the scene's
// box by its spacing and orientation, and its transfer function comes from the preset over the
// window (host/volume/presets.h). The scene's camera, shading and render keys apply as written.
#include <memory>
#include <string>

#include "host/scene/scene.h"
#include "host/volume/file_brick_source.h"
#include "host/volume/volume.h"
#include "host/volume/volume_stats.h"

namespace fracvol::volume {

// A file's visible part (the voxels the transfer function gives any opacity, often a small
// object in a large field of view) is centred on the scene's origin and scaled so that half its
// box's diagonal is this many scene units: the default camera (36 degrees, 4 units away) then
// frames it whole, whatever its shape and orientation.
inline constexpr double kSceneRadius = 1.2;

struct VolumeScene {
    Scene scene;         // ready to render
    ValueWindow window;  // the physical values mapped onto the transfer function's [0, 1]
    std::string preset;  // the preset used ("none": transfer.points as given)
    double world_per_scene_unit = 1;  // the volume's world units (mm, µm) per scene unit
};

// InputError "PATH: ..." for a volume that cannot be rendered: fewer than 2 voxels along an axis,
// more voxels than int indices allow, NaN or infinite values, a degenerate orientation.
VolumeScene sceneForVolume(const Scene& scene, const Volume& volume, const VolumeStats& stats);

// The whole step for a scene whose volume.source is "file": reads the volume (volume.raw for a
// raw file), takes its statistics and makes the scene and the brick source.
struct LoadedVolume {
    std::shared_ptr<const Volume> volume;
    VolumeStats stats;
    VolumeScene scene;
    std::shared_ptr<const FileBrickSource> source;
    double read_seconds = 0;   // the reader: the file(s) into the volume
    double stats_seconds = 0;  // the values' statistics and the scene made from them
};
LoadedVolume loadSceneVolume(const Scene& scene);
// Its first half: the volume read and its statistics, `scene` and `source` left empty (what
// `fracvol info` needs of a volume that may not be renderable, e.g. a single slice).
LoadedVolume readSceneVolume(const Scene& scene);
// "read PATH in 0.02 s (+ 0.01 s for its statistics): NRRD (...), 103 x 94 x 161 uint16, spacing
// 1 x 1 x 1, values 0 .. 3000; preset grayscale-ramp over [lo, hi]"
std::string describeLoaded(const LoadedVolume& loaded);

}  // namespace fracvol::volume
