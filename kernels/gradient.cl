// Per-voxel central-difference gradients, precomputed once per lattice.
#include "shared/volume.h"

__kernel void fv_voxel_gradients(__global const float* values, __global float4* gradients, int nx, int ny,
                                 int nz) {
    const int x = get_global_id(0), y = get_global_id(1), z = get_global_id(2);
    if (x >= nx || y >= ny || z >= nz) return;
    gradients[x + nx * (y + ny * z)] = fv_voxel_gradient(values, nx, ny, nz, x, y, z);
}
