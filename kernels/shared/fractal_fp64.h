// The quaternion iteration of kernels/shared/fractal.h in double precision, one point at a time,
// for deep zoom (fractal.precision, docs/lod.md): where a level's voxel spacing is no longer well
// above float's resolution at the slice coordinates, float positions collapse onto a few values
// (blocks) and float orbits diverge from the true ones. The device needs cl_khr_fp64
// (kernels/lod.cl enables it); the C++ twin compiles the same code.
//
// The double parameters: P64[0..3] origin, [4..7] axis u, [8..11] v, [12..15] w, [16..19] c,
// [20] bailout, [21] period tolerance; the integer ones come from FvFractalParams.
#ifndef FV_SHARED_FRACTAL_FP64_H
#define FV_SHARED_FRACTAL_FP64_H

#include "types.h"

FV_NAMESPACE_BEGIN

#define FV_FRACTAL_F64_PARAMS 22

// q <- q^2 + c with the squares of the new q in a2..d2, as fv_quat_square_add.
FV_INLINE void fv_quat_square_add_f64(double* a, double* b, double* c, double* d, double* a2, double* b2, double* c2,
                                      double* d2, double ca, double cb, double cc, double cd) {
    const double two_a = *a + *a;
    const double na = ((*a2 - *b2) - (*c2 + *d2)) + ca;
    *b = fma(two_a, *b, cb);
    *c = fma(two_a, *c, cc);
    *d = fma(two_a, *d, cd);
    *a = na;
    *a2 = *a * *a;
    *b2 = *b * *b;
    *c2 = *c * *c;
    *d2 = *d * *d;
}

typedef struct {
    float value;
    int period;
    int iterations;
} FvFractalPoint;

FV_INLINE FvFractalPoint fv_fractal_point_f64(FV_CONSTANT const FvFractalParams* P, FV_GLOBAL const double* P64,
                                              double px, double py, double pz) {
    double x[4];
    for (int i = 0; i < 4; ++i) x[i] = P64[i] + px * P64[4 + i] + (py * P64[8 + i] + pz * P64[12 + i]);
    double a, b, c, d, ca, cb, cc, cd;
    const int julia = P->formula == FV_FORMULA_JULIA;
    if (julia) {
        a = x[0]; b = x[1]; c = x[2]; d = x[3];
        ca = P64[16]; cb = P64[17]; cc = P64[18]; cd = P64[19];
    } else {
        a = 0.0; b = 0.0; c = 0.0; d = 0.0;
        ca = x[0]; cb = x[1]; cc = x[2]; cd = x[3];
    }
    const double bail = P64[20], r2_bail = bail * bail;
    const int want_de = P->field == FV_FIELD_DISTANCE;
    double dr = julia ? 1.0 : 0.0, dr_escape = 1.0, r2_escape = 0.0;
    int n_escape = P->max_iterations, alive = 1;
    double a2 = a * a, b2 = b * b, c2 = c * c, d2 = d * d;
    for (int n = 1; n <= P->max_iterations; ++n) {
        if (want_de) dr = 2.0 * sqrt(a2 + b2 + c2 + d2) * dr + (julia ? 0.0 : 1.0);
        fv_quat_square_add_f64(&a, &b, &c, &d, &a2, &b2, &c2, &d2, ca, cb, cc, cd);
        const double r2 = (a2 + b2) + (c2 + d2);
        if (r2 > r2_bail) {
            n_escape = n;
            r2_escape = r2;
            dr_escape = dr;
            alive = 0;
            break;
        }
    }
    FvFractalPoint out;
    out.iterations = n_escape;
    out.period = 0;
    if (!alive) {
        const double log_r = 0.5 * log(r2_escape);
        if (want_de) {
            out.value = (float)(sqrt(r2_escape) * log_r / dr_escape);
        } else {
            const double nu = (double)n_escape + 1.0 - log2(log_r / log(bail));
            const double v = nu / (double)(P->max_iterations + 1);
            out.value = (float)fmin(fmax(v, 0.0), (double)0.99999994f);
        }
        return out;
    }
    out.value = want_de ? 0.0f : 1.0f;
    // period search from where the escape loop left q
    const double ra = a, rb = b, rc = c, rd = d;
    const double tol2 = P64[21] * P64[21];
    for (int k = 1; k <= P->max_period; ++k) {
        fv_quat_square_add_f64(&a, &b, &c, &d, &a2, &b2, &c2, &d2, ca, cb, cc, cd);
        const double da = a - ra, db = b - rb, dc = c - rc, dd = d - rd;
        if ((da * da + db * db) + (dc * dc + dd * dd) < tol2) {
            out.period = k;
            break;
        }
    }
    return out;
}

FV_NAMESPACE_END

#endif  // FV_SHARED_FRACTAL_FP64_H
