// Bricks of any level of the pyramid, made by id (docs/lod.md). The host turns a brick id
// (level, x, y, z; 64-bit coordinates) into a job: the slice position of its apron block's first
// voxel, the level's spacing, and per axis the apron indices [lo, hi] that lie on the level's
// lattice (voxel o - 1 + j of the level, clamped to [0, n - 1], is apron index clamp(j, lo, hi)).
// Everything below is local to the brick, so no index exceeds the brick and a level may have
// 2^40 voxels per axis. The slot and its cell min/max follow kernels/shared/brick_source.h.
#ifndef FV_SHARED_LOD_BRICKS_H
#define FV_SHARED_LOD_BRICKS_H

#include "brick_source.h"
#include "macro_grid.h"

FV_NAMESPACE_BEGIN

// Per brick of a batch: 6 ints (lo x y z, hi x y z) and 6 reals (first voxel x y z, spacing x y z).
#define FV_LOD_JOB_INTS 6
#define FV_LOD_JOB_REALS 6

// One axis of a slot voxel's central difference, from the apron bounds.
FV_INLINE FvApronAxis fv_lod_apron_axis(int l, int lo, int hi) {
    FvApronAxis a;
    a.at = min(l + 1, hi);  // slot voxels past the lattice repeat its last one
    a.lo = a.at > lo ? a.at - 1 : a.at;
    a.hi = a.at < hi ? a.at + 1 : a.at;
    a.inv_h = (a.at < hi && a.at > lo) ? 0.5f : 1.0f;
    return a;
}

// Voxel (lx, ly, lz) of `slot` from the brick's apron block, as fv_brick_fill_row_from_apron: the
// value, the packed central difference, the period. One voxel a work-item, x fastest, so that
// neighbouring work-items read neighbouring apron voxels (PoCL vectorises across them).
FV_INLINE void fv_lod_fill_voxel(FV_GLOBAL const float* apron_values, FV_GLOBAL const uchar* apron_periods,
                                 FV_GLOBAL const int* bounds, int shift, int slot, int lx, int ly, int lz,
                                 FV_GLOBAL float* pool_values, FV_GLOBAL uint* pool_gradients,
                                 FV_GLOBAL uchar* pool_periods) {
    const int e = fv_slot_edge(shift), E = fv_apron_edge(shift);
    const FvApronAxis ax = fv_lod_apron_axis(lx, bounds[0], bounds[3]);
    const FvApronAxis ay = fv_lod_apron_axis(ly, bounds[1], bounds[4]);
    const FvApronAxis az = fv_lod_apron_axis(lz, bounds[2], bounds[5]);
    const int row = E * (ay.at + E * az.at);
    const int row_ylo = E * (ay.lo + E * az.at), row_yhi = E * (ay.hi + E * az.at);
    const int row_zlo = E * (ay.at + E * az.lo), row_zhi = E * (ay.at + E * az.hi);
    const int dst = slot * e * e * e + lx + e * (ly + e * lz);
    float4 g;
    g.x = (apron_values[row + ax.hi] - apron_values[row + ax.lo]) * ax.inv_h;
    g.y = (apron_values[row_yhi + ax.at] - apron_values[row_ylo + ax.at]) * ay.inv_h;
    g.z = (apron_values[row_zhi + ax.at] - apron_values[row_zlo + ax.at]) * az.inv_h;
    g.w = 0.0f;
    pool_values[dst] = apron_values[row + ax.at];
    pool_gradients[dst] = fv_pack_gradient(g);
    pool_periods[dst] = apron_periods[row + ax.at];
}

// Row (ly, lz) of `slot` (the twin's loop over fv_lod_fill_voxel).
FV_INLINE void fv_lod_fill_row(FV_GLOBAL const float* apron_values, FV_GLOBAL const uchar* apron_periods,
                               FV_GLOBAL const int* bounds, int shift, int slot, int ly, int lz,
                               FV_GLOBAL float* pool_values, FV_GLOBAL uint* pool_gradients,
                               FV_GLOBAL uchar* pool_periods) {
    const int e = fv_slot_edge(shift);
    for (int lx = 0; lx < e; ++lx)
        fv_lod_fill_voxel(apron_values, apron_periods, bounds, shift, slot, lx, ly, lz, pool_values, pool_gradients,
                          pool_periods);
}

// min and max of occupancy cell (cx, cy, cz) of 1 << cell_shift voxels of `slot`, over the voxels
// its samples read; 0 when the cell lies past the level's last trilinear cell.
FV_INLINE int fv_lod_cell_minmax(FV_GLOBAL const float* pool_values, FV_GLOBAL const int* bounds, int shift,
                                 int slot, int cell_shift, int cx, int cy, int cz, float* out_min, float* out_max) {
    const int m = 1 << cell_shift;
    // the last slot voxel on the lattice is apron index hi, slot index hi - 1
    const int lx = bounds[3] - 1, ly = bounds[4] - 1, lz = bounds[5] - 1;
    const int x0 = cx * m, y0 = cy * m, z0 = cz * m;
    if (x0 >= lx || y0 >= ly || z0 >= lz) return 0;
    const int e = fv_slot_edge(shift);
    fv_box_minmax(pool_values + slot * e * e * e, e, e, x0, y0, z0, min(x0 + m, lx), min(y0 + m, ly),
                  min(z0 + m, lz), out_min, out_max);
    return 1;
}

FV_NAMESPACE_END

#endif  // FV_SHARED_LOD_BRICKS_H
