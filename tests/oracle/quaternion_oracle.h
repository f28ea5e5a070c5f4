#pragma once
// An independent, deliberately plain double-precision quaternion iteration,
// written from the definition (Hamilton product), sharing no code with
// kernels/shared/fractal.h.
#include <array>
#include <cmath>

namespace fracvol::oracle {

using Quat = std::array<double, 4>;

inline Quat mul(const Quat& p, const Quat& q) {
    return {p[0] * q[0] - p[1] * q[1] - p[2] * q[2] - p[3] * q[3],
            p[0] * q[1] + p[1] * q[0] + p[2] * q[3] - p[3] * q[2],
            p[0] * q[2] - p[1] * q[3] + p[2] * q[0] + p[3] * q[1],
            p[0] * q[3] + p[1] * q[2] - p[2] * q[1] + p[3] * q[0]};
}
inline double norm(const Quat& q) { return std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]); }

struct EscapeResult {
    int iterations;          // first n with |q_n| > R, or max_iterations if none
    bool escaped;
    double closest_to_bailout;  // min over the orbit of | |q_n| - R | / R: how ambiguous the count is
};

inline EscapeResult escape(Quat q, const Quat& c, int max_iterations, double bailout) {
    EscapeResult r{max_iterations, false, INFINITY};
    for (int n = 1; n <= max_iterations; ++n) {
        Quat sq = mul(q, q);
        for (int k = 0; k < 4; ++k) q[k] = sq[k] + c[k];
        const double m = norm(q);
        r.closest_to_bailout = std::fmin(r.closest_to_bailout, std::fabs(m - bailout) / bailout);
        if (m > bailout) {
            r.iterations = n;
            r.escaped = true;
            return r;
        }
    }
    return r;
}

}  // namespace fracvol::oracle
