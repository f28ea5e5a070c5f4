#pragma once
// Where a multi-resolution render's bricks come from (docs/lod.md): the fractal, evaluated by the
// device at each level's own resolution (host/lod/fractal_lod_source.h), or a volume read from a
// file, whose levels are filtered down from its voxels on the host (host/lod/file_levels.h). The
// renderer (host/lod/lod_renderer.h) decides what is made when; a source only makes it.
#include <string>
#include <vector>

#include "host/lod/pyramid.h"
#include "host/render/lod_device.h"

namespace fracvol::lod {

// What making a batch of bricks did (LodDevice's account, and the bricks made in double).
struct LodMade {
    LodProduced produced;
    std::uint64_t double_bricks = 0;
};

class LodSource {
public:
    virtual ~LodSource() = default;
    // Whether brick `key` certainly shows nothing under the transfer function: then it is not made
    // and rays pass over it, which leaves the image as it would be with the brick resident.
    virtual bool provedEmpty(const BrickKey& key) const = 0;
    // The same for the bricks [first, last] (per axis, inclusive) of `level` at once: empty space is
    // often proved in blocks. Default: never.
    virtual bool provedEmptyBlock(int level, const Dims64& first, const Dims64& last) const {
        (void)level, (void)first, (void)last;
        return false;
    }
    // `keys` made into `slots` of the device's pool, in one batch (at most kLodBatchBricks).
    virtual LodMade make(LodDevice& device, const std::vector<BrickKey>& keys, const std::vector<int>& slots) const = 0;
};

// Bricks a source makes per call: their apron blocks are 5 bytes a voxel on the device (about
// 200 KiB each at B = 32), and 4 on the host for a file's.
constexpr std::size_t kLodBatchBricks = 64;

}  // namespace fracvol::lod
