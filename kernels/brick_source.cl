// Bricks produced by id (kernels/shared/brick_source.h): the fractal over a
// batch of bricks' apron blocks, the slots built from them, and the slots'
// cell min/max for empty-space skipping. No flat lattice is involved.
#include "shared/brick_source.h"
#include "shared/fractal.h"

// The fractal at the voxels of `count` apron blocks: one work-item per
// FV_LANES consecutive voxels of a block (global id 0), one block per id 1.
// The slice coordinates are the expressions of fv_fractal_lattice, so a
// voxel's value and period are the flat lattice's, bit for bit.
__kernel void fv_fractal_apron(__constant FvFractalParams* P, __global const int* bricks, int count, int shift,
                               __global float* apron_values, __global uchar* apron_periods,
                               __global uint* iterations) {
    const int packet = get_global_id(0), k = get_global_id(1);
    const int E = fv_apron_edge(shift), n = fv_apron_voxels(shift);
    const int packets = (n + FV_LANES - 1) / FV_LANES;
    const int first = packet * FV_LANES;
    if (packet >= packets || k >= count) return;
    const FvBrickId id = fv_brick_id(bricks[k], P->dims_x, P->dims_y, P->dims_z, shift);
    const fv_lanei j = min(FV_LANEI(first) + FV_CONVERT_LANEI(FV_LANE_INDEX), FV_LANEI(n - 1));
    const fv_lanei jx = j % E, jy = (j / E) % E, jz = j / (E * E);
    const fv_lanei gx = clamp(FV_LANEI(fv_brick_origin(id.x, shift, 0) - 1) + jx, 0, P->dims_x - 1);
    const fv_lanei gy = clamp(FV_LANEI(fv_brick_origin(id.y, shift, 0) - 1) + jy, 0, P->dims_y - 1);
    const fv_lanei gz = clamp(FV_LANEI(fv_brick_origin(id.z, shift, 0) - 1) + jz, 0, P->dims_z - 1);
    const FvFractalLanes f =
        fv_fractal_lanes(P, P->box_min.x + FV_CONVERT_LANEF(gx) * P->spacing.x,
                         P->box_min.y + FV_CONVERT_LANEF(gy) * P->spacing.y,
                         P->box_min.z + FV_CONVERT_LANEF(gz) * P->spacing.z);
    float vs[FV_LANES];
    int ps[FV_LANES], is[FV_LANES];
    FV_LANE_STORE(f.value, vs);
    FV_LANE_STORE(f.period, ps);
    FV_LANE_STORE(f.iterations, is);
    const int valid = min(FV_LANES, n - first);
    __global float* values = apron_values + (size_t)k * n + first;
    __global uchar* periods = apron_periods + (size_t)k * n + first;
    uint useful = 0;
    for (int i = 0; i < valid; ++i) {
        values[i] = vs[i];
        periods[i] = (uchar)min(ps[i], 255);
        useful += (uint)is[i];
    }
    iterations[k * packets + packet] = useful;
}

// The slots of a batch from their apron blocks: one work-item per slot row
// (global id 0: ly + (B+1) * lz, id 1: the batch entry).
__kernel void fv_bricks_from_apron(__global const float* apron_values, __global const uchar* apron_periods, int nx,
                                   int ny, int nz, int shift, __global const int* bricks, __global const int* slots,
                                   int count, __global float* pool_values, __global uint* pool_gradients,
                                   __global uchar* pool_periods, __global uchar* slot_periodic) {
    const int row = get_global_id(0), k = get_global_id(1);
    const int e = fv_slot_edge(shift);
    if (row >= e * e || k >= count) return;
    const size_t n = (size_t)fv_apron_voxels(shift);
    fv_brick_fill_row_from_apron(apron_values + k * n, apron_periods + k * n, nx, ny, nz, shift, bricks[k], slots[k],
                                 row % e, row / e, pool_values, pool_gradients, pool_periods, slot_periodic);
}

// Clears the slot_periodic bytes of a batch's slots before fv_bricks_from_apron
// sets them again where the new bricks have periods.
__kernel void fv_clear_slot_flags(__global const int* slots, int count, __global uchar* slot_periodic) {
    const int k = get_global_id(0);
    if (k < count) slot_periodic[slots[k]] = 0;
}

// The min/max of the cells of 1 << cell_shift voxels of a batch's slots: one
// work-item per cell of a brick (global id 0, x fastest), one per batch entry
// (id 1); 2 floats per cell at (k * cells per brick + cell), +inf/-inf for
// cells past the lattice.
__kernel void fv_slot_cells_minmax(__global const float* pool_values, int nx, int ny, int nz, int shift,
                                   __global const int* bricks, __global const int* slots, int count, int cell_shift,
                                   __global float* out) {
    const int c = get_global_id(0), k = get_global_id(1);
    const int per = fv_brick_cells_along(shift, cell_shift), cells = per * per * per;
    if (c >= cells || k >= count) return;
    float lo = FV_INFINITY, hi = -FV_INFINITY;
    fv_slot_cell_minmax(pool_values, slots[k], nx, ny, nz, shift, bricks[k], cell_shift, c % per, (c / per) % per,
                        c / (per * per), &lo, &hi);
    out[2 * ((size_t)k * cells + c) + 0] = lo;
    out[2 * ((size_t)k * cells + c) + 1] = hi;
}
