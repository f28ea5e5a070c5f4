// Fractal lattice: one work-item per 2 FV_LANES consecutive voxels along x,
// two packets of lanes. Each packet's escape loop is one chain of dependent
// vector operations, and PoCL runs work-items one after another, so a single
// packet leaves the CPU waiting on latencies; the two are iterated side by side.
#include "shared/fractal.h"

#ifndef FV_LATTICE_PAIRS
#define FV_LATTICE_PAIRS 1  // pairs of packets per work-item, along x
#endif

// Unaligned views of a packet's results (a row starts anywhere when dims_x is
// not a multiple of the lanes): one vector store each, where vstore16 became
// sixteen byte stores (uchar) and three pieces (float), and the profile had the
// stores at a fifth of the kernel.
typedef float16 fv_float16_unaligned __attribute__((aligned(4)));
typedef uchar16 fv_uchar16_unaligned __attribute__((aligned(1)));

// Stores one packet's results (the last packets of a row may be partial or
// beyond the row) and returns its useful iterations.
FV_INLINE uint fv_store_packet(__constant FvFractalParams* P, FvFractalLanes f, int x0, int y, int z,
                            __global float* values, __global uchar* periods) {
    const int first = x0 + P->dims_x * (y + P->dims_y * z);
    fv_lanei its = f.iterations;
    if (x0 + FV_LANES <= P->dims_x) {
#if FV_LANES == 16
        *(__global fv_float16_unaligned*)(values + first) = f.value;
        *(__global fv_uchar16_unaligned*)(periods + first) = convert_uchar16_sat(f.period);
        int8 h8 = its.lo + its.hi;
#else
        vstore8(f.value, 0, values + first);
        vstore8(convert_uchar8_sat(f.period), 0, periods + first);
        int8 h8 = its;
#endif
        int4 h4 = h8.lo + h8.hi;
        int2 h2 = h4.lo + h4.hi;
        return (uint)(h2.x + h2.y);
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
    return useful;
}

// z_first: the first z of this launch's slab, an argument rather than a global
// offset, because PoCL compiles a kernel twice when it meets launches with and
// without an offset (0.3 s more of a cold start).
__kernel void fv_fractal_lattice(__constant FvFractalParams* P, __global float* values,
                                 __global uchar* periods, __global uint* iterations, int z_first) {
    const int gx = get_global_id(0), y = get_global_id(1), z = z_first + (int)get_global_id(2);
    const int per_item = FV_LATTICE_PAIRS * 2 * FV_LANES;
    const int items_x = (P->dims_x + per_item - 1) / per_item;
    if (gx >= items_x || y >= P->dims_y || z >= P->dims_z) return;

    const fv_lanef py = FV_LANEF(P->box_min.y + (float)y * P->spacing.y);
    const fv_lanef pz = FV_LANEF(P->box_min.z + (float)z * P->spacing.z);
    const float r2_bail = P->bailout * P->bailout;
    const int want_de = P->field == FV_FIELD_DISTANCE;
    const float dr_add = P->formula == FV_FORMULA_JULIA ? 0.0f : 1.0f;
    const float tol2 = P->period_tolerance * P->period_tolerance;
    const fv_lanef inv_log_bail = fv_inv_log_bailout(P->bailout);
    uint useful = 0;
    const int x_end = min(P->dims_x, (gx + 1) * per_item);
    for (int x0 = gx * per_item; x0 < x_end; x0 += 2 * FV_LANES) {
        const int x1 = x0 + FV_LANES;
        FvFractalOrbit o0 = fv_fractal_start(P, P->box_min.x + (FV_LANEF((float)x0) + FV_LANE_INDEX) * P->spacing.x, py, pz);
        FvFractalOrbit o1 = fv_fractal_start(P, P->box_min.x + (FV_LANEF((float)x1) + FV_LANE_INDEX) * P->spacing.x, py, pz);
        // both orbits side by side while both have live lanes, then the other alone
        int n = 1;
        for (; n <= P->max_iterations && FV_ANY(o0.alive) && FV_ANY(o1.alive); ++n) {
            fv_fractal_step(&o0, n, r2_bail, want_de, dr_add);
            fv_fractal_step(&o1, n, r2_bail, want_de, dr_add);
        }
        fv_fractal_iterate(P, &o0, n);
        fv_fractal_iterate(P, &o1, n);
        FvFractalLanes f0, f1;
        f0.iterations = o0.n_escape;
        f1.iterations = o1.n_escape;
        f0.value = fv_fractal_value(P, &o0, inv_log_bail);
        f1.value = fv_fractal_value(P, &o1, inv_log_bail);
        // period search, side by side too
        FvPeriodSearch s0 = fv_period_start(&o0), s1 = fv_period_start(&o1);
        int k = 1;
        for (; k <= P->max_period && FV_ANY(s0.pending) && FV_ANY(s1.pending); ++k) {
            fv_period_step(&o0, &s0, k, tol2);
            fv_period_step(&o1, &s1, k, tol2);
        }
        fv_period_search(P, &o0, &s0, k);
        fv_period_search(P, &o1, &s1, k);
        f0.period = s0.period;
        f1.period = s1.period;
        useful += fv_store_packet(P, f0, x0, y, z, values, periods);
        if (x1 < P->dims_x) useful += fv_store_packet(P, f1, x1, y, z, values, periods);
    }
    iterations[gx + items_x * (y + P->dims_y * z)] = useful;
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
