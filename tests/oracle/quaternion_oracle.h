#pragma once
// An independent, deliberately plain double-precision quaternion iteration,
// written from the definition (Hamilton product) and from docs/scene.md (the
// lattice and the 4D slice), sharing no code with kernels/shared/fractal.h or
// host/render/frame_params.cpp.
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

// ---- The lattice and the slice, from docs/scene.md --------------------------

// Vertex-centred lattice: voxel i of an axis of n voxels sits at
// box_min + (box_max - box_min) * i / (n - 1); voxel 0 at box_min, voxel n-1 at box_max.
inline double voxelCoordinate(double box_min, double box_max, int n, int i) {
    return box_min + (box_max - box_min) * double(i) / double(n - 1);
}

// The slice frame: world point p maps to origin + p.x u + p.y v + p.z w.
struct Frame {
    Quat origin{0, 0, 0, 0};
    Quat u{1, 0, 0, 0}, v{0, 1, 0, 0}, w{0, 0, 1, 0};
};

inline Quat slicePoint(const Frame& f, double px, double py, double pz) {
    Quat x;
    for (int k = 0; k < 4; ++k) x[k] = f.origin[k] + px * f.u[k] + py * f.v[k] + pz * f.w[k];
    return x;
}

// The frame of `k` and `rotation_deg` as docs/scene.md defines it: origin
// (0,0,0,k), axes 1, i, j, each rotated in the planes (1,i), (1,j), (1,k),
// (i,j), (i,k), (j,k) in that order; a rotation by t in plane (a,b) takes
// basis vector a to a cos t + b sin t and b to -a sin t + b cos t. Written as
// one 4x4 matrix product, applied to the four vectors at the end.
inline Frame rotatedFrame(double k, const std::array<double, 6>& rotation_deg) {
    using Mat = std::array<std::array<double, 4>, 4>;  // m[row][col]; columns are images of basis vectors
    Mat m{};
    for (int i = 0; i < 4; ++i) m[i][i] = 1;
    const int planes[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
    for (int p = 0; p < 6; ++p) {
        const double t = rotation_deg[p] * 3.14159265358979323846 / 180.0;
        const int a = planes[p][0], b = planes[p][1];
        Mat r{};
        for (int i = 0; i < 4; ++i) r[i][i] = 1;
        r[a][a] = std::cos(t);
        r[b][a] = std::sin(t);   // column a: image of e_a = cos e_a + sin e_b
        r[a][b] = -std::sin(t);  // column b: image of e_b = -sin e_a + cos e_b
        r[b][b] = std::cos(t);
        Mat prod{};  // r * m: this rotation after the earlier ones
        for (int i = 0; i < 4; ++i)
            for (int j = 0; j < 4; ++j)
                for (int l = 0; l < 4; ++l) prod[i][j] += r[i][l] * m[l][j];
        m = prod;
    }
    auto apply = [&](const Quat& x) {
        Quat y{0, 0, 0, 0};
        for (int i = 0; i < 4; ++i)
            for (int j = 0; j < 4; ++j) y[i] += m[i][j] * x[j];
        return y;
    };
    return {apply({0, 0, 0, k}), apply({1, 0, 0, 0}), apply({0, 1, 0, 0}), apply({0, 0, 1, 0})};
}

// ---- The orbit, with a first-order bound on the float orbit's error ---------

// The escape count, smooth count and period of q <- q^2 + c as the kernels
// define them (kernels/shared/fractal.h's comments and docs/scene.md), in
// double, together with whether a float computation of the same orbit (unit
// roundoff 2^-24) certainly gives the same answer. The float orbit's
// absolute error e_n is bounded to first order by
//   e_0 = x_error (Julia) or 0 (Mandelbrot),  e_{n+1} = 2 |q_n| e_n + step_error_n + c_error,
// with c_error = u |c| (Julia: c rounded to float) or x_error (Mandelbrot: c is
// the float 4D point), step_error_n = 4 u (|q_n|^2 + |c|) for the rounding of one step (a
// handful of correctly rounded operations, each u relative to at most
// |q|^2 + |c|): 2|q| is the Lipschitz constant of q -> q^2. An answer is
// certain when every comparison it rests on (|q_n| > R, |q_{N+k} - q_N| < tol)
// holds or fails by more than kSafety times that comparison's error bound.
struct Orbit {
    int iterations = 0;  // first n with |q_n| > R, or max_iterations
    bool escaped = false;
    double smooth = 0;           // escaped: n + 1 - log2(ln|q_n| / ln R), in (n - 0.1, n + 1)
    double smooth_error = 0;     // first-order bound of the float smooth count's error (from e_n)
    int period = 0;              // not escaped: least k in [1, max_period] with |q_{N+k} - q_N| < tol; 0 none
    bool count_certain = true;   // the escape count (and so inside/outside) is certain
    bool period_certain = true;  // ... and so is the period (inside points)
};

constexpr double kUnitRoundoff = 1.0 / 16777216.0;  // 2^-24, float
constexpr double kSafety = 4.0;

// formula: the Julia orbit starts at q0 = x with constant c; the Mandelbrot
// orbit at q0 = 0 with constant x (x the 4D point, c unused). x_error: the
// float x's distance from the exact x (rounding of the slice mapping).
inline Orbit orbit(bool julia, const Quat& x, const Quat& c_julia, int max_iterations, double bailout, int max_period,
                   double period_tolerance, double x_error) {
    const double u = kUnitRoundoff;
    const Quat c = julia ? c_julia : x;
    Quat q = julia ? x : Quat{0, 0, 0, 0};
    const double c_norm = norm(c);
    // Julia: c itself is rounded to float once
    const double c_error = julia ? u * c_norm : x_error;
    double e = julia ? x_error : 0.0;
    Orbit o;
    o.iterations = max_iterations;
    auto step = [&] {
        const double m = norm(q);
        e = 2 * m * e + 4 * u * (m * m + c_norm) + c_error;
        const Quat sq = mul(q, q);
        for (int k = 0; k < 4; ++k) q[k] = sq[k] + c[k];
    };
    for (int n = 1; n <= max_iterations; ++n) {
        step();
        const double m = norm(q);
        // |q| in float: the orbit's error plus the rounding of |q|^2 itself
        if (std::fabs(m - bailout) <= kSafety * (e + 4 * u * m)) o.count_certain = false;
        if (m > bailout) {
            o.iterations = n;
            o.escaped = true;
            o.smooth = n + 1 - std::log2(std::log(m) / std::log(bailout));
            // d nu / d m = -1 / (m ln m ln 2)
            o.smooth_error = (e + 4 * u * m) / (m * std::log(m) * std::log(2.0));
            o.period_certain = false;  // no period for escaped points
            return o;
        }
    }
    if (max_period <= 0) return o;
    // the period search from q_N
    const Quat start = q;
    const double e_start = e;
    for (int k = 1; k <= max_period; ++k) {
        step();
        Quat d;
        for (int j = 0; j < 4; ++j) d[j] = q[j] - start[j];
        const double dist = norm(d);
        if (std::fabs(dist - period_tolerance) <= kSafety * (e + e_start + 4 * u * norm(q))) o.period_certain = false;
        if (dist < period_tolerance) {
            o.period = k;
            break;
        }
    }
    return o;
}

}  // namespace fracvol::oracle
