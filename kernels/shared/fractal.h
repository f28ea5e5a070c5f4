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
// Explicit fma(): contraction stays off on both sides, and fma is correctly
// rounded in OpenCL and in std::fma alike, so the twin still agrees bit for bit.
FV_INLINE void fv_quat_square_add(fv_lanef* a, fv_lanef* b, fv_lanef* c, fv_lanef* d, fv_lanef* a2, fv_lanef* b2,
                                  fv_lanef* c2, fv_lanef* d2, fv_lanef ca, fv_lanef cb, fv_lanef cc, fv_lanef cd) {
    fv_lanef two_a = *a + *a;
    fv_lanef na = ((*a2 - *b2) - (*c2 + *d2)) + ca;
    *b = fma(two_a, *b, cb);
    *c = fma(two_a, *c, cc);
    *d = fma(two_a, *d, cd);
    *a = na;
    *a2 = *a * *a;
    *b2 = *b * *b;
    *c2 = *c * *c;
    *d2 = *d * *d;
}

// The orbit of one packet of lanes: q, its squared components, c, and what
// each lane latched when it escaped. A work-item may iterate several orbits
// side by side (kernels/fractal.cl), so that their dependency chains overlap.
typedef struct {
    fv_lanef a, b, c, d;      // q
    fv_lanef a2, b2, c2, d2;  // its components squared
    fv_lanef ca, cb, cc, cd;  // c
    fv_lanef dr;              // running |q'|: Julia q'_0 = 1, q' <- 2 q q'; Mandelbrot q'_0 = 0, q' <- 2 q q' + 1
    fv_lanef dr_escape, r2_escape;
    fv_lanei alive;     // mask: not escaped yet
    fv_lanei n_escape;  // iteration of escape, max_iterations while alive
} FvFractalOrbit;

FV_INLINE FvFractalOrbit fv_fractal_start(FV_CONSTANT const FvFractalParams* P, fv_lanef px, fv_lanef py,
                                          fv_lanef pz) {
    // 4D point of each lane
    fv_lanef x0 = P->origin.x + px * P->axis_u.x + (py * P->axis_v.x + pz * P->axis_w.x);
    fv_lanef x1 = P->origin.y + px * P->axis_u.y + (py * P->axis_v.y + pz * P->axis_w.y);
    fv_lanef x2 = P->origin.z + px * P->axis_u.z + (py * P->axis_v.z + pz * P->axis_w.z);
    fv_lanef x3 = P->origin.w + px * P->axis_u.w + (py * P->axis_v.w + pz * P->axis_w.w);

    FvFractalOrbit o;
    if (P->formula == FV_FORMULA_JULIA) {
        o.a = x0; o.b = x1; o.c = x2; o.d = x3;
        o.ca = FV_LANEF(P->c.x); o.cb = FV_LANEF(P->c.y); o.cc = FV_LANEF(P->c.z); o.cd = FV_LANEF(P->c.w);
    } else {
        o.a = FV_LANEF(0.0f); o.b = FV_LANEF(0.0f); o.c = FV_LANEF(0.0f); o.d = FV_LANEF(0.0f);
        o.ca = x0; o.cb = x1; o.cc = x2; o.cd = x3;
    }
    o.a2 = o.a * o.a; o.b2 = o.b * o.b; o.c2 = o.c * o.c; o.d2 = o.d * o.d;
    o.alive = FV_MASK_TRUE;
    o.n_escape = FV_LANEI(P->max_iterations);
    o.r2_escape = FV_LANEF(0.0f);
    o.dr = FV_LANEF(P->formula == FV_FORMULA_JULIA ? 1.0f : 0.0f);
    o.dr_escape = FV_LANEF(1.0f);
    return o;
}

// Iteration n of the escape loop; lanes escaping now latch n, |q|^2 and |q'|.
FV_INLINE void fv_fractal_step(FvFractalOrbit* o, int n, float r2_bail, int want_de, float dr_add) {
    if (want_de) o->dr = 2.0f * sqrt(o->a2 + o->b2 + o->c2 + o->d2) * o->dr + dr_add;
    fv_quat_square_add(&o->a, &o->b, &o->c, &o->d, &o->a2, &o->b2, &o->c2, &o->d2, o->ca, o->cb, o->cc, o->cd);
    fv_lanef r2 = (o->a2 + o->b2) + (o->c2 + o->d2);
    fv_lanei escaped_now = o->alive & (r2 > r2_bail);
    o->n_escape = select(o->n_escape, FV_LANEI(n), escaped_now);
    o->r2_escape = select(o->r2_escape, r2, escaped_now);
    if (want_de) o->dr_escape = select(o->dr_escape, o->dr, escaped_now);
    o->alive = select(o->alive, FV_LANEI(0), escaped_now);
}

// Iterations first..max_iterations, until every lane has escaped.
FV_INLINE void fv_fractal_iterate(FV_CONSTANT const FvFractalParams* P, FvFractalOrbit* o, int first) {
    const float r2_bail = P->bailout * P->bailout;
    const int want_de = P->field == FV_FIELD_DISTANCE;
    const float dr_add = P->formula == FV_FORMULA_JULIA ? 0.0f : 1.0f;
    for (int n = first; n <= P->max_iterations && FV_ANY(o->alive); ++n) fv_fractal_step(o, n, r2_bail, want_de, dr_add);
}

// 1 / log(bailout) in every lane, for fv_fractal_value: computed once by the
// caller, in plain arithmetic like the smooth count's logs. On the device log()
// is a library call (about 10% of the lattice kernel once per work-item, and
// every vector register is spilled across it); both sides share this one.
FV_INLINE fv_lanef fv_inv_log_bailout(float bailout) { return 1.0f / fv_lanes_log(FV_LANEF(bailout)); }

// Field value of an orbit whose escape loop has ended; inv_log_bail from
// fv_inv_log_bailout.
FV_INLINE fv_lanef fv_fractal_value(FV_CONSTANT const FvFractalParams* P, const FvFractalOrbit* o,
                                    fv_lanef inv_log_bail) {
    const float r2_bail = P->bailout * P->bailout;
    const fv_lanei alive = o->alive;
    // smooth (continuous) count: nu = n + 1 - log2(log|q_n| / log R), in (n, n + 1]
    fv_lanef log_r = 0.5f * fv_lanes_log(select(FV_LANEF(r2_bail * 4.0f), o->r2_escape, alive == 0));
    if (P->field == FV_FIELD_DISTANCE) {
        fv_lanef r = sqrt(o->r2_escape);
        return select(r * log_r / o->dr_escape, FV_LANEF(0.0f), alive);
    }
    // scalar reciprocals: a vector division costs more than the rest of the line
    const float inv_levels = 1.0f / (float)(P->max_iterations + 1);
    fv_lanef nu = FV_CONVERT_LANEF(o->n_escape) + 1.0f - fv_lanes_log(log_r * inv_log_bail) * 1.44269504f;
    fv_lanef v = nu * inv_levels;
    return select(fmin(fmax(v, FV_LANEF(0.0f)), FV_LANEF(0.99999994f)), FV_LANEF(1.0f), alive);
}

// Period search: from where the escape loop left q, iterate on until q comes
// back within the tolerance of where it started; only lanes that never escaped.
typedef struct {
    fv_lanef ra, rb, rc, rd;  // q at the start of the search
    fv_lanei period;          // 0 unknown
    fv_lanei pending;         // mask: still searching
} FvPeriodSearch;

FV_INLINE FvPeriodSearch fv_period_start(const FvFractalOrbit* o) {
    FvPeriodSearch s;
    s.ra = o->a; s.rb = o->b; s.rc = o->c; s.rd = o->d;
    s.period = FV_LANEI(0);
    s.pending = o->alive;
    return s;
}

FV_INLINE void fv_period_step(FvFractalOrbit* o, FvPeriodSearch* s, int k, float tol2) {
    fv_quat_square_add(&o->a, &o->b, &o->c, &o->d, &o->a2, &o->b2, &o->c2, &o->d2, o->ca, o->cb, o->cc, o->cd);
    fv_lanef da = o->a - s->ra, db = o->b - s->rb, dc = o->c - s->rc, dd = o->d - s->rd;
    fv_lanef dist2 = (da * da + db * db) + (dc * dc + dd * dd);
    fv_lanei closed = s->pending & (dist2 < tol2);
    s->period = select(s->period, FV_LANEI(k), closed);
    s->pending = select(s->pending, FV_LANEI(0), closed);
}

// Search steps first..max_period, until every lane has closed its cycle.
FV_INLINE void fv_period_search(FV_CONSTANT const FvFractalParams* P, FvFractalOrbit* o, FvPeriodSearch* s,
                                int first) {
    const float tol2 = P->period_tolerance * P->period_tolerance;
    for (int k = first; k <= P->max_period && FV_ANY(s->pending); ++k) fv_period_step(o, s, k, tol2);
}

// Value and period of an orbit whose escape loop has ended.
FV_INLINE FvFractalLanes fv_fractal_finish(FV_CONSTANT const FvFractalParams* P, FvFractalOrbit* o) {
    FvFractalLanes out;
    out.iterations = o->n_escape;
    out.value = fv_fractal_value(P, o, fv_inv_log_bailout(P->bailout));
    FvPeriodSearch s = fv_period_start(o);
    fv_period_search(P, o, &s, 1);
    out.period = s.period;
    return out;
}

FV_INLINE FvFractalLanes fv_fractal_lanes(FV_CONSTANT const FvFractalParams* P, fv_lanef px,
                                          fv_lanef py, fv_lanef pz) {
    FvFractalOrbit o = fv_fractal_start(P, px, py, pz);
    fv_fractal_iterate(P, &o, 1);
    return fv_fractal_finish(P, &o);
}

FV_NAMESPACE_END

#endif  // FV_SHARED_FRACTAL_H
