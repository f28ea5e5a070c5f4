#include "host/render/backend.h"

#include <algorithm>
#include <chrono>

#include "host/render/brick_pool.h"

namespace fracvol {

namespace {
// Tiles of the whole-frame render: large, since one queue renders them all.
constexpr int kFrameTileSize = 128;
}  // namespace

FrameStats RenderBackend::render(const FvRenderParams& p, const std::vector<FvLutEntry>& lut,
                                 const std::vector<float4>& palette, Image& out, const ProgressFn& progress) {
    using Clock = std::chrono::steady_clock;
    FrameStats stats;
    const FrameSkipping none;
    const FrameSkipping* skipping = &none;
    if (p.skip_empty) {
        const auto ts = Clock::now();
        MacroGrid& grid = latticeMacroGrid(p.macro_shift);
        skipping = &grid.skipping.get(grid, lut, p);
        stats.skip_setup_seconds = std::chrono::duration<double>(Clock::now() - ts).count();
    }
    const BrickLayout layout = brickLayout({p.dims_x, p.dims_y, p.dims_z}, brickSize());
    std::vector<int> page_table, slot_brick;
    residentAll(layout, layout.count(), page_table, slot_brick);
    beginFrame(p, lut, palette, *skipping);
    const auto tiles = cutIntoTiles(p.width, p.height, kFrameTileSize);
    for (const Tile& tile : tiles) enqueueTile(tile, 0, page_table);
    for (std::size_t t = 0; t < tiles.size(); ++t) {
        const TileCounts c = takeTile();
        stats.samples += c.samples;
        stats.samples_skipped += c.skipped;
        stats.cells_visited += c.cells;
        stats.seconds += c.seconds;
        if (progress) progress(double(t + 1) / tiles.size());
    }
    stats.bricks_touched = finishFrame(out);
    stats.rays = std::uint64_t(p.width) * p.height;
    stats.bricks = std::uint64_t(layout.count());
    return stats;
}

}  // namespace fracvol
