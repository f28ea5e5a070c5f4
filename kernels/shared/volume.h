// Reconstruction from the lattice: trilinear values and gradients, nearest
// periods, and the per-voxel central-difference gradient that is precomputed
// once so that shading a sample costs one more trilinear fetch instead of six.
//
// Samplers take an FvVolumeView, so that a bricked volume (page table + pool)
// can replace the single lattice without touching the ray caster.
#ifndef FV_SHARED_VOLUME_H
#define FV_SHARED_VOLUME_H

#include "types.h"

FV_NAMESPACE_BEGIN

typedef struct {
    FV_GLOBAL const float* values;      // dims_x * dims_y * dims_z, x fastest
    FV_GLOBAL const float4* gradients;  // xyz: d value / d voxel; same indexing
    FV_GLOBAL const uchar* periods;     // attracting-cycle length, 0 = none/unknown
    int dims_x;
    int dims_y;
    int dims_z;
    // Empty-space skipping (kernels/shared/macro_grid.h); occupancy 0 (null)
    // turns it off. One byte per cell, 0 = empty under the current transfer
    // function: the fine cells (x fastest), then from coarse_offset the
    // coarse cells (FV_MACRO_COARSE fine cells per axis).
    FV_GLOBAL const uchar* occupancy;
    int macro_shift;  // fine cells of 1 << macro_shift voxels per axis
    int cells_x;      // fine cells along x and y
    int cells_y;
    int coarse_cells_x;
    int coarse_cells_y;
    int coarse_offset;
} FvVolumeView;

FV_INLINE float fv_lerp(float a, float b, float t) { return a + (b - a) * t; }
FV_INLINE float4 fv_lerp4(float4 a, float4 b, float t) { return a + (b - a) * t; }

// Cell of a voxel-space position: corner index and fractional offsets.
// Positions are clamped to the lattice, so the box boundary samples its faces.
typedef struct {
    int base;
    float tx;
    float ty;
    float tz;
} FvCell;

FV_INLINE int fv_cell_axis(float p, int n, float* t) {
    float f = clamp(p, 0.0f, (float)(n - 1));
    int i = min((int)f, n - 2);
    *t = f - (float)i;
    return i;
}

FV_INLINE FvCell fv_locate(const FvVolumeView* V, float4 p) {
    FvCell c;
    int ix = fv_cell_axis(p.x, V->dims_x, &c.tx);
    int iy = fv_cell_axis(p.y, V->dims_y, &c.ty);
    int iz = fv_cell_axis(p.z, V->dims_z, &c.tz);
    c.base = ix + V->dims_x * (iy + V->dims_y * iz);
    return c;
}

FV_INLINE float fv_sample_value(const FvVolumeView* V, float4 p) {
    FvCell c = fv_locate(V, p);
    const int sx = 1, sy = V->dims_x, sz = V->dims_x * V->dims_y;
    FV_GLOBAL const float* v = V->values + c.base;
    float x00 = fv_lerp(v[0], v[sx], c.tx);
    float x10 = fv_lerp(v[sy], v[sy + sx], c.tx);
    float x01 = fv_lerp(v[sz], v[sz + sx], c.tx);
    float x11 = fv_lerp(v[sz + sy], v[sz + sy + sx], c.tx);
    return fv_lerp(fv_lerp(x00, x10, c.ty), fv_lerp(x01, x11, c.ty), c.tz);
}

FV_INLINE float4 fv_sample_gradient(const FvVolumeView* V, float4 p) {
    FvCell c = fv_locate(V, p);
    const int sx = 1, sy = V->dims_x, sz = V->dims_x * V->dims_y;
    FV_GLOBAL const float4* g = V->gradients + c.base;
    float4 x00 = fv_lerp4(g[0], g[sx], c.tx);
    float4 x10 = fv_lerp4(g[sy], g[sy + sx], c.tx);
    float4 x01 = fv_lerp4(g[sz], g[sz + sx], c.tx);
    float4 x11 = fv_lerp4(g[sz + sy], g[sz + sy + sx], c.tx);
    return fv_lerp4(fv_lerp4(x00, x10, c.ty), fv_lerp4(x01, x11, c.ty), c.tz);
}

FV_INLINE int fv_nearest_period(const FvVolumeView* V, float4 p) {
    int ix = clamp((int)floor(p.x + 0.5f), 0, V->dims_x - 1);
    int iy = clamp((int)floor(p.y + 0.5f), 0, V->dims_y - 1);
    int iz = clamp((int)floor(p.z + 0.5f), 0, V->dims_z - 1);
    return (int)V->periods[ix + V->dims_x * (iy + V->dims_y * iz)];
}

// Central differences in voxel units; one-sided on the lattice faces.
FV_INLINE float fv_axis_difference(FV_GLOBAL const float* values, int index, int i, int n, int stride) {
    int lo = i > 0 ? index - stride : index;
    int hi = i < n - 1 ? index + stride : index;
    float h = (float)((i < n - 1 ? 1 : 0) + (i > 0 ? 1 : 0));
    return (values[hi] - values[lo]) / h;
}

FV_INLINE float4 fv_voxel_gradient(FV_GLOBAL const float* values, int nx, int ny, int nz, int x, int y,
                                   int z) {
    int index = x + nx * (y + ny * z);
    float4 g;
    g.x = fv_axis_difference(values, index, x, nx, 1);
    g.y = fv_axis_difference(values, index, y, ny, nx);
    g.z = fv_axis_difference(values, index, z, nz, nx * ny);
    g.w = 0.0f;
    return g;
}

FV_NAMESPACE_END

#endif  // FV_SHARED_VOLUME_H
