// The fractal field: analytic truths and an independent double-precision oracle,
// on both backends.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <tuple>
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

// Truth: voxel (x, y, z) of the lattice sits at box_min + (box_max - box_min) * i / (dims - 1)
// per axis (docs/scene.md: vertex-centred), and the lattice kernel stores there what the point
// kernel computes: values and periods bit for bit, the useful iterations summed exactly. The
// positions come from the scene's box and dims, not from makeFractalParams' spacing; the box and
// dims are chosen so that every position is a float exactly (spacings 1/16, 1/8, 1/4), so a kernel
// that places its voxels anywhere else (cell centres, extent / dims, box_max first) fails here.
TEST_P(FractalTest, LatticeVoxelsSitWhereTheSceneBoxPutsThem) {
    auto b = backend();
    LatticeSettings lat;
    lat.dims = {49, 25, 13};  // x not a multiple of the 16 lanes nor of the 32 voxels of a work-item
    lat.box_min = {-1.5, -1.0, -1.25};
    lat.box_max = {1.5, 2.0, 1.75};
    FractalSettings f = julia({-0.2, 0.8, 0, 0}, 24);
    f.slice.k = 0.1;
    f.slice.rotation_deg = {0, 0, 35, 0, 25, 0};  // no symmetry of the set maps a world axis onto another
    const auto p = makeFractalParams(f, lat);
    const auto stats = b->generateFractal(p);
    const auto l = b->readLattice();
    std::vector<float4> pts;
    std::array<std::vector<float>, 3> axis;
    for (int a = 0; a < 3; ++a)
        for (int i = 0; i < lat.dims[a]; ++i) {
            const double c = oracle::voxelCoordinate(lat.box_min[a], lat.box_max[a], lat.dims[a], i);
            ASSERT_EQ(double(float(c)), c) << "axis " << a << " voxel " << i << ": the test needs exact positions";
            axis[a].push_back(float(c));
        }
    for (int z = 0; z < lat.dims[2]; ++z)
        for (int y = 0; y < lat.dims[1]; ++y)
            for (int x = 0; x < lat.dims[0]; ++x) pts.push_back({axis[0][x], axis[1][y], axis[2][z], 0});
    const auto r = b->evaluateFractal(p, pts);
    ASSERT_EQ(l.values.size(), pts.size());
    std::uint64_t its = 0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
        ASSERT_EQ(l.values[i], r.values[i]) << "voxel " << i << " at (" << pts[i].x << ", " << pts[i].y << ", "
                                             << pts[i].z << "), bit for bit";
        ASSERT_EQ(l.periods[i], r.periods[i]) << "voxel " << i << " at (" << pts[i].x << ", " << pts[i].y << ", "
                                               << pts[i].z << ")";
        its += r.iterations[i];
    }
    EXPECT_EQ(stats.iterations, its);
    EXPECT_EQ(stats.voxels, pts.size());
}

INSTANTIATE_TEST_SUITE_P(Backends, FractalTest, ::testing::Values("reference", "opencl"));

// ---- The 4D slice against the double-precision oracle -----------------------

struct SliceCase {
    std::string name;
    Formula formula;
    SliceSettings slice;
    oracle::Frame frame;  // what docs/scene.md says the slice is, written independently
    LatticeSettings lattice;
};
void PrintTo(const SliceCase& c, std::ostream* os) { *os << c.name; }

// An orthonormal frame whose axes all mix the four 4D axes, with distinct real
// parts, so that no symmetry of the sets (both depend only on the real part and
// the length of the imaginary part, for c in the complex plane) hides a swap.
// The columns 1, i, k of left multiplication by the unit quaternion (1, 2, 2, 4) / 5.
SliceSettings explicitAxes(Vec4 origin) {
    SliceSettings s;
    s.axes = SliceAxes{{0.2, 0.4, 0.4, 0.8}, {-0.4, 0.2, 0.8, -0.4}, {-0.8, 0.4, -0.4, 0.2}};
    s.origin = origin;
    s.k = 5;                              // ignored with axes
    s.rotation_deg = {40, 0, 0, 0, 0, 0};  // ignored with axes
    return s;
}
oracle::Frame frameOf(const SliceSettings& s) {
    return {*s.origin, (*s.axes).u, (*s.axes).v, (*s.axes).w};
}
SliceSettings rotated(double k, std::array<double, 6> deg) {
    SliceSettings s;
    s.k = k;
    s.rotation_deg = deg;
    return s;
}
LatticeSettings oddLattice(Vec3 box_min, Vec3 box_max) {
    LatticeSettings l;
    l.dims = {37, 29, 23};  // no spacing a float exactly, x not a multiple of the lanes
    l.box_min = box_min;
    l.box_max = box_max;
    return l;
}

std::vector<SliceCase> sliceCases() {
    const auto ja = explicitAxes({0.05, -0.1, 0.15, 0.2}), ma = explicitAxes({-0.6, 0.1, -0.05, 0.15});
    const auto jr = rotated(0.1, {0, 0, 35, 0, 25, 0}), mr = rotated(-0.05, {10, 0, 30, 20, 0, 15});
    const auto jbox = oddLattice({-1.45, -1.3, -1.2}, {1.35, 1.4, 1.3});
    const auto mbox = oddLattice({-1.6, -1.4, -1.3}, {1.4, 1.5, 1.25});
    return {{"JuliaRotated", Formula::Julia, jr, oracle::rotatedFrame(0.1, jr.rotation_deg), jbox},
            {"JuliaAxesAndOrigin", Formula::Julia, ja, frameOf(ja), jbox},
            {"MandelbrotRotated", Formula::Mandelbrot, mr, oracle::rotatedFrame(-0.05, mr.rotation_deg), mbox},
            {"MandelbrotAxesAndOrigin", Formula::Mandelbrot, ma, frameOf(ma), mbox}};
}

class SliceOracleTest : public ::testing::TestWithParam<std::tuple<std::string, SliceCase>> {};

// Truth: lattice voxel i (at the scene box's vertex-centred position p) holds the fractal of the
// 4D point o + p.x u + p.y v + p.z w, computed in double by the oracle with 64 iterations: inside
// or outside and the escape count exactly (the point kernel's count, at the same p rounded to
// float), the smooth count within 1e-3 iterations, the period exactly. Compared only where the
// oracle's first-order bound on the float orbit's error leaves the answer certain (boundary points
// are chaotic: a float rounding decides them); of those, at most 0.1% may still differ, and at
// least 90% of the voxels must be compared. (Without the exclusion 30-72 voxels of each case,
// 0.1-0.3%, differ here.)
TEST_P(SliceOracleTest, LatticeMatchesTheOracleAtTheSlicePoint) {
    const auto& [backend_name, sc] = GetParam();
    auto b = backend_name == "opencl" ? test::openclBackend() : test::referenceBackend();
    FractalSettings f;
    f.formula = sc.formula;
    // Julia: off the complex plane; a rotation of imaginary space takes it to -0.123 + 0.735i, in
    // the rabbit's bulb, so the inside points have period 3
    f.c = {-0.123, 0.6, 0.3, 0.3};
    f.max_iterations = 64;
    f.max_period = 16;
    f.slice = sc.slice;
    const LatticeSettings& lat = sc.lattice;
    const auto p = makeFractalParams(f, lat);
    b->generateFractal(p);
    const auto l = b->readLattice();
    const auto [nx, ny, nz] = lat.dims;
    std::vector<float4> pts;
    std::vector<std::array<double, 3>> world;
    for (int z = 0; z < nz; ++z)
        for (int y = 0; y < ny; ++y)
            for (int x = 0; x < nx; ++x) {
                world.push_back({oracle::voxelCoordinate(lat.box_min[0], lat.box_max[0], nx, x),
                                 oracle::voxelCoordinate(lat.box_min[1], lat.box_max[1], ny, y),
                                 oracle::voxelCoordinate(lat.box_min[2], lat.box_max[2], nz, z)});
                pts.push_back({float(world.back()[0]), float(world.back()[1]), float(world.back()[2]), 0});
            }
    const auto r = b->evaluateFractal(p, pts);
    ASSERT_EQ(l.values.size(), pts.size());

    const double nu_tolerance = 1e-3;  // smooth count, in iterations
    const double levels = f.max_iterations + 1;
    const oracle::Quat c{f.c[0], f.c[1], f.c[2], f.c[3]};
    const double origin_size = oracle::norm(sc.frame.origin);
    double box_size = 0;
    for (int a = 0; a < 3; ++a) box_size = std::max(box_size, std::fabs(lat.box_min[a]));
    std::size_t counts = 0, smooths = 0, periods = 0, mismatches = 0, inside = 0, with_period = 0;
    std::string first_mismatch;
    auto mismatch = [&](std::size_t i, const std::string& what) {
        ++mismatches;
        if (first_mismatch.empty())
            first_mismatch = "voxel " + std::to_string(i) + " at world (" + std::to_string(world[i][0]) + ", " +
                             std::to_string(world[i][1]) + ", " + std::to_string(world[i][2]) + "): " + what;
    };
    for (std::size_t i = 0; i < pts.size(); ++i) {
        const auto& w = world[i];
        const oracle::Quat x = oracle::slicePoint(sc.frame, w[0], w[1], w[2]);
        // the kernels' rounding of p (box_min + i * spacing in float, a few units of roundoff of
        // |box_min| + |p|) and of o + p.x u + p.y v + p.z w (float axes, three products, three sums)
        const double x_error = 16 * oracle::kUnitRoundoff *
                               (origin_size + box_size + std::fabs(w[0]) + std::fabs(w[1]) + std::fabs(w[2]));
        const auto o = oracle::orbit(sc.formula == Formula::Julia, x, c, f.max_iterations, f.bailout, f.max_period,
                                     f.period_tolerance, x_error);
        if (!o.count_certain) continue;
        ++counts;
        if (r.iterations[i] != o.iterations)
            mismatch(i, "point kernel escape count " + std::to_string(r.iterations[i]) + ", oracle " +
                            std::to_string(o.iterations));
        if ((l.values[i] == 1.0f) != !o.escaped) {
            mismatch(i, "lattice value " + std::to_string(l.values[i]) + ", oracle " +
                            (o.escaped ? "escapes at " + std::to_string(o.iterations) : std::string("inside")));
            continue;
        }
        if (o.escaped) {
            if (oracle::kSafety * o.smooth_error >= nu_tolerance) continue;
            ++smooths;
            const double nu = double(l.values[i]) * levels;
            if (std::fabs(nu - o.smooth) > nu_tolerance)
                mismatch(i, "smooth count " + std::to_string(nu) + ", oracle " + std::to_string(o.smooth) +
                                " (tolerance 1e-3)");
        } else {
            ++inside;
            if (!o.period_certain) continue;
            ++periods;
            if (o.period) ++with_period;
            if (l.periods[i] != o.period)
                mismatch(i, "period " + std::to_string(l.periods[i]) + ", oracle " + std::to_string(o.period));
        }
    }
    const std::string summary = std::to_string(counts) + " of " + std::to_string(pts.size()) +
                                " voxels certain (" + std::to_string(smooths) + " smooth counts, " +
                                std::to_string(periods) + " periods of " + std::to_string(inside) + " inside, " +
                                std::to_string(with_period) + " non-zero)";
    EXPECT_LE(mismatches, counts / 1000) << mismatches << " mismatching checks (budget 0.1% of the certain voxels); first: "
                                         << first_mismatch << "; " << summary;
    // the exclusions leave most of the lattice, and every kind of answer, compared
    EXPECT_GE(counts, pts.size() * 9 / 10) << summary;
    EXPECT_GE(smooths, counts / 2) << summary;
    EXPECT_GT(with_period, 0u) << summary;
    RecordProperty("compared", summary + ", " + std::to_string(mismatches) + " mismatching checks");
}

INSTANTIATE_TEST_SUITE_P(Slices, SliceOracleTest,
                         ::testing::Combine(::testing::Values("reference", "opencl"), ::testing::ValuesIn(sliceCases())),
                         [](const auto& info) {
                             return std::get<1>(info.param).name + "_" + std::get<0>(info.param);
                         });

// Truth: std::log. The lane log of the smooth count is a series, not libm.
TEST(LanesLogTest, MatchesTheNaturalLogarithm) {
    double worst = 0;
    for (double x = 1e-3; x < 1e7; x *= 1.0137) {
        const double got = shared::fv_lanes_log(float(x)), want = std::log(double(float(x)));
        worst = test::worseOf(worst, std::fabs(got - want) / std::max(1.0, std::fabs(want)));
    }
    EXPECT_LT(worst, 1e-6);
}

// Truth: std::exp2, std::exp, std::pow in double. The ray caster's packets
// evaluate opacity (1 - e^(-sigma L)) and the specular power with these.
TEST(LanesExpTest, MatchExp2ExpAndPow) {
    double worst2 = 0, worst_e = 0, worst_pow = 0;
    for (double x = -125.9; x < 126.9; x += 0.00731) {
        const double got = shared::fv_lanes_exp2(float(x)), want = std::exp2(double(float(x)));
        worst2 = test::worseOf(worst2, std::fabs(got - want) / want);
    }
    for (double x = -80; x < 80; x += 0.00377) {
        const double got = shared::fv_lanes_exp(float(x)), want = std::exp(double(float(x)));
        worst_e = test::worseOf(worst_e, std::fabs(got - want) / want);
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
                worst_squared = test::worseOf(worst_squared, std::fabs(got - want) / (y * std::ldexp(1.0, -23)));
            else
                worst_pow = test::worseOf(worst_pow, std::fabs(got - want));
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
