#include "host/lod/empty_bricks.h"

#include <algorithm>
#include <cmath>

namespace fracvol::lod {
namespace {

// Closed intervals, widened outwards by one ulp per operation for the rounding.
struct Iv {
    double lo, hi;
};
Iv widen(Iv a) { return {std::nextafter(a.lo, -INFINITY), std::nextafter(a.hi, INFINITY)}; }
Iv add(Iv a, Iv b) { return widen({a.lo + b.lo, a.hi + b.hi}); }
Iv sub(Iv a, Iv b) { return widen({a.lo - b.hi, a.hi - b.lo}); }
Iv mul(Iv a, Iv b) {
    const double p[4] = {a.lo * b.lo, a.lo * b.hi, a.hi * b.lo, a.hi * b.hi};
    return widen({std::min({p[0], p[1], p[2], p[3]}), std::max({p[0], p[1], p[2], p[3]})});
}
Iv sqr(Iv a) {
    const double l = a.lo * a.lo, h = a.hi * a.hi;
    if (a.lo >= 0) return widen({l, h});
    if (a.hi <= 0) return widen({h, l});
    return widen({0.0, std::max(l, h)});
}
Iv scale(Iv a, double s) { return s >= 0 ? widen({a.lo * s, a.hi * s}) : widen({a.hi * s, a.lo * s}); }

}  // namespace

EmptyBrickTest::EmptyBrickTest(const FractalSettings& fractal, const FractalParams64& params64,
                               double highest_empty_value)
    : p_(params64) {
    const double r = fractal.bailout * 1.01;
    bailout2_ = r * r;
    if (fractal.formula != Formula::Julia || fractal.field != FieldKind::Escape) return;
    // value <= (n + 1) / (max + 1) for an escape at iteration n; one iteration kept as margin
    last_iteration_ = int(std::floor(highest_empty_value * (fractal.max_iterations + 1))) - 2;
    last_iteration_ = std::min(last_iteration_, fractal.max_iterations);
}

bool EmptyBrickTest::provesEmpty(const std::array<double, 3>& lo, const std::array<double, 3>& hi) const {
    if (!enabled()) return false;
    Iv q[4];
    for (int i = 0; i < 4; ++i) {
        Iv x{p_[std::size_t(i)], p_[std::size_t(i)]};
        for (int a = 0; a < 3; ++a)
            x = add(x, scale(Iv{lo[std::size_t(a)], hi[std::size_t(a)]}, p_[std::size_t(4 + 4 * a + i)]));
        q[i] = x;
    }
    const Iv c[4] = {{p_[16], p_[16]}, {p_[17], p_[17]}, {p_[18], p_[18]}, {p_[19], p_[19]}};
    for (int n = 1; n <= last_iteration_; ++n) {
        const Iv two_a = scale(q[0], 2.0);
        const Iv na = add(sub(sub(sub(sqr(q[0]), sqr(q[1])), sqr(q[2])), sqr(q[3])), c[0]);
        q[1] = add(mul(two_a, q[1]), c[1]);
        q[2] = add(mul(two_a, q[2]), c[2]);
        q[3] = add(mul(two_a, q[3]), c[3]);
        q[0] = na;
        const double r2_lo = add(add(sqr(q[0]), sqr(q[1])), add(sqr(q[2]), sqr(q[3]))).lo;
        if (r2_lo > bailout2_) return true;
        if (!std::isfinite(r2_lo)) return false;
    }
    return false;
}

double lowestVisibleValue(const std::function<bool(float, float)>& cell_empty) {
    if (!cell_empty(0.0f, 0.0f)) return 0.0;
    double lo = 0.0, hi = 1.0;
    if (cell_empty(0.0f, 1.0f)) return 1.0;
    for (int i = 0; i < 40; ++i) {
        const double mid = 0.5 * (lo + hi);
        if (cell_empty(0.0f, float(mid))) lo = mid; else hi = mid;
    }
    return lo;
}

}  // namespace fracvol::lod
