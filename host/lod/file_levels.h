#pragma once
// A volume read from a file as a source of multi-resolution bricks (docs/lod.md).
//
// Level 0 is the file's voxels mapped through the value window onto [0, 1], exactly as the flat
// renderer's bricks (host/volume/file_brick_source.h). Level L + 1 is level L filtered by the
// tent [1 2 1] / 4 along each axis and taken at its even voxels: voxel j of level L + 1 sits where
// voxel 2j of level L does, as in the fractal's levels, so a level is the volume smoothed to its
// own spacing rather than aliased. Levels 1 and up are filtered once, on the host, when the
// source is made, and held there in float (about 4/7 byte per level-0 voxel); a brick's apron is
// copied out of its level and the device builds the slot and its gradients from it.
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "host/lod/lod_source.h"
#include "host/scene/scene.h"
#include "host/volume/file_brick_source.h"
#include "host/volume/volume.h"

namespace fracvol::lod {

class FileLevels {
public:
    // `pyramid` over the volume's dims (InputError otherwise). `threads` 0: one per core.
    FileLevels(std::shared_ptr<const volume::Volume> volume, volume::ValueWindow window, const Pyramid& pyramid,
               int threads = 0);

    // Bytes of host memory the filtered levels (1 and up) of `pyramid` take.
    static std::uint64_t bytesFor(const Pyramid& pyramid);
    std::uint64_t bytes() const { return bytesFor(pyramid_); }
    double filterSeconds() const { return filter_seconds_; }
    const Pyramid& pyramid() const { return pyramid_; }

    // The value of voxel (x, y, z) of `level`, mapped onto [0, 1] by the window.
    float value(int level, std::int64_t x, std::int64_t y, std::int64_t z) const;
    // Brick `key`'s apron block, fv_apron_voxels floats (kernels/shared/lod_bricks.h's indexing).
    void fillApron(const BrickKey& key, float* out) const;
    // The least and the greatest value brick `key`'s slot holds (what its samples can read).
    std::pair<float, float> brickRange(const BrickKey& key) const;

private:
    std::shared_ptr<const volume::Volume> volume_;
    Pyramid pyramid_;
    double scale_ = 1, offset_ = 0;             // level 0: mapped = scale_ * stored + offset_
    std::vector<std::vector<float>> filtered_;  // levels 1 and up, x fastest
    double filter_seconds_ = 0;
};

// What the store's bricks of a file volume depend on: the files (path, size, modification
// time), the voxels' type, size and rescale, the window, the brick size and the filter.
std::string fileStoreKey(const volume::Volume& volume, volume::ValueWindow window, int brick_size);

class FileLodSource final : public LodSource {
public:
    // `cell_empty`: the renderer's emptiness test of a value range (host/render/macro_grid.h).
    FileLodSource(std::shared_ptr<const FileLevels> levels, std::function<bool(float, float)> cell_empty)
        : levels_(std::move(levels)), cell_empty_(std::move(cell_empty)) {}
    // A brick whose whole range is empty under the transfer function: every cell of it would be
    // skipped if it were made.
    bool provedEmpty(const BrickKey& key) const override;
    LodMade make(LodDevice& device, const std::vector<BrickKey>& keys, const std::vector<int>& slots) const override;

private:
    std::shared_ptr<const FileLevels> levels_;
    std::function<bool(float, float)> cell_empty_;
};

}  // namespace fracvol::lod
