#pragma once
// The levels of a multi-resolution volume (docs/lod.md): level 0 is the lattice, level L the
// lattice subsampled by 2^L (voxel j of level L is level-0 voxel j 2^L), each bricked with the
// same brick edge; the last level is the first with one brick per axis. Pure functions of the
// level-0 size and the brick size; 64-bit, so that a virtual lattice may be far beyond memory.
#include <algorithm>
#include <array>
#include <cstdint>
#include <functional>

#include "host/lod/brick_store.h"

namespace fracvol::lod {

using Dims64 = std::array<std::int64_t, 3>;

struct Pyramid {
    Dims64 dims0{};  // level-0 voxels per axis, each >= 2
    int shift = 5;   // bricks of 1 << shift cells
    int levels = 1;

    int brickSize() const { return 1 << shift; }
    Dims64 dims(int level) const {
        return {((dims0[0] - 1) >> level) + 1, ((dims0[1] - 1) >> level) + 1, ((dims0[2] - 1) >> level) + 1};
    }
    Dims64 bricks(int level) const {
        const Dims64 n = dims(level);
        return {((n[0] - 2) >> shift) + 1, ((n[1] - 2) >> shift) + 1, ((n[2] - 2) >> shift) + 1};
    }
};

// Levels until every axis has one brick, or an axis of the next level would have fewer than 2 voxels.
inline Pyramid makePyramid(const Dims64& dims0, int brick_size) {
    Pyramid p;
    p.dims0 = dims0;
    p.shift = 0;
    while ((1 << p.shift) < brick_size) ++p.shift;
    p.levels = 1;
    while (true) {
        const Dims64 b = p.bricks(p.levels - 1);
        if (b[0] == 1 && b[1] == 1 && b[2] == 1) break;
        const Dims64 next = p.dims(p.levels);
        if (next[0] < 2 || next[1] < 2 || next[2] < 2) break;
        ++p.levels;
    }
    return p;
}

// Per axis, the apron indices [lo, hi] of brick `key` that lie on its level's lattice
// (kernels/shared/lod_bricks.h): apron index j is level voxel key * B - 1 + clamp(j, lo, hi).
// In the order lo x y z, hi x y z.
inline std::array<int, 6> apronBounds(const Pyramid& p, const BrickKey& key) {
    const int B = p.brickSize(), E = B + 3;
    const Dims64 n = p.dims(key.level);
    const std::int64_t b[3] = {key.x, key.y, key.z};
    std::array<int, 6> bounds{};
    for (std::size_t a = 0; a < 3; ++a) {
        const std::int64_t o = b[a] * B;
        bounds[a] = o == 0 ? 1 : 0;
        bounds[3 + a] = int(std::min<std::int64_t>(E - 1, n[a] - o));
    }
    return bounds;
}

struct BrickKeyHash {
    std::size_t operator()(const BrickKey& k) const {
        std::uint64_t h = 1469598103934665603ull;
        for (std::uint64_t v : {std::uint64_t(k.level), std::uint64_t(k.x), std::uint64_t(k.y), std::uint64_t(k.z)}) {
            h ^= v;
            h *= 1099511628211ull;
            h ^= h >> 29;
        }
        return std::size_t(h);
    }
};

}  // namespace fracvol::lod
