#pragma once
// What one frame on several nodes needs beside the nodes themselves, the same whether the nodes
// are virtual (cluster_render) or MPI ranks (host/mpi): how many bricks a node's cache holds, the
// skipping tables made from the bricks' gathered min/max, and the bricks each tile needs.
#include <cstdint>
#include <vector>

#include "host/distrib/cluster_render.h"
#include "host/render/brick_pool.h"
#include "host/render/macro_grid.h"
#include "host/render/tiles.h"

namespace fracvol::distrib {

// Slots of one node's cache: config.cache_bytes' worth, or by default every brick of the volume
// as far as the nodes' share of memory allows.
int cacheSlots(const ClusterConfig& config, const BrickLayout& layout, const RenderBackend::Memory& memory);

// The finest cells skipping reads (the sub-cells), within a brick: the min/max a node gathers
// for each brick it produces.
int skippingCellShift(const FvRenderParams& params, const BrickLayout& layout);
// A BrickCellMinMax that keeps only the levels the frame's skipping tables read.
BrickCellMinMax frameCellMinMax(const FvRenderParams& params, const BrickLayout& layout);
// Bytes of one brick's cell min/max (what a node sends node 0 per brick it produced).
std::uint64_t cellMinMaxBytes(const FvRenderParams& params, const BrickLayout& layout);

// The frame's skipping tables from every brick's gathered min/max (taken out of `cells`); empty
// tables when the frame does not skip.
FrameSkipping frameSkipping(const FvRenderParams& params, const BrickLayout& layout, BrickCellMinMax& cells,
                            const std::vector<FvLutEntry>& lut);
std::uint64_t skipTableBytes(const FrameSkipping& skipping);

// The frame's tiles and, per tile, the bricks its rays may sample.
struct TilePlan {
    std::vector<Tile> tiles;
    std::vector<std::vector<int>> tile_bricks;
};
TilePlan planTiles(const FvRenderParams& params, const BrickLayout& layout, const FrameSkipping& skipping, int tile);

// InputError, naming the budget needed, when a tile needs more bricks than `slots` hold.
void checkTilesFit(int slots, std::uint64_t brick_bytes, const std::vector<Tile>& tiles,
                   const std::vector<std::vector<int>>& tile_bricks);
// Fills r.bricks_needed and r.max_tile_bricks.
void countNeeds(ClusterReport& r, const std::vector<std::vector<int>>& tile_bricks, int bricks);

}  // namespace fracvol::distrib
