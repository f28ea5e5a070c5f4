// Builds the brick pool from the flat staging lattice: one work-item per slot
// row (global id 0: ly + (B+1) * lz, id 1: slot); slot_brick names the brick
// each slot holds (-1: free).
#include "shared/brick.h"

__kernel void fv_build_bricks(__global const float* values, __global const float4* gradients,
                              __global const uchar* periods, int nx, int ny, int nz, int shift,
                              __global const int* slot_brick, int slots, __global float* pool_values,
                              __global uint* pool_gradients, __global uchar* pool_periods,
                              __global uchar* slot_periodic) {
    const int row = get_global_id(0), slot = get_global_id(1);
    const int e = fv_slot_edge(shift);
    if (row >= e * e || slot >= slots) return;
    const int brick = slot_brick[slot];
    if (brick < 0) return;
    fv_brick_fill_row(values, gradients, periods, nx, ny, nz, shift, brick, slot, row % e, row / e, pool_values,
                      pool_gradients, pool_periods, slot_periodic);
}
