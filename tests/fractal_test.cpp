// The fractal field: analytic truths and an independent double-precision oracle,
// on both backends.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "host/render/frame_params.h"
#include "kernels/shared/fractal.h"
#include "host/scene/scene.h"
#include "tests/oracle/quaternion_oracle.h"
#include "tests/test_support.h"

namespace fracvol {
namespace {

class FractalTest : public ::testing::TestWithParam<std::string> {
protected:
    std::unique_ptr<RenderBackend> backend() {
        return GetParam() == "opencl" ? test::openclBackend() : test::referenceBackend();
    }
};

FractalSettings julia(Vec4 c, int max_iterations) {
    FractalSettings f;
    f.formula = Formula::Julia;
    f.c = c;
    f.max_iterations = max_iterations;
    return f;
}

// Truth: for c = 0, q <- q^2 keeps |q0| < 1 bounded forever (|q_n| = |q0|^(2^n))
// and sends |q0| > 1 to infinity; the orbit inside collapses to the fixed point 0.
TEST_P(FractalTest, JuliaWithZeroConstantIsTheUnitBall) {
    auto b = backend();
    const auto p = makeFractalParams(julia({0, 0, 0, 0}, 64), LatticeSettings{});
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-1.5f, 1.5f);
    std::vector<float4> pts;
    std::vector<double> radius;
    while (pts.size() < 2000) {
        float4 q{u(rng), u(rng), u(rng), 0};
        const double r = std::sqrt(double(q.x) * q.x + double(q.y) * q.y + double(q.z) * q.z);
        // |q0|^(2^64) decides; stay away from |q0| = 1 where float rounding would
        if (std::fabs(r - 1.0) < 0.01) continue;
        pts.push_back(q);
        radius.push_back(r);
    }
    const auto r = b->evaluateFractal(p, pts);
    for (std::size_t i = 0; i < pts.size(); ++i) {
        if (radius[i] < 1.0) {
            EXPECT_EQ(r.values[i], 1.0f) << "inside point |q0| = " << radius[i];
            EXPECT_EQ(r.periods[i], 1) << "inside point |q0| = " << radius[i];
            EXPECT_EQ(r.iterations[i], 64);
        } else {
            EXPECT_LT(r.values[i], 1.0f) << "outside point |q0| = " << radius[i];
            EXPECT_LT(r.iterations[i], 64) << "outside point |q0| = " << radius[i];
            EXPECT_EQ(r.periods[i], 0);
        }
    }
}

// Truth: the Mandelbrot orbit of 0 under c = -1 is 0, -1, 0, -1 ... (period 2),
// under c = 0 it is 0, 0, ... (period 1); c = -0.12 + 0.75i lies in the
// period-3 bulb (the "rabbit").
TEST_P(FractalTest, MandelbrotPeriods) {
    auto b = backend();
    FractalSettings f;
    f.formula = Formula::Mandelbrot;
    f.max_iterations = 200;
    f.max_period = 16;
    const auto p = makeFractalParams(f, LatticeSettings{});
    const auto r = b->evaluateFractal(p, {float4{-1, 0, 0, 0}, float4{0, 0, 0, 0}, float4{-0.12f, 0.75f, 0, 0},
                                          float4{-0.12f, 0, 0.75f, 0}, float4{1, 1, 0, 0}});
    EXPECT_EQ(r.periods[0], 2) << "c = -1";
    EXPECT_EQ(r.periods[1], 1) << "c = 0";
    EXPECT_EQ(r.periods[2], 3) << "c = -0.12+0.75i";
    EXPECT_EQ(r.periods[3], 3) << "c = -0.12+0.75j (the set is symmetric under i<->j)";
    EXPECT_EQ(r.values[0], 1.0f);
    EXPECT_EQ(r.periods[4], 0) << "c = 1+i escapes";
    EXPECT_LT(r.values[4], 1.0f);
}

// Truth: the oracle's double-precision escape counts, from the same float 4D
// points. Points whose orbit passes within 1e-4 (relative) of the bailout are
// excluded: there float rounding legitimately decides the count.
TEST_P(FractalTest, EscapeCountsAgreeWithDoublePrecisionOracle) {
    auto b = backend();
    const Vec4 c{-0.2, 0.6, 0.2, 0.2};
    const int max_it = 12;
    FractalSettings f = julia(c, max_it);
    f.slice.k = 0.1;
    const auto p = makeFractalParams(f, LatticeSettings{});
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(-1.5f, 1.5f);
    std::vector<float4> pts(20000);
    for (auto& q : pts) q = {u(rng), u(rng), u(rng), 0};
    const auto r = b->evaluateFractal(p, pts);
    int compared = 0, excluded = 0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
        const oracle::Quat q0{pts[i].x, pts[i].y, pts[i].z, 0.1f};
        const auto o = oracle::escape(q0, {c[0], c[1], c[2], c[3]}, max_it, 4.0);
        if (o.closest_to_bailout < 1e-4) {
            ++excluded;
            continue;
        }
        ++compared;
        ASSERT_EQ(r.iterations[i], o.iterations)
            << "point (" << pts[i].x << ", " << pts[i].y << ", " << pts[i].z << ", 0.1)";
        ASSERT_EQ(r.values[i] == 1.0f, !o.escaped);
        if (o.escaped) {
            // the smooth value lies in the escape count's interval
            const double nu = double(r.values[i]) * (max_it + 1);
            EXPECT_GT(nu, o.iterations - 0.05);
            EXPECT_LE(nu, o.iterations + 1.0 + 1e-4);
        }
    }
    EXPECT_GT(compared, 19000) << "excluded " << excluded;
}

// Truth: the distance estimate |q| log|q| / |q'| of the c = 0 Julia set (the unit
// sphere) from outside: |q_n| = r^(2^n), |q_n'| = 2^n r^(2^n - 1), so the estimate is
// r log r, which for r near 1 approaches the true distance r - 1.
TEST_P(FractalTest, DistanceEstimateOfTheUnitBall) {
    auto b = backend();
    FractalSettings f = julia({0, 0, 0, 0}, 64);
    f.field = FieldKind::Distance;
    f.bailout = 1e3;
    const auto p = makeFractalParams(f, LatticeSettings{});
    const auto r = b->evaluateFractal(p, {float4{1.05f, 0, 0, 0}, float4{0, 1.2f, 0, 0}, float4{0.5f, 0, 0, 0}});
    EXPECT_NEAR(r.values[0], 1.05 * std::log(1.05), 1e-4);
    EXPECT_NEAR(r.values[1], 1.2 * std::log(1.2), 1e-4);
    EXPECT_EQ(r.values[2], 0.0f) << "inside";
}

// The lattice kernel stores what the point kernel computes, voxel by voxel.
TEST_P(FractalTest, LatticeMatchesPointEvaluation) {
    auto b = backend();
    LatticeSettings lat;
    lat.dims = {37, 9, 5};  // x not a multiple of the 16 lanes
    const auto p = makeFractalParams(julia({-0.2, 0.8, 0, 0}, 24), lat);
    const auto stats = b->generateFractal(p);
    const auto l = b->readLattice();
    std::vector<float4> pts;
    for (int z = 0; z < 5; ++z)
        for (int y = 0; y < 9; ++y)
            for (int x = 0; x < 37; ++x)
                pts.push_back({p.box_min.x + float(x) * p.spacing.x, p.box_min.y + float(y) * p.spacing.y,
                               p.box_min.z + float(z) * p.spacing.z, 0});
    const auto r = b->evaluateFractal(p, pts);
    std::uint64_t its = 0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
        ASSERT_EQ(l.values[i], r.values[i]) << "voxel " << i;
        ASSERT_EQ(l.periods[i], r.periods[i]) << "voxel " << i;
        its += r.iterations[i];
    }
    EXPECT_EQ(stats.iterations, its);
    EXPECT_EQ(stats.voxels, pts.size());
}

INSTANTIATE_TEST_SUITE_P(Backends, FractalTest, ::testing::Values("reference", "opencl"));

// Truth: std::log. The lane log of the smooth count is a series, not libm.
TEST(LanesLogTest, MatchesTheNaturalLogarithm) {
    double worst = 0;
    for (double x = 1e-3; x < 1e7; x *= 1.0137) {
        const double got = shared::fv_lanes_log(float(x)), want = std::log(double(float(x)));
        worst = std::max(worst, std::fabs(got - want) / std::max(1.0, std::fabs(want)));
    }
    EXPECT_LT(worst, 1e-6);
}

// Truth: std::exp2, std::exp, std::pow in double. The ray caster's packets
// evaluate opacity (1 - e^(-sigma L)) and the specular power with these.
TEST(LanesExpTest, MatchExp2ExpAndPow) {
    double worst2 = 0, worst_e = 0, worst_pow = 0;
    for (double x = -125.9; x < 126.9; x += 0.00731) {
        const double got = shared::fv_lanes_exp2(float(x)), want = std::exp2(double(float(x)));
        worst2 = std::max(worst2, std::fabs(got - want) / want);
    }
    for (double x = -80; x < 80; x += 0.00377) {
        const double got = shared::fv_lanes_exp(float(x)), want = std::exp(double(float(x)));
        worst_e = std::max(worst_e, std::fabs(got - want) / want);
    }
    // absolute errors: the term is added to colours in [0, 1]. Whole exponents
    // go by repeated squaring, whose relative error grows to about y ulps
    // (a float ulp is 2^-23 relative), largest just below x = 1; the others
    // by log and exp2, within 2e-6.
    double worst_squared = 0;  // error / (y * 2^-23)
    std::vector<double> bases;
    for (double b = 1e-4; b <= 1.0; b *= 1.013) bases.push_back(b);
    for (double b = 0.8; b < 1.0; b += 1.7e-5) bases.push_back(b);
    for (double b : bases)
        for (float y : {1.0f, 3.0f, 7.5f, 24.0f, 128.0f, 1024.0f, 1500.0f}) {
            const double got = shared::fv_lanes_pow(float(b), y), want = std::pow(double(float(b)), double(y));
            if (y == std::floor(y) && y <= 1024.0f)
                worst_squared = std::max(worst_squared, std::fabs(got - want) / (y * std::ldexp(1.0, -23)));
            else
                worst_pow = std::max(worst_pow, std::fabs(got - want));
        }
    EXPECT_LT(worst_squared, 1.0);
    EXPECT_LT(worst2, 4e-7);
    EXPECT_LT(worst_e, 5e-6);  // rounding x log2(e) to float: about 3e-8 |x| relative
    EXPECT_LT(worst_pow, 2e-6);
    EXPECT_EQ(shared::fv_lanes_exp2(-130.0f), 0.0f);
    EXPECT_EQ(shared::fv_lanes_pow(0.0f, 24.0f), 0.0f);
    EXPECT_EQ(shared::fv_lanes_pow(-0.5f, 24.0f), 0.0f);
    EXPECT_EQ(shared::fv_lanes_pow(1.0f, 24.0f), 1.0f);
}

// Twin and kernel agree voxel by voxel on a lattice of the default scene.
TEST(FractalTwinTest, KernelMatchesTwin) {
    auto cl = test::openclBackend();
    auto ref = test::referenceBackend();
    LatticeSettings lat;
    lat.dims = {48, 40, 32};
    const Scene scene = defaultScene();
    const auto p = makeFractalParams(scene.fractal, lat);
    cl->generateFractal(p);
    ref->generateFractal(p);
    const auto a = cl->readLattice(), b = ref->readLattice();
    std::size_t differ = 0;
    for (std::size_t i = 0; i < a.values.size(); ++i)
        if (std::fabs(a.values[i] - b.values[i]) > 1e-5f || a.periods[i] != b.periods[i]) ++differ;
    // fractal boundaries are chaotic: allow a tiny outlier budget
    EXPECT_LE(differ, a.values.size() / 1000) << differ << " of " << a.values.size() << " voxels differ";
}

}  // namespace
}  // namespace fracvol
