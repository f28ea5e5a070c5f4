// Fractal lattice: one work-item per FV_LANES consecutive voxels along x.
#include "shared/fractal.h"

__kernel void fv_fractal_lattice(__constant FvFractalParams* P, __global float* values,
                                 __global uchar* periods, __global uint* iterations) {
    const int gx = get_global_id(0), y = get_global_id(1), z = get_global_id(2);
    const int x0 = gx * FV_LANES;
    const int packets = (P->dims_x + FV_LANES - 1) / FV_LANES;
    if (x0 >= P->dims_x || y >= P->dims_y || z >= P->dims_z) return;

    fv_lanef px = P->box_min.x + (FV_LANEF((float)x0) + FV_LANE_INDEX) * P->spacing.x;
    FvFractalLanes f = fv_fractal_lanes(P, px, FV_LANEF(P->box_min.y + (float)y * P->spacing.y),
                                        FV_LANEF(P->box_min.z + (float)z * P->spacing.z));

    // store; the last packet of a row may be partial
    const int first = x0 + P->dims_x * (y + P->dims_y * z);
    fv_lanei its = f.iterations;
    if (x0 + FV_LANES <= P->dims_x) {
#if FV_LANES == 16
        vstore16(f.value, 0, values + first);
        vstore16(convert_uchar16_sat(f.period), 0, periods + first);
        int8 h8 = its.lo + its.hi;
#else
        vstore8(f.value, 0, values + first);
        vstore8(convert_uchar8_sat(f.period), 0, periods + first);
        int8 h8 = its;
#endif
        int4 h4 = h8.lo + h8.hi;
        int2 h2 = h4.lo + h4.hi;
        iterations[gx + packets * (y + P->dims_y * z)] = (uint)(h2.x + h2.y);
        return;
    }
    const int count = P->dims_x - x0;
    float vs[FV_LANES];
    int ps[FV_LANES], is[FV_LANES];
#if FV_LANES == 16
    vstore16(f.value, 0, vs);
    vstore16(f.period, 0, ps);
    vstore16(its, 0, is);
#else
    vstore8(f.value, 0, vs);
    vstore8(f.period, 0, ps);
    vstore8(its, 0, is);
#endif
    uint useful = 0;
    for (int i = 0; i < count; ++i) {
        values[first + i] = vs[i];
        periods[first + i] = (uchar)min(ps[i], 255);
        useful += (uint)is[i];
    }
    iterations[gx + packets * (y + P->dims_y * z)] = useful;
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
