#pragma once
// One frame of a multi-resolution render, set up on the host in double (docs/lod.md): the
// camera moved to the frame's origin (the eye), the levels' shells of t, and per level the
// window of bricks the frame's frustum can sample there, which the page table covers. Pure: no
// device, no cache.
#include <cstdint>
#include <optional>
#include <vector>

#include "host/lod/pyramid.h"
#include "host/render/frame_params.h"
#include "kernels/shared/types.h"

namespace fracvol::lod {

using shared::FvLodLevel;
using shared::FvLodParams;

struct LevelWindow {
    Dims64 first{};  // the window's first brick
    std::array<int, 3> size{0, 0, 0};
    std::int64_t offset = 0;  // first page-table entry
};

struct LodFrame {
    FvRenderParams params{};  // eye at the origin
    FvLodParams lod{};        // tile fields unset
    std::vector<FvLodLevel> levels;
    std::vector<LevelWindow> windows;
    std::size_t table_entries = 0;
    double h0 = 0;  // the smallest level-0 spacing, world units

    // The brick of page-table entry `entry`.
    BrickKey keyOf(std::size_t entry) const;
    // The entry of `key`, when the frame's window of its level holds it.
    std::optional<std::size_t> entryOf(const BrickKey& key) const;
};

// Page-table entries a frame may have before it is refused (the table and its request flags
// take 8 bytes each).
constexpr std::size_t kMaxTableEntries = std::size_t(1) << 26;

// The frame of `scene`'s camera over `pyramid`. InputError for a view the multi-resolution path
// cannot draw (orthographic, a window beyond kMaxTableEntries).
LodFrame makeLodFrame(const Scene& scene, const Pyramid& pyramid);

// level(t) of kernels/shared/lod.h, on the host (tests): the level a sample at distance t takes.
int levelAt(const LodFrame& frame, double t);

}  // namespace fracvol::lod
