// Fractal lattice: one work-item per FV_LANES consecutive voxels along x.
#include "shared/fractal.h"

__kernel void fv_fractal_lattice(__constant FvFractalParams* P, __global float* values,
                                 __global uchar* periods, __global uint* iterations) {
    const int gx = get_global_id(0), y = get_global_id(1), z = get_global_id(2);
    const int x0 = gx * FV_LANES;
    if (x0 >= P->dims_x || y >= P->dims_y || z >= P->dims_z) return;

    fv_lanef px = P->box_min.x + (FV_LANEF((float)x0) + FV_LANE_INDEX) * P->spacing.x;
    FvFractalLanes f = fv_fractal_lanes(P, px, FV_LANEF(P->box_min.y + (float)y * P->spacing.y),
                                        FV_LANEF(P->box_min.z + (float)z * P->spacing.z));

    // store; the last packet of a row may be partial
    const int row = P->dims_x * (y + P->dims_y * z);
    const int count = min(FV_LANES, P->dims_x - x0);
    float vs[FV_LANES];
    int ps[FV_LANES], its[FV_LANES];
#if FV_LANES == 16
    vstore16(f.value, 0, vs);
    vstore16(f.period, 0, ps);
    vstore16(f.iterations, 0, its);
#else
    vstore8(f.value, 0, vs);
    vstore8(f.period, 0, ps);
    vstore8(f.iterations, 0, its);
#endif
    uint useful = 0;
    for (int i = 0; i < count; ++i) {
        values[row + x0 + i] = vs[i];
        periods[row + x0 + i] = (uchar)min(ps[i], 255);
        useful += (uint)its[i];
    }
    iterations[gx + get_global_size(0) * (y + P->dims_y * z)] = useful;
}

// The fractal at arbitrary slice points (xyz of `points`), FV_LANES points per
// work-item: per-point values, periods and iteration counts, for probing and tests.
__kernel void fv_fractal_points(__constant FvFractalParams* P, __global const float4* points, int count,
                                __global float* values, __global int* periods, __global int* iterations) {
    const int first = get_global_id(0) * FV_LANES;
    if (first >= count) return;
    float xs[FV_LANES], ys[FV_LANES], zs[FV_LANES];
    for (int i = 0; i < FV_LANES; ++i) {
        float4 q = points[min(first + i, count - 1)];
        xs[i] = q.x;
        ys[i] = q.y;
        zs[i] = q.z;
    }
#if FV_LANES == 16
    FvFractalLanes f = fv_fractal_lanes(P, vload16(0, xs), vload16(0, ys), vload16(0, zs));
    float vs[16];
    int ps[16], its[16];
    vstore16(f.value, 0, vs);
    vstore16(f.period, 0, ps);
    vstore16(f.iterations, 0, its);
#else
    FvFractalLanes f = fv_fractal_lanes(P, vload8(0, xs), vload8(0, ys), vload8(0, zs));
    float vs[8];
    int ps[8], its[8];
    vstore8(f.value, 0, vs);
    vstore8(f.period, 0, ps);
    vstore8(f.iterations, 0, its);
#endif
    for (int i = 0; i < FV_LANES && first + i < count; ++i) {
        values[first + i] = vs[i];
        periods[first + i] = ps[i];
        iterations[first + i] = its[i];
    }
}
