// Builds the brick pool from the flat staging lattice: one work-item per
// pool voxel (slot, local voxel); slot_brick names the brick each slot holds.
#include "shared/brick.h"

__kernel void fv_build_bricks(__global const float* values, __global const float4* gradients,
                              __global const uchar* periods, int nx, int ny, int nz, int shift,
                              __global const int* slot_brick, int slots, __global float* pool_values,
                              __global float4* pool_gradients, __global uchar* pool_periods) {
    const int i = get_global_id(0);
    const int per_slot = fv_slot_voxels(shift);
    if (i >= slots * per_slot) return;
    const int slot = i / per_slot;
    const int brick = slot_brick[slot];
    if (brick < 0) return;
    fv_brick_fill_voxel(values, gradients, periods, nx, ny, nz, shift, brick, slot, i - slot * per_slot,
                        pool_values, pool_gradients, pool_periods);
}
