// Transcendental functions in plain arithmetic, identical on the device and in
// the twin, for the hot loops (PoCL evaluates log() of a float16 lane by lane).
#ifndef FV_SHARED_FAST_MATH_H
#define FV_SHARED_FAST_MATH_H

#include "interop.h"

FV_NAMESPACE_BEGIN

// Natural log of positive, finite, normal lanes, in plain arithmetic so that it
// vectorises: PoCL evaluates log() of a float16 lane by lane, which made the
// two logs of the smooth count 35% of the lattice kernel. x = m 2^e with m in
// [sqrt(1/2), sqrt(2)); log m = 2 atanh(t), t = (m - 1)/(m + 1), |t| < 0.172,
// by its series to t^9 (truncation < 2e-9), in Horner form with explicit
// fma() (correctly rounded on both sides, so the twin agrees bit for bit).
FV_INLINE fv_lanef fv_lanes_log(fv_lanef x) {
    fv_lanei bits = FV_AS_LANEI(x);
    fv_lanei e = ((bits >> 23) & 0xff) - 127;
    fv_lanef m = FV_AS_LANEF((bits & 0x007fffff) | 0x3f800000);
    fv_lanei high = m > 1.41421356f;
    m = select(m, m * 0.5f, high);
    e = e + select(FV_LANEI(0), FV_LANEI(1), high);
    fv_lanef t = (m - 1.0f) / (m + 1.0f);
    fv_lanef t2 = t * t;
    fv_lanef series = fma(t2, FV_LANEF(0.222222222f), FV_LANEF(0.285714286f));
    series = fma(t2, series, FV_LANEF(0.4f));
    series = fma(t2, series, FV_LANEF(0.666666667f));
    series = t * fma(t2, series, FV_LANEF(2.0f));
    return fma(FV_CONVERT_LANEF(e), FV_LANEF(0.693147181f), series);
}

// 2^x for lanes: 2^n (n = x rounded) from the exponent bits times a degree-6
// Taylor polynomial of 2^f, f = x - n in [-1/2, 1/2] (coefficients ln2^k / k!;
// truncation below 1.3e-7, relative). Arguments below -126 give 0,
// above 127 are clamped.
FV_INLINE fv_lanef fv_lanes_exp2(fv_lanef x) {
    fv_lanef xc = fmin(fmax(x, FV_LANEF(-126.0f)), FV_LANEF(127.0f));
    fv_lanef fl = floor(xc + 0.5f);
    fv_lanef f = xc - fl;
    fv_lanef poly =
        1.0f + f * (0.693147181f +
                    f * (0.240226507f +
                         f * (0.0555041087f + f * (0.00961812911f + f * (0.00133335581f + f * 0.000154035304f)))));
    fv_lanef scale = FV_AS_LANEF((FV_CONVERT_LANEI(fl) + 127) << 23);
    return select(poly * scale, FV_LANEF(0.0f), x < -126.0f);
}

FV_INLINE fv_lanef fv_lanes_exp(fv_lanef x) { return fv_lanes_exp2(x * 1.44269504f); }

// x^y for x >= 0 (0 for x <= 0): the ray caster's specular term. A whole
// y in [1, 1024] (shininess usually is) goes by repeated squaring: at most 20
// multiplies, against the log's division and both polynomials.
FV_INLINE fv_lanef fv_lanes_pow(fv_lanef x, float y) {
    if (y >= 1.0f && y <= 1024.0f && y == floor(y)) {
        fv_lanef r = FV_LANEF(1.0f), power = x;
        for (int bits = (int)y; bits != 0; bits >>= 1) {
            if (bits & 1) r = r * power;
            power = power * power;
        }
        return select(FV_LANEF(0.0f), r, x > 0.0f);
    }
    fv_lanef r = fv_lanes_exp2(fv_lanes_log(fmax(x, FV_LANEF(1e-30f))) * (1.44269504f * y));
    return select(FV_LANEF(0.0f), r, x > 0.0f);
}

FV_NAMESPACE_END

#endif  // FV_SHARED_FAST_MATH_H
