// Min-max macro cells for empty-space skipping.
//
// Macro cell (cx, cy, cz) of M = 1 << shift voxels per axis owns the trilinear
// cells whose corner index i (as fv_locate computes it, i in [0, n-2]) has
// i >> shift == c, so a sample position in macro cell c reads only voxels
// [c*M, c*M + M] (inclusive: the one-voxel overlap of trilinear
// reconstruction). Its min/max are taken over exactly those voxels, so they
// bound every value a sample in the cell can reconstruct.
//
// Emptiness is per transfer function: a cell is empty when every LUT entry its
// [min, max] can interpolate has zero extinction; then each of its samples
// classifies to alpha 0 and skipping it changes nothing. The host derives
// the per-cell occupancy bytes from the min/max whenever the transfer
// function changes (host/render/macro_grid.h), without touching voxels.
#ifndef FV_SHARED_MACRO_GRID_H
#define FV_SHARED_MACRO_GRID_H

#include "volume.h"

FV_NAMESPACE_BEGIN

// Macro cells along an axis of n >= 2 voxels.
FV_INLINE int fv_macro_cells(int n, int shift) { return ((n - 2) >> shift) + 1; }

// min and max over the box [x0, x1] x [y0, y1] x [z0, z1] of an array with rows of sx and
// slices of sx * sy values; a NaN makes it [-inf, +inf], i.e. never empty.
FV_INLINE void fv_box_minmax(FV_GLOBAL const float* values, int sx, int sy, int x0, int y0, int z0, int x1, int y1,
                             int z1, float* out_min, float* out_max) {
    float lo = FV_INFINITY, hi = -FV_INFINITY;
    int nan_seen = 0;
    for (int z = z0; z <= z1; ++z)
        for (int y = y0; y <= y1; ++y) {
            FV_GLOBAL const float* row = values + sx * (y + sy * z);
            for (int x = x0; x <= x1; ++x) {
                float v = row[x];
                if (isnan(v)) nan_seen = 1;
                lo = fmin(lo, v);
                hi = fmax(hi, v);
            }
        }
    if (nan_seen) {
        lo = -FV_INFINITY;
        hi = FV_INFINITY;
    }
    *out_min = lo;
    *out_max = hi;
}

// min and max over the voxels of macro cell (cx, cy, cz) of the flat lattice.
FV_INLINE void fv_macro_minmax(FV_GLOBAL const float* values, int nx, int ny, int nz, int shift, int cx, int cy,
                               int cz, float* out_min, float* out_max) {
    const int m = 1 << shift;
    const int x0 = cx * m, y0 = cy * m, z0 = cz * m;
    fv_box_minmax(values, nx, ny, x0, y0, z0, min(x0 + m, nx - 1), min(y0 + m, ny - 1), min(z0 + m, nz - 1), out_min,
                  out_max);
}

// The macro cell of one axis of a voxel-space position: the same clamping as
// fv_cell_axis, so it names the cell whose voxels fv_sample_value reads.
// Non-decreasing in p, which the run computation below relies on.
FV_INLINE int fv_macro_axis(float p, int n, int shift) {
    float f = clamp(p, 0.0f, (float)(n - 1));
    return min((int)f, n - 2) >> shift;
}

typedef struct {
    int x, y, z;
    int index;  // x + cells_x * (y + cells_y * z) at the cell's level
} FvMacroCell;

// The cell of a position at a level of cells of 1 << shift voxels.
FV_INLINE FvMacroCell fv_macro_cell_at(const FvVolumeView* V, float4 p, int shift, int cells_x, int cells_y) {
    FvMacroCell c;
    c.x = fv_macro_axis(p.x, V->dims_x, shift);
    c.y = fv_macro_axis(p.y, V->dims_y, shift);
    c.z = fv_macro_axis(p.z, V->dims_z, shift);
    c.index = c.x + cells_x * (c.y + cells_y * c.z);
    return c;
}

FV_INLINE FvMacroCell fv_macro_cell(const FvVolumeView* V, float4 p) {
    return fv_macro_cell_at(V, p, V->macro_shift, V->cells_x, V->cells_y);
}

// The coarse level: FV_MACRO_COARSE_SHIFT more bits, i.e. 4^3 fine cells. A
// coarse cell is empty when all its fine cells are; its voxels are the union
// of theirs, because fv_macro_axis at shift + 2 is the fine index >> 2.
#define FV_MACRO_COARSE_SHIFT 2

// The sub-cell level, below the fine cells: sub-cells of 1 << fv_sub_shift
// voxels per axis, 4^3 of them per fine cell (2^3 in cells of 4 voxels;
// none in cells of 2). The same ownership rule as the other levels (a
// trilinear cell with corner index i lies in sub-cell i >> fv_sub_shift), so
// a sub-cell's voxels are [s*S, s*S + S] and its min/max bound every sample
// in it. Per fine cell, the occupancy of its sub-cells under the transfer
// function is a 64-bit mask in FV_SUB_MASK_WORDS 32-bit words, low word
// first: bit sx + n * (sy + n * sz) for sub-cell (sx, sy, sz) within the
// cell, n = 1 << fv_sub_bits. The packet ray caster takes no sample that
// lies in an empty sub-cell: it would classify to alpha 0.
FV_INLINE int fv_sub_shift(int macro_shift) { return max(macro_shift - 2, 1); }
// log2 of the sub-cells per axis of a fine cell (0: the level is absent)
FV_INLINE int fv_sub_bits(int macro_shift) { return macro_shift - fv_sub_shift(macro_shift); }
#define FV_SUB_MASK_WORDS 2

// The distance bytes, one per fine cell, after the coarse level
// (FvVolumeView::distance_offset): d, the Chebyshev distance in fine cells
// to the nearest cell of the other class (empty or not), capped at
// FV_DISTANCE_MAX, plus FV_DISTANCE_NON_EMPTY for a non-empty cell. Every
// cell within distance d - 1 of the cell, i.e. the cube of 2d - 1 cells per
// axis around it, is of the cell's class: the packet ray caster takes a
// whole run through that cube with one lookup.
#define FV_DISTANCE_MAX 127
#define FV_DISTANCE_NON_EMPTY 128

FV_NAMESPACE_END

#endif  // FV_SHARED_MACRO_GRID_H
