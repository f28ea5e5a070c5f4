#pragma once
// Which bricks a tile's rays can sample, found before the tile is rendered so
// that every one is resident and a ray never reads a missing brick (the
// kernels would flag it: FV_STATUS_BRICK_MISSING). Pure: no device, no data
// but the frame's skipping tables.
#include <cstdint>
#include <vector>

#include "host/render/brick_pool.h"
#include "host/render/macro_grid.h"
#include "host/render/tiles.h"
#include "kernels/shared/types.h"

namespace fracvol {

// Per brick, 1 when a ray of this frame may take a sample in it: with skipping (the frame's
// occupancy, frameOccupancy) in composite and MIP modes, when one of the fine macro cells its
// trilinear cells lie in is occupied, because those marches take no sample in an empty fine cell;
// without skipping, and in isosurface mode (fv_find_iso samples the ends of every skipped run to
// see a sign change across it), every brick. Empty bricks are never fetched.
std::vector<std::uint8_t> bricksThatMaySample(const BrickLayout& layout, const FrameSkipping& skipping,
                                              const shared::FvRenderParams& params);

// The bricks (ascending indices) whose voxels the rays through `tile`'s pixels can read: the
// tile's frustum (the camera's rays through the tile's pixel edges, in front of the eye) against
// each brick's voxel box widened by a voxel, among those bricksThatMaySample allows. Conservative:
// it may name a brick no ray reads, never the other way round (tests/cluster_render_test.cpp
// checks it against the bricks the ray casters touch).
std::vector<int> tileBricks(const shared::FvRenderParams& params, const BrickLayout& layout, const Tile& tile,
                            const std::vector<std::uint8_t>& may_sample);

}  // namespace fracvol
