// Reconstruction from the bricked lattice (kernels/shared/brick.h):
// trilinear values and gradients, nearest periods, and the per-voxel
// central-difference gradient that is precomputed once (on the flat staging
// lattice) so that shading a sample costs one more trilinear fetch instead of
// six.
//
// Samplers take an FvVolumeView: page table + pool. Cell and fractional
// offsets come from global voxel coordinates exactly as for a flat lattice,
// and the apron holds the same voxels, so the result is bit-identical to flat
// trilinear sampling; only the address of the 2x2x2 corners changes.
#ifndef FV_SHARED_VOLUME_H
#define FV_SHARED_VOLUME_H

#include "brick.h"
#include "types.h"

FV_NAMESPACE_BEGIN

typedef struct {
    // The pool: slots of fv_slot_voxels(brick_shift) voxels, x fastest within a slot.
    FV_GLOBAL const float* values;
    FV_GLOBAL const uint* gradients;       // d value / d voxel, packed (fv_pack_gradient); same indexing
    FV_GLOBAL const uchar* periods;        // attracting-cycle length, 0 = none/unknown
    FV_GLOBAL const uchar* slot_periodic;  // per slot: 1 when a voxel of it, apron included, has a period
    FV_GLOBAL const int* page_table;       // level-0 brick index -> slot, -1 = not resident
    FV_GLOBAL uchar* touched;              // per brick index, set to 1 when sampled (fv_touch); null: not recorded
    FV_GLOBAL uint* status;                // FV_STATUS_* bits; null: not recorded
    int dims_x;
    int dims_y;
    int dims_z;
    int brick_shift;  // bricks of 1 << brick_shift cells per axis
    int bricks_x;     // bricks along x and y (fv_bricks_along)
    int bricks_y;
    // Empty-space skipping (kernels/shared/macro_grid.h); occupancy 0 (null)
    // turns it off. One byte per cell, 0 = empty under the current transfer
    // function: the fine cells (x fastest), then from coarse_offset the
    // coarse cells (1 << FV_MACRO_COARSE_SHIFT fine cells per axis), then from
    // distance_offset the fine cells' distance bytes (the packets' lookups).
    FV_GLOBAL const uchar* occupancy;
    int macro_shift;  // fine cells of 1 << macro_shift voxels per axis
    int cells_x;      // fine cells along x and y
    int cells_y;
    int coarse_cells_x;
    int coarse_cells_y;
    int coarse_offset;
    int distance_offset;
    // per fine cell, the occupancy mask of its sub-cells (fv_sub_shift,
    // FV_SUB_MASK_WORDS words); null: no sub-cell tests
    FV_GLOBAL const uint* sub_masks;
} FvVolumeView;

FV_INLINE float fv_lerp(float a, float b, float t) { return a + (b - a) * t; }
FV_INLINE float4 fv_lerp4(float4 a, float4 b, float t) { return a + (b - a) * t; }

// Pool index of local voxel (lx, ly, lz) (each in [0, B]) of level-0 brick
// b = bx + bricks_x * (by + bricks_y * bz). A brick that is not resident sets FV_STATUS_BRICK_MISSING and
// reads slot 0 instead (valid memory, wrong values): the host turns the bit
// into an error or, later, a cache request.
FV_INLINE int fv_pool_index(const FvVolumeView* V, int b, int lx, int ly, int lz) {
    int slot = V->page_table[b];
    if (slot < 0) {
        if (V->status) fv_status_or(V->status, FV_STATUS_BRICK_MISSING);
        slot = 0;
    }
    const int e = fv_slot_edge(V->brick_shift);
    return slot * (e * e * e) + lx + e * (ly + e * lz);
}

// Cell of a voxel-space position: pool index of its low corner and
// fractional offsets. Positions are clamped to the lattice, so the box
// boundary samples its faces.
typedef struct {
    int base;   // pool index of the low corner
    int brick;  // level-0 brick index (page-table entry) the corners are read from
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
    const int ix = fv_cell_axis(p.x, V->dims_x, &c.tx);
    const int iy = fv_cell_axis(p.y, V->dims_y, &c.ty);
    const int iz = fv_cell_axis(p.z, V->dims_z, &c.tz);
    // cell i lies in brick i >> shift at local i & (B - 1); its corner i + 1 is
    // local <= B, inside the apron
    const int s = V->brick_shift, m = (1 << s) - 1;
    c.brick = (ix >> s) + V->bricks_x * ((iy >> s) + V->bricks_y * (iz >> s));
    c.base = fv_pool_index(V, c.brick, ix & m, iy & m, iz & m);
    return c;
}

// Trilinear value and gradient of a located cell: the ray caster locates a
// sample once (one page-table lookup) for classification and shading.
// The 2x2x2 corners at v (x, y, z strides 1, e, e^2 in a slot of edge e), blended trilinearly;
// the flat and the multi-resolution samplers (kernels/shared/lod.h) share these.
FV_INLINE float fv_slot_trilinear(FV_GLOBAL const float* v, int e, float tx, float ty, float tz) {
    const int sx = 1, sy = e, sz = e * e;
    float x00 = fv_lerp(v[0], v[sx], tx);
    float x10 = fv_lerp(v[sy], v[sy + sx], tx);
    float x01 = fv_lerp(v[sz], v[sz + sx], tx);
    float x11 = fv_lerp(v[sz + sy], v[sz + sy + sx], tx);
    return fv_lerp(fv_lerp(x00, x10, ty), fv_lerp(x01, x11, ty), tz);
}

FV_INLINE float4 fv_slot_trilinear_gradient(FV_GLOBAL const uint* g, int e, float tx, float ty, float tz) {
    const int sx = 1, sy = e, sz = e * e;
    float4 x00 = fv_lerp4(fv_unpack_gradient(g[0]), fv_unpack_gradient(g[sx]), tx);
    float4 x10 = fv_lerp4(fv_unpack_gradient(g[sy]), fv_unpack_gradient(g[sy + sx]), tx);
    float4 x01 = fv_lerp4(fv_unpack_gradient(g[sz]), fv_unpack_gradient(g[sz + sx]), tx);
    float4 x11 = fv_lerp4(fv_unpack_gradient(g[sz + sy]), fv_unpack_gradient(g[sz + sy + sx]), tx);
    return fv_lerp4(fv_lerp4(x00, x10, ty), fv_lerp4(x01, x11, ty), tz);
}

// Largest corner period and the trilinear weight of "has a period" (fv_cell_period).
FV_INLINE int fv_slot_trilinear_period(FV_GLOBAL const uchar* q, int e, float tx, float ty, float tz, float* inside) {
    const int sx = 1, sy = e, sz = e * e;
    const int p000 = q[0], p100 = q[sx], p010 = q[sy], p110 = q[sy + sx];
    const int p001 = q[sz], p101 = q[sz + sx], p011 = q[sz + sy], p111 = q[sz + sy + sx];
    float x00 = fv_lerp(p000 > 0 ? 1.0f : 0.0f, p100 > 0 ? 1.0f : 0.0f, tx);
    float x10 = fv_lerp(p010 > 0 ? 1.0f : 0.0f, p110 > 0 ? 1.0f : 0.0f, tx);
    float x01 = fv_lerp(p001 > 0 ? 1.0f : 0.0f, p101 > 0 ? 1.0f : 0.0f, tx);
    float x11 = fv_lerp(p011 > 0 ? 1.0f : 0.0f, p111 > 0 ? 1.0f : 0.0f, tx);
    *inside = fv_lerp(fv_lerp(x00, x10, ty), fv_lerp(x01, x11, ty), tz);
    return max(max(max(p000, p100), max(p010, p110)), max(max(p001, p101), max(p011, p111)));
}

FV_INLINE float fv_cell_value(const FvVolumeView* V, const FvCell* c) {
    return fv_slot_trilinear(V->values + c->base, fv_slot_edge(V->brick_shift), c->tx, c->ty, c->tz);
}

FV_INLINE float4 fv_cell_gradient(const FvVolumeView* V, const FvCell* c) {
    return fv_slot_trilinear_gradient(V->gradients + c->base, fv_slot_edge(V->brick_shift), c->tx, c->ty, c->tz);
}

// Interior colouring of a located cell: the largest period among its eight
// corners, and how much of the sample is inside (the trilinear blend of
// "this corner has a period"). Blending by that weight keeps the colour as
// smooth as the field; a nearest-voxel period would paint the voxel grid.
FV_INLINE int fv_cell_period(const FvVolumeView* V, const FvCell* c, float* inside) {
    return fv_slot_trilinear_period(V->periods + c->base, fv_slot_edge(V->brick_shift), c->tx, c->ty, c->tz, inside);
}

FV_INLINE float fv_sample_value(const FvVolumeView* V, float4 p) {
    FvCell c = fv_locate(V, p);
    return fv_cell_value(V, &c);
}

FV_INLINE float4 fv_sample_gradient(const FvVolumeView* V, float4 p) {
    FvCell c = fv_locate(V, p);
    return fv_cell_gradient(V, &c);
}

// Nearest voxel v = clamp(floor(p + 1/2), 0, n-1) per axis, read from the
// brick of p's trilinear cell i: v is i or i + 1 (the clamps agree at the
// faces), so it lies in that brick's slot, apron included. Every read of a
// sample therefore goes to one brick, which is what residency will need.
FV_INLINE int fv_nearest_axis(float p, int n, int shift, int* brick) {
    float t;
    const int i = fv_cell_axis(p, n, &t);
    const int v = clamp((int)floor(p + 0.5f), 0, n - 1);
    *brick = i >> shift;
    return v - (*brick << shift);
}

FV_INLINE int fv_nearest_period(const FvVolumeView* V, float4 p) {
    const int s = V->brick_shift;
    int bx, by, bz;
    const int lx = fv_nearest_axis(p.x, V->dims_x, s, &bx);
    const int ly = fv_nearest_axis(p.y, V->dims_y, s, &by);
    const int lz = fv_nearest_axis(p.z, V->dims_z, s, &bz);
    return (int)V->periods[fv_pool_index(V, bx + V->bricks_x * (by + V->bricks_y * bz), lx, ly, lz)];
}

// Bricks touched: a located cell's brick is flagged when it differs from the
// ray's previous one (*last, start with -1), so a ray writes a flag a few
// times, not once per sample (per-sample flags cost 50% of the frame on PoCL).
FV_INLINE void fv_touch(const FvVolumeView* V, const FvCell* c, int* last) {
    if (V->touched && c->brick != *last) {
        *last = c->brick;
        fv_flag_byte(V->touched + c->brick);
    }
}

// Central differences in voxel units; one-sided on the lattice faces.
FV_INLINE float fv_axis_difference(FV_GLOBAL const float* values, int index, int i, int n, int stride) {
    int lo = i > 0 ? index - stride : index;
    int hi = i < n - 1 ? index + stride : index;
    float h = (float)((i < n - 1 ? 1 : 0) + (i > 0 ? 1 : 0));
    return (values[hi] - values[lo]) / h;
}

FV_INLINE float4 fv_voxel_gradient(FV_GLOBAL const float* values, int nx, int ny, int nz, int x, int y, int z) {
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
