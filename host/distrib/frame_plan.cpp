#include "host/distrib/frame_plan.h"

#include <algorithm>
#include <cstdio>
#include <string>

#include "host/common/error.h"
#include "host/render/tile_bricks.h"
#include "kernels/shared/brick_source.h"

namespace fracvol::distrib {

namespace {
// The nodes' pools together take at most this share of the backend's memory by default.
constexpr double kDefaultMemoryShare = 0.5;

std::string mib(std::uint64_t bytes) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f MiB", bytes / double(1 << 20));
    return buf;
}
}  // namespace

int cacheSlots(const ClusterConfig& c, const BrickLayout& layout, const RenderBackend::Memory& memory) {
    if (c.cache_bytes != 0)
        return static_cast<int>(
            std::min<std::uint64_t>(c.cache_bytes / brickBytes(layout), std::uint64_t(layout.count())));
    const std::uint64_t per_node = std::uint64_t(memory.total_bytes * kDefaultMemoryShare) / std::uint64_t(c.nodes);
    const std::uint64_t by_memory = per_node / brickBytes(layout);
    const std::uint64_t by_buffer = memory.max_buffer_bytes / (std::uint64_t(layout.slotVoxels()) * sizeof(float));
    return static_cast<int>(std::min<std::uint64_t>({std::uint64_t(layout.count()), by_memory, by_buffer}));
}

int skippingCellShift(const FvRenderParams& params, const BrickLayout& layout) {
    return std::min(shared::fv_sub_shift(params.macro_shift), layout.shift);
}

BrickCellMinMax frameCellMinMax(const FvRenderParams& params, const BrickLayout& layout) {
    const int cell_shift = skippingCellShift(params, layout);
    // the levels the frame's skipping tables read: the fine cells and their sub-cells
    return BrickCellMinMax(layout, cell_shift, std::vector<int>{cell_shift, params.macro_shift});
}

std::uint64_t cellMinMaxBytes(const FvRenderParams& params, const BrickLayout& layout) {
    const int per_brick = shared::fv_brick_cells_along(layout.shift, skippingCellShift(params, layout));
    return 2 * sizeof(float) * std::uint64_t(per_brick) * per_brick * per_brick;
}

FrameSkipping frameSkipping(const FvRenderParams& params, const BrickLayout& layout, BrickCellMinMax& cells,
                            const std::vector<FvLutEntry>& lut) {
    if (!params.skip_empty) return {};
    MacroGrid grid;
    grid.shift = params.macro_shift;
    grid.cells = macroCells(layout.dims, params.macro_shift);
    grid.minmax = cells.take(params.macro_shift);  // the coarser first (take)
    if (shared::fv_sub_bits(params.macro_shift) > 0) {
        grid.sub_cells = macroCells(layout.dims, shared::fv_sub_shift(params.macro_shift));
        grid.sub_minmax = cells.take(shared::fv_sub_shift(params.macro_shift));
    }
    return grid.skipping.get(grid, lut, params);
}

std::uint64_t skipTableBytes(const FrameSkipping& skipping) {
    return skipping.occupancy.size() + skipping.sub_masks.size() * sizeof(std::uint32_t);
}

TilePlan planTiles(const FvRenderParams& params, const BrickLayout& layout, const FrameSkipping& skipping, int tile) {
    TilePlan plan;
    const std::vector<std::uint8_t> may_sample = bricksThatMaySample(layout, skipping, params);
    plan.tiles = cutIntoTiles(params.width, params.height, tile);
    plan.tile_bricks.resize(plan.tiles.size());
    for (std::size_t t = 0; t < plan.tiles.size(); ++t)
        plan.tile_bricks[t] = tileBricks(params, layout, plan.tiles[t], may_sample);
    return plan;
}

void checkTilesFit(int slots, std::uint64_t brick_bytes, const std::vector<Tile>& tiles,
                   const std::vector<std::vector<int>>& tile_bricks) {
    std::size_t worst = 0;
    for (std::size_t t = 0; t < tiles.size(); ++t)
        if (tile_bricks[t].size() > tile_bricks[worst].size()) worst = t;
    if (tiles.empty()) return;
    const int need = static_cast<int>(tile_bricks[worst].size());
    if (need > slots) {
        const Tile& w = tiles[worst];
        throw InputError("--cache-mb " + mib(std::uint64_t(slots) * brick_bytes) + " holds " + std::to_string(slots) +
                         " bricks, but the tile at (" + std::to_string(w.x) + ", " + std::to_string(w.y) +
                         ") needs " + std::to_string(need) + ": give --cache-mb at least " +
                         mib(std::uint64_t(need) * brick_bytes));
    }
}

void countNeeds(ClusterReport& r, const std::vector<std::vector<int>>& tile_bricks, int bricks) {
    std::vector<std::uint8_t> needed(std::size_t(bricks), 0);
    r.max_tile_bricks = 0;
    for (const auto& set : tile_bricks) {
        for (int b : set) needed[b] = 1;
        r.max_tile_bricks = std::max(r.max_tile_bricks, static_cast<int>(set.size()));
    }
    r.bricks_needed = static_cast<int>(std::count(needed.begin(), needed.end(), 1));
}

}  // namespace fracvol::distrib
