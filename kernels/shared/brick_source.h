// Bricks produced one at a time, by id, without a flat lattice: a source
// fills the brick's apron block, and the slot is built from it alone.
//
// The apron block of brick b holds the voxels [o - 1, o + B + 1] per axis
// (o = b << shift, E = B + 3 of them), each the voxel at that index clamped
// to the lattice. The slot's B + 1 voxels are its interior [1, B + 1]; the
// extra voxel on either side is what the central-difference gradients of the
// slot's voxels read. Every value and every difference is the one the flat
// path computes (fv_voxel_gradient on the whole lattice, then
// fv_brick_fill_row), so the two pools are bit-identical
// (tests/brick_source_test.cpp).
#ifndef FV_SHARED_BRICK_SOURCE_H
#define FV_SHARED_BRICK_SOURCE_H

#include "brick.h"
#include "macro_grid.h"

FV_NAMESPACE_BEGIN

// Voxels per apron-block edge (B + 3) and per block.
FV_INLINE int fv_apron_edge(int shift) { return (1 << shift) + 3; }
FV_INLINE int fv_apron_voxels(int shift) {
    const int e = fv_apron_edge(shift);
    return e * e * e;
}

// The lattice voxel that apron index j (0 <= j < E) of a brick with origin o
// holds along an axis of n voxels.
FV_INLINE int fv_apron_voxel(int o, int j, int n) { return clamp(o - 1 + j, 0, n - 1); }

// One axis of a slot voxel's central difference: apron indices of the voxel,
// its low and high neighbour, and 1 / the divisor, as fv_axis_difference (the
// divisor is 1 or 2, so multiplying by 1 or 0.5 gives the quotient's bits, and
// costs far less than a division per axis and voxel).
typedef struct {
    int at;
    int lo;
    int hi;
    float inv_h;
} FvApronAxis;

FV_INLINE FvApronAxis fv_apron_axis(int o, int l, int n) {
    FvApronAxis a;
    const int v = min(o + l, n - 1);  // slot voxels past the lattice repeat its last one
    a.at = v - o + 1;
    a.lo = v > 0 ? a.at - 1 : a.at;
    a.hi = v < n - 1 ? a.at + 1 : a.at;
    a.inv_h = (v < n - 1 && v > 0) ? 0.5f : 1.0f;
    return a;
}

// Row (ly, lz) of brick `brick`'s slot `slot` from its apron block (values
// and periods, E^3 each, x fastest): the slot's values, packed gradients and
// periods, and the slot's slot_periodic byte (set, never cleared, as
// fv_brick_fill_row).
FV_INLINE void fv_brick_fill_row_from_apron(FV_GLOBAL const float* apron_values, FV_GLOBAL const uchar* apron_periods,
                                            int nx, int ny, int nz, int shift, int brick, int slot, int ly, int lz,
                                            FV_GLOBAL float* pool_values, FV_GLOBAL uint* pool_gradients,
                                            FV_GLOBAL uchar* pool_periods, FV_GLOBAL uchar* slot_periodic) {
    const int e = fv_slot_edge(shift), E = fv_apron_edge(shift);
    const FvBrickId id = fv_brick_id(brick, nx, ny, nz, shift);
    const int x0 = fv_brick_origin(id.x, shift, 0);
    const FvApronAxis ay = fv_apron_axis(fv_brick_origin(id.y, shift, 0), ly, ny);
    const FvApronAxis az = fv_apron_axis(fv_brick_origin(id.z, shift, 0), lz, nz);
    const int row = E * (ay.at + E * az.at);
    const int row_ylo = E * (ay.lo + E * az.at), row_yhi = E * (ay.hi + E * az.at);
    const int row_zlo = E * (ay.at + E * az.lo), row_zhi = E * (ay.at + E * az.hi);
    const int dst = slot * e * e * e + e * (ly + e * lz);
    int any_period = 0;
    for (int lx = 0; lx < e; ++lx) {
        const FvApronAxis ax = fv_apron_axis(x0, lx, nx);
        float4 g;
        g.x = (apron_values[row + ax.hi] - apron_values[row + ax.lo]) * ax.inv_h;
        g.y = (apron_values[row_yhi + ax.at] - apron_values[row_ylo + ax.at]) * ay.inv_h;
        g.z = (apron_values[row_zhi + ax.at] - apron_values[row_zlo + ax.at]) * az.inv_h;
        g.w = 0.0f;
        const uchar period = apron_periods[row + ax.at];
        pool_values[dst + lx] = apron_values[row + ax.at];
        pool_gradients[dst + lx] = fv_pack_gradient(g);
        pool_periods[dst + lx] = period;
        any_period |= period;
    }
    if (any_period) fv_flag_byte(slot_periodic + slot);
}

// Cells of 1 << cell_shift voxels (cell_shift <= shift) per brick edge: a
// brick's cells are those whose trilinear cells it owns.
FV_INLINE int fv_brick_cells_along(int shift, int cell_shift) { return 1 << (shift - cell_shift); }

// min and max of local cell (cx, cy, cz) of the brick in `slot`, over the
// same voxels as fv_macro_minmax of the lattice cell it is: the slot holds
// voxel min(o + l, n - 1) at local l. Returns 0 (and nothing) when the cell
// lies past the lattice's last cell.
FV_INLINE int fv_slot_cell_minmax(FV_GLOBAL const float* pool_values, int slot, int nx, int ny, int nz, int shift,
                                  int brick, int cell_shift, int cx, int cy, int cz, float* out_min, float* out_max) {
    const FvBrickId id = fv_brick_id(brick, nx, ny, nz, shift);
    const int m = 1 << cell_shift, per = fv_brick_cells_along(shift, cell_shift);
    const int gx = id.x * per + cx, gy = id.y * per + cy, gz = id.z * per + cz;
    if (gx >= fv_macro_cells(nx, cell_shift) || gy >= fv_macro_cells(ny, cell_shift) ||
        gz >= fv_macro_cells(nz, cell_shift))
        return 0;
    const int ox = fv_brick_origin(id.x, shift, 0), oy = fv_brick_origin(id.y, shift, 0),
              oz = fv_brick_origin(id.z, shift, 0);
    const int x0 = gx * m - ox, y0 = gy * m - oy, z0 = gz * m - oz;
    const int x1 = min(gx * m + m, nx - 1) - ox, y1 = min(gy * m + m, ny - 1) - oy, z1 = min(gz * m + m, nz - 1) - oz;
    const int e = fv_slot_edge(shift);
    fv_box_minmax(pool_values + slot * e * e * e, e, e, x0, y0, z0, x1, y1, z1, out_min, out_max);
    return 1;
}

FV_NAMESPACE_END

#endif  // FV_SHARED_BRICK_SOURCE_H
