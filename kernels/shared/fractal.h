// Quaternion escape-time iteration q <- q^2 + c, written once for "lanes":
// a float16 of 16 neighbouring voxels on the device, a single float in the C++
// twin. Lanes that escape keep iterating (their values overflow harmlessly to
// inf/NaN) but their results are latched at the iteration they escaped, so
// every lane gets exactly the scalar answer.
#ifndef FV_SHARED_FRACTAL_H
#define FV_SHARED_FRACTAL_H

#include "fast_math.h"
#include "types.h"

FV_NAMESPACE_BEGIN

typedef struct {
    fv_lanef value;   // escape: smooth count / (max_iterations + 1) in [0, 1), 1 inside;
                      // distance: |q| log|q| / |q'|, 0 inside
    fv_lanei period;  // attracting cycle length for points that never escape; 0 unknown
    fv_lanei iterations;  // useful iterations: until escape, or max_iterations
} FvFractalLanes;

// q <- q^2 + c, with the squares of the new q left in a2..d2: they serve both
// the next q^2 and |q|^2. (a, b, c, d)^2 = (a^2 - b^2 - c^2 - d^2, 2ab, 2ac, 2ad).
FV_INLINE void fv_quat_square_add(fv_lanef* a, fv_lanef* b, fv_lanef* c, fv_lanef* d, fv_lanef* a2, fv_lanef* b2,
                                  fv_lanef* c2, fv_lanef* d2, fv_lanef ca, fv_lanef cb, fv_lanef cc, fv_lanef cd) {
    fv_lanef two_a = *a + *a;
    fv_lanef na = ((*a2 - *b2) - (*c2 + *d2)) + ca;
    *b = two_a * *b + cb;
    *c = two_a * *c + cc;
    *d = two_a * *d + cd;
    *a = na;
    *a2 = *a * *a;
    *b2 = *b * *b;
    *c2 = *c * *c;
    *d2 = *d * *d;
}

FV_INLINE FvFractalLanes fv_fractal_lanes(FV_CONSTANT const FvFractalParams* P, fv_lanef px,
                                          fv_lanef py, fv_lanef pz) {
    // 4D point of each lane
    fv_lanef x0 = P->origin.x + px * P->axis_u.x + (py * P->axis_v.x + pz * P->axis_w.x);
    fv_lanef x1 = P->origin.y + px * P->axis_u.y + (py * P->axis_v.y + pz * P->axis_w.y);
    fv_lanef x2 = P->origin.z + px * P->axis_u.z + (py * P->axis_v.z + pz * P->axis_w.z);
    fv_lanef x3 = P->origin.w + px * P->axis_u.w + (py * P->axis_v.w + pz * P->axis_w.w);

    fv_lanef a, b, c, d, ca, cb, cc, cd;
    if (P->formula == FV_FORMULA_JULIA) {
        a = x0; b = x1; c = x2; d = x3;
        ca = FV_LANEF(P->c.x); cb = FV_LANEF(P->c.y); cc = FV_LANEF(P->c.z); cd = FV_LANEF(P->c.w);
    } else {
        a = FV_LANEF(0.0f); b = FV_LANEF(0.0f); c = FV_LANEF(0.0f); d = FV_LANEF(0.0f);
        ca = x0; cb = x1; cc = x2; cd = x3;
    }
    const float r2_bail = P->bailout * P->bailout;
    const int max_it = P->max_iterations;
    const int want_de = P->field == FV_FIELD_DISTANCE;

    fv_lanei alive = FV_MASK_TRUE;
    fv_lanei n_escape = FV_LANEI(max_it);
    fv_lanef r2_escape = FV_LANEF(0.0f);
    // running |q'|: Julia q'_0 = 1, q' <- 2 q q'; Mandelbrot q'_0 = 0, q' <- 2 q q' + 1
    fv_lanef dr = FV_LANEF(P->formula == FV_FORMULA_JULIA ? 1.0f : 0.0f);
    fv_lanef dr_escape = FV_LANEF(1.0f);
    const float dr_add = P->formula == FV_FORMULA_JULIA ? 0.0f : 1.0f;

    fv_lanef a2 = a * a, b2 = b * b, c2 = c * c, d2 = d * d;
    for (int n = 1; n <= max_it; ++n) {
        if (want_de) dr = 2.0f * sqrt(a2 + b2 + c2 + d2) * dr + dr_add;
        fv_quat_square_add(&a, &b, &c, &d, &a2, &b2, &c2, &d2, ca, cb, cc, cd);
        fv_lanef r2 = (a2 + b2) + (c2 + d2);
        fv_lanei escaped_now = alive & (r2 > r2_bail);
        n_escape = select(n_escape, FV_LANEI(n), escaped_now);
        r2_escape = select(r2_escape, r2, escaped_now);
        if (want_de) dr_escape = select(dr_escape, dr, escaped_now);
        alive = select(alive, FV_LANEI(0), escaped_now);
        if (!FV_ANY(alive)) break;
    }

    FvFractalLanes out;
    out.iterations = n_escape;
    // smooth (continuous) count: nu = n + 1 - log2(log|q_n| / log R), in (n, n + 1]
    fv_lanef log_r = 0.5f * fv_lanes_log(select(FV_LANEF(r2_bail * 4.0f), r2_escape, alive == 0));
    if (want_de) {
        fv_lanef r = sqrt(r2_escape);
        out.value = select(r * log_r / dr_escape, FV_LANEF(0.0f), alive);
    } else {
        fv_lanef nu = FV_CONVERT_LANEF(n_escape) + 1.0f - fv_lanes_log(log_r / log(P->bailout)) * 1.44269504f;
        fv_lanef v = nu / (float)(max_it + 1);
        out.value = select(fmin(fmax(v, FV_LANEF(0.0f)), FV_LANEF(0.99999994f)), FV_LANEF(1.0f), alive);
    }

    // period of the attracting cycle, for lanes that never escaped
    fv_lanei period = FV_LANEI(0);
    fv_lanei pending = alive;
    if (P->max_period > 0 && FV_ANY(pending)) {
        const float tol2 = P->period_tolerance * P->period_tolerance;
        fv_lanef ra = a, rb = b, rc = c, rd = d;
        for (int k = 1; k <= P->max_period; ++k) {
            fv_quat_square_add(&a, &b, &c, &d, &a2, &b2, &c2, &d2, ca, cb, cc, cd);
            fv_lanef da = a - ra, db = b - rb, dc = c - rc, dd = d - rd;
            fv_lanef dist2 = (da * da + db * db) + (dc * dc + dd * dd);
            fv_lanei closed = pending & (dist2 < tol2);
            period = select(period, FV_LANEI(k), closed);
            pending = select(pending, FV_LANEI(0), closed);
            if (!FV_ANY(pending)) break;
        }
    }
    out.period = period;
    return out;
}

FV_NAMESPACE_END

#endif  // FV_SHARED_FRACTAL_H
