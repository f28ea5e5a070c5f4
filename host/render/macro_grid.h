#pragma once
// The min-max macro grid over a lattice and its per-transfer-function
// occupancy (see kernels/shared/macro_grid.h for the cell layout).
#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include "kernels/shared/volume.h"

namespace fracvol {

struct MacroGrid;

// A frame's skipping tables: frameOccupancy's and subCellMasks'.
struct FrameSkipping {
    std::vector<std::uint8_t> occupancy;   // empty: the frame does not skip
    std::vector<std::uint32_t> sub_masks;  // empty: no sub-cell tests
};

// The skipping tables of the last frame, re-used while the transfer function
// and the parameters they depend on stay the same (a moving camera), so that
// only the first frame pays for them (a few ms on the default scene, 17 ms on
// a dense volume with an empty corner). Lives in its MacroGrid: a new grid
// (new lattice or cell size) starts with an empty cache.
class FrameSkippingCache {
public:
    const FrameSkipping& get(const MacroGrid& grid, const std::vector<shared::FvLutEntry>& lut,
                             const shared::FvRenderParams& params);
    int computed() const { return computed_; }  // how often the tables were derived (tests)

private:
    bool valid_ = false;
    std::vector<shared::FvLutEntry> lut_;
    int skip_empty_ = 0, mode_ = 0, order_ = 0;
    float iso_value_ = 0, lut_min_ = 0, lut_scale_ = 0;
    FrameSkipping tables_;
    int computed_ = 0;
};

struct MacroGrid {
    int shift = -1;                   // cells of 1 << shift voxels per axis; -1: not built
    std::array<int, 3> cells{0, 0, 0};
    std::vector<float> minmax;        // 2 per cell (min, max), x fastest
    // the sub-cell level below (shared::fv_sub_shift), the same layout; empty
    // when fv_sub_bits(shift) is 0
    std::array<int, 3> sub_cells{0, 0, 0};
    std::vector<float> sub_minmax;
    FrameSkippingCache skipping;  // this grid's tables for the last frame's transfer function
    std::size_t size() const { return std::size_t(cells[0]) * cells[1] * cells[2]; }
};

// log2 of render.macro_cell (a power of two in [2, 64]); InputError otherwise.
int macroShift(int macro_cell);

// The grid's cell counts for a lattice (no values read).
std::array<int, 3> macroCells(const std::array<int, 3>& dims, int shift);

// Min/max over every cell, on the host with the shared per-cell function (the
// twin and tests; the OpenCL backend runs the same function in a kernel).
MacroGrid buildMacroGrid(const std::vector<float>& values, const std::array<int, 3>& dims, int shift);

// The grid of cells of 1 << shift voxels and its sub-cell level, each level's
// min/max from minmax_at(level shift): the host loop of buildMacroGrid or the
// OpenCL backend's kernel.
MacroGrid assembleMacroGrid(const std::array<int, 3>& dims, int shift,
                            const std::function<std::vector<float>(int shift)>& minmax_at);

// Answers "is extinction zero for every LUT entry a value in [lo, hi] can
// interpolate?" in O(1): a prefix count of entries with extinction > 0.
class LutRangeTable {
public:
    LutRangeTable(const std::vector<shared::FvLutEntry>& lut, const shared::FvRenderParams& params);
    bool empty(float lo, float hi) const;

private:
    std::vector<int> prefix_;  // prefix_[i]: entries j < i with extinction > 0
    double lut_min_, lut_scale_;
    int size_;
};

// Whether no value in [lo, hi] (a cell's min and max) can equal iso, with a
// margin for float rounding; a NaN cell ([-inf, inf]) never is.
bool isoOutside(float iso, float lo, float hi);

// One byte per cell: 1 when a sample in it may matter, 0 when it certainly
// does not: in composite mode, when it may have non-zero opacity under this
// transfer function; in isosurface mode (params.mode), when it may hold the
// iso value (isoOutside). The grid's cells first, then the coarse level's
// (FvVolumeView::coarse_offset), then the fine cells' distance bytes
// (skipDistances; FvVolumeView::distance_offset).
// The same emptiness test for cells met one by one (the multi-resolution bricks' cells as they
// are produced, host/lod): true when [lo, hi] certainly does not matter in this frame.
std::function<bool(float lo, float hi)> cellEmptinessTest(const std::vector<shared::FvLutEntry>& lut,
                                                         const shared::FvRenderParams& params);

std::vector<std::uint8_t> macroOccupancy(const MacroGrid& grid, const std::vector<shared::FvLutEntry>& lut,
                                         const shared::FvRenderParams& params);

// The sub-cell masks of the fine cells (FV_SUB_MASK_WORDS words per cell,
// kernels/shared/macro_grid.h) under this transfer function, by the same
// emptiness test as macroOccupancy; empty when the grid has no sub-cell level
// or the frame's pixels do not go through the packets (which alone test them).
std::vector<std::uint32_t> subCellMasks(const MacroGrid& grid, const std::vector<shared::FvLutEntry>& lut,
                                        const shared::FvRenderParams& params);

// Whether skipping can pass over anything: some fine cell is empty. When none
// is, the backends march without the skipping lookups (their per-cell cost
// would buy nothing), so a dense volume costs the same with skip_empty on.
bool anyEmptyCell(const std::vector<std::uint8_t>& occupancy, const MacroGrid& grid);

// A frame's skipping: the occupancy under its transfer function
// (macroOccupancy), or nothing when the ray casters do not skip at all
// (params.skip_empty off, or no fine cell empty: anyEmptyCell). Both backends
// decide with this, so they march the same samples.
std::vector<std::uint8_t> frameOccupancy(const MacroGrid& grid, const std::vector<shared::FvLutEntry>& lut,
                                         const shared::FvRenderParams& params);

// The distance bytes of the fine cells (kernels/shared/macro_grid.h) from
// their occupancy bytes (0: empty), `cells` per axis.
std::vector<std::uint8_t> skipDistances(const std::vector<std::uint8_t>& fine_occupancy, const std::array<int, 3>& cells);

// Cells of the coarse level (FV_MACRO_COARSE_SHIFT: 4^3 of the grid's cells).
std::array<int, 3> coarseCells(const MacroGrid& grid);

// v with the skipping fields set for this grid and occupancy table.
// sub_masks: subCellMasks' words, or null (no sub-cell tests).
shared::FvVolumeView skippingView(shared::FvVolumeView v, const MacroGrid& grid, const std::uint8_t* occupancy,
                                  const std::uint32_t* sub_masks);

}  // namespace fracvol

namespace fracvol {

struct BrickLayout;  // host/render/brick_pool.h

// The min/max of the lattice's cells of 1 << cell_shift voxels, gathered brick by brick as bricks
// are produced (ProducedBricks::cell_minmax), without a flat lattice; coarser levels are the
// unions of their 2^3 children's (a cell of 2M voxels covers exactly the voxels of its two
// children of M per axis, kernels/shared/macro_grid.h).
class BrickCellMinMax {
public:
    // Keeps the levels of `keep` (each >= cell_shift), filled brick by brick as bricks arrive (a
    // brick's coarser cells are unions of its own finer ones); a level past the brick shift is
    // kept as the brick shift's and coarsened when asked for. Empty `keep`: every level up to
    // the brick shift.
    BrickCellMinMax(const BrickLayout& layout, int cell_shift, const std::vector<int>& keep = {});
    int cellShift() const { return cell_shift_; }
    // One brick's cells as produceFractalBricks reports them ((B >> cell_shift)^3, x fastest).
    void add(int brick, const float* cell_minmax);
    // The grid at `shift` >= cellShift(): MacroGrid::minmax's layout (levels past the brick
    // shift coarsened on demand).
    std::vector<float> at(int shift) const;
    // at(shift), moving a kept level out instead of copying it (it is then gone): take the
    // coarser level first.
    std::vector<float> take(int shift);

private:
    std::array<int, 3> dims_;
    int brick_shift_;
    std::array<int, 3> bricks_;
    int cell_shift_;
    std::vector<std::vector<float>> levels_;  // [shift - cell_shift], up to the brick shift
};

// The grid's min/max one level coarser (shift + 1) from a level at `shift`.
std::vector<float> coarsenMinMax(const std::vector<float>& minmax, const std::array<int, 3>& dims, int shift);

}  // namespace fracvol
