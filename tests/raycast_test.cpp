// Ray casting against analytic truths, on synthetic lattices, on both backends.
#include <gtest/gtest.h>

#include <Imath/half.h>

#include <bit>
#include <cmath>
#include <random>

#include "host/render/brick_pool.h"
#include "host/render/frame_params.h"
#include "kernels/shared/raycast.h"
#include "tests/test_support.h"

namespace fracvol {
namespace {

class RaycastTest : public ::testing::TestWithParam<std::string> {
protected:
    std::unique_ptr<RenderBackend> backend() {
        return GetParam() == "opencl" ? test::openclBackend() : test::referenceBackend();
    }
    Image render(RenderBackend& b, const Scene& s, FrameStats* stats = nullptr) {
        Image img;
        FrameStats st = b.render(makeRenderParams(s), bakeTransferFunction(s.transfer), periodPalette(s.transfer),
                                 img, {});
        if (stats) *stats = st;
        return img;
    }
};

// Truth: a slab of constant extinction sigma = -ln(1 - opacity) per voxel and
// thickness L voxels has alpha 1 - exp(-sigma L), whatever the step.
TEST_P(RaycastTest, ConstantSlabAlpha) {
    auto b = backend();
    const int L = 20;
    const std::array<int, 3> dims{8, 8, L + 1};
    b->setLattice(test::syntheticLattice(dims, [](int, int, int) { return 0.5f; }));
    const double opacity = 0.1, sigma = -std::log(1 - opacity);
    for (double step : {0.25, 0.5, 1.0, 0.37}) {
        Scene s = test::syntheticScene(dims, opacity);
        s.render.step = step;
        const Image img = render(*b, s);
        const double expected = 1 - std::exp(-sigma * L);
        for (int i = 0; i < img.width * img.height; ++i)
            ASSERT_NEAR(img.rgba[4 * i + 3], expected, 0.01 * expected) << "step " << step << " pixel " << i;
        // white colour, premultiplied
        EXPECT_NEAR(img.rgba[0], 0.5 * expected, 0.01 * expected) << "step " << step;
    }
}

// Truth: back-to-front and front-to-back compositing are the same integral.
TEST_P(RaycastTest, BackToFrontEqualsFrontToBack) {
    auto b = backend();
    const std::array<int, 3> dims{16, 16, 24};
    b->setLattice(test::syntheticLattice(dims, [](int x, int y, int z) { return float((x * 7 + y * 3 + z * 5) % 11) / 10.0f; }));
    Scene s = test::syntheticScene(dims, 0.2);
    s.transfer.points = {{0.0, {1, 0, 0, 0.0}}, {0.5, {0, 1, 0, 0.3}}, {1.0, {0, 0, 1, 0.6}}};
    const Image ftb = render(*b, s);
    s.render.order = CompositeOrder::BackToFront;
    const Image btf = render(*b, s);
    const auto d = test::compareImages(ftb, btf, 1e-5);
    EXPECT_LT(d.max_abs, 1e-5);
    for (std::size_t i = 0; i < ftb.depth.size(); ++i) EXPECT_EQ(ftb.depth[i], btf.depth[i]) << "pixel " << i;
}

// Truth: trilinear reconstruction is exact for a linear field.
TEST(TrilinearTest, ReproducesALinearFieldExactly) {
    const std::array<int, 3> dims{9, 7, 5};
    auto f = [](double x, double y, double z) { return 0.03 * x - 0.02 * y + 0.05 * z + 0.1; };
    auto l = test::syntheticLattice(dims, [&](int x, int y, int z) { return float(f(x, y, z)); });
    l.gradients.assign(l.values.size(), float4{});
    const HostBrickPool pool = buildBrickPool(l, 4);
    const shared::FvVolumeView v = brickedView(pool);
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> ux(0, 8), uy(0, 6), uz(0, 4);
    for (int i = 0; i < 10000; ++i) {
        float4 p{ux(rng), uy(rng), uz(rng), 0};
        ASSERT_NEAR(shared::fv_sample_value(&v, p), f(p.x, p.y, p.z), 2e-7) << p.x << " " << p.y << " " << p.z;
    }
    // lattice corners and faces, exactly
    EXPECT_NEAR(shared::fv_sample_value(&v, float4{8, 6, 4, 0}), f(8, 6, 4), 1e-7);
    EXPECT_NEAR(shared::fv_sample_value(&v, float4{0, 0, 0, 0}), f(0, 0, 0), 1e-7);
}

// Truth: maximum intensity projection returns the largest sample; with step 1
// and the orthographic grid anchored at z = -10, samples sit on the voxels.
TEST_P(RaycastTest, MipReturnsTheMaximumAlongTheRay) {
    auto b = backend();
    const std::array<int, 3> dims{8, 8, 16};
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(0, 1);
    auto lat = test::syntheticLattice(dims, [&](int, int, int) { return u(rng); });
    b->setLattice(lat);
    Scene s = test::syntheticScene(dims, 1.0);
    s.render.mode = RenderMode::Mip;
    s.render.step = 1.0;
    s.transfer.points = {{0.0, {0, 0, 0, 1}}, {1.0, {1, 1, 1, 1}}};
    const Image img = render(*b, s);
    for (int py = 0; py < 8; ++py)
        for (int px = 0; px < 8; ++px) {
            const int x = 7 - px, y = 7 - py;
            float m = 0;
            for (int z = 0; z < 16; ++z) m = std::max(m, lat.values[x + 8 * (y + 8 * z)]);
            EXPECT_NEAR(img.rgba[4 * (px + 8 * py)], m, 1e-3) << "column " << x << "," << y;
        }
}

// Truth: the isosurface f = R - |x - centre| = 0 is the sphere of radius R: the
// hit depth is known per ray, the normal is radial.
TEST_P(RaycastTest, IsosurfaceOfASphere) {
    auto b = backend();
    const int n = 48;
    const std::array<int, 3> dims{n, n, n};
    const double c = (n - 1) / 2.0, R = 16.0;
    auto field = [&](int x, int y, int z) {
        return float(R - std::sqrt((x - c) * (x - c) + (y - c) * (y - c) + (z - c) * (z - c)));
    };
    b->setLattice(test::syntheticLattice(dims, field));
    Scene s = test::syntheticScene(dims, 1.0);
    s.render.mode = RenderMode::Isosurface;
    s.render.iso_value = 0.0;
    s.transfer.domain = {-30, 30};
    s.shading.model = ShadingModel::BlinnPhong;
    const Image img = render(*b, s);
    int hits = 0;
    for (int py = 0; py < n; ++py)
        for (int px = 0; px < n; ++px) {
            const double x = n - 1 - px, y = n - 1 - py, r2 = (x - c) * (x - c) + (y - c) * (y - c);
            const float z = img.depth[px + n * py];
            if (r2 < (R - 1) * (R - 1)) {
                const double expected = 10.0 + c - std::sqrt(R * R - r2);  // eye plane at z = -10
                EXPECT_NEAR(z, expected, 0.25) << "pixel " << px << "," << py;
                EXPECT_EQ(img.rgba[4 * (px + n * py) + 3], 1.0f);
                ++hits;
            } else if (r2 > (R + 1) * (R + 1)) {
                EXPECT_TRUE(std::isinf(z)) << "pixel " << px << "," << py;
            }
        }
    EXPECT_GT(hits, 600);
}

// Normals: the gradient at the hit, from precomputed central differences
// interpolated trilinearly, is radial within 2 degrees (checked on the twin's
// shared functions, which the kernel runs unchanged).
TEST(IsosurfaceNormalTest, NormalsAreRadial) {
    auto b = test::referenceBackend();
    const int n = 48;
    const std::array<int, 3> dims{n, n, n};
    const double c = (n - 1) / 2.0, R = 16.0;
    b->setLattice(test::syntheticLattice(dims, [&](int x, int y, int z) {
        return float(R - std::sqrt((x - c) * (x - c) + (y - c) * (y - c) + (z - c) * (z - c)));
    }));
    const auto lat = b->readLattice();
    Scene s = test::syntheticScene(dims, 1.0);
    s.render.mode = RenderMode::Isosurface;
    s.render.iso_value = 0.0;
    s.render.width = s.render.height = 97;  // rays between voxel columns too
    const auto P = makeRenderParams(s);
    const HostBrickPool pool = buildBrickPool(lat, 8);
    const shared::FvVolumeView v = brickedView(pool);
    double worst = 0;
    int hits = 0;
    for (int py = 0; py < 97; ++py)
        for (int px = 0; px < 97; ++px) {
            const auto ray = shared::fv_camera_ray(&P, px, py);
            shared::FvPixel counts = shared::fv_empty_pixel();
            const auto hit = shared::fv_find_iso(&P, &v, &ray, &counts);
            if (hit.t < 0) continue;
            const float4 g = shared::fv_sample_gradient(&v, hit.position);
            const double rx = hit.position.x - c, ry = hit.position.y - c, rz = hit.position.z - c;
            const double rl = std::sqrt(rx * rx + ry * ry + rz * rz);
            const double gl = std::sqrt(double(g.x) * g.x + double(g.y) * g.y + double(g.z) * g.z);
            const double cosang = -(g.x * rx + g.y * ry + g.z * rz) / (gl * rl);
            // rays grazing the silhouette are excluded: their hit is where trilinear R-|x| flattens
            if (rz > -0.3 * R) continue;
            worst = std::max(worst, std::acos(std::min(1.0, cosang)) * 180 / M_PI);
            ++hits;
        }
    EXPECT_GT(hits, 1000);
    EXPECT_LT(worst, 2.0) << "worst normal error in degrees";
}

// Truth: stopping at opacity 0.99 leaves at most 0.01 of light uncomposited,
// so no pixel moves by more than 0.01; it takes fewer samples.
TEST_P(RaycastTest, EarlyTerminationChangesLittleAndSavesSamples) {
    auto b = backend();
    Scene s = test::smallDefaultScene(48, 48);
    b->generateFractal(makeFractalParams(s.fractal, s.lattice));
    s.render.early_termination = 1.0;
    FrameStats full, early;
    const Image a = render(*b, s, &full);
    s.render.early_termination = 0.99;
    const Image e = render(*b, s, &early);
    const auto d = test::compareImages(a, e, 0.01);
    EXPECT_LE(d.max_abs, 0.01);
    EXPECT_LT(early.samples, full.samples);
}

// Truth: jitter moves samples by less than one step; with it the slab is unchanged.
TEST_P(RaycastTest, JitterKeepsTheSlabIntegral) {
    auto b = backend();
    const std::array<int, 3> dims{8, 8, 11};
    b->setLattice(test::syntheticLattice(dims, [](int, int, int) { return 0.5f; }));
    Scene s = test::syntheticScene(dims, 0.2);
    s.render.jitter = true;
    const Image img = render(*b, s);
    const double expected = 1 - std::pow(0.8, 10);
    for (int i = 0; i < 64; ++i) ASSERT_NEAR(img.rgba[4 * i + 3], expected, 1e-4);
}

// Truth: interior voxels take their period's palette colour, exterior ones the
// transfer function's; with rays along voxel columns there is no blending.
TEST_P(RaycastTest, InteriorColouredByPeriod) {
    auto b = backend();
    const std::array<int, 3> dims{8, 8, 12};
    auto lat = test::syntheticLattice(dims, [](int, int, int) { return 0.5f; });
    for (int z = 0; z < 12; ++z)
        for (int y = 0; y < 8; ++y)
            for (int x = 0; x < 4; ++x) lat.periods[x + 8 * (y + 8 * z)] = 2;
    b->setLattice(lat);
    Scene s = test::syntheticScene(dims, 0.3);
    s.transfer.points = {{0.0, {1, 1, 1, 0.3}}, {1.0, {1, 1, 1, 0.3}}};
    s.transfer.color_by_period = true;
    s.transfer.period_palette = {{1, 0, 0}, {0, 1, 0}};
    const Image img = render(*b, s);
    for (int py = 0; py < 8; ++py)
        for (int px = 0; px < 8; ++px) {
            const float* c = &img.rgba[4 * (px + 8 * py)];
            const int x = 7 - px;
            EXPECT_GT(c[3], 0.9f);
            EXPECT_NEAR(c[1], c[3], 1e-5) << "column " << x;
            if (x <= 3) {
                EXPECT_NEAR(c[0], 0.0f, 1e-5) << "column " << x << " is inside: palette green";
            } else {
                EXPECT_NEAR(c[0], c[3], 1e-5) << "column " << x << " is outside: transfer-function white";
            }
        }
}

// Truth: IEEE binary16 as Imath converts it. Every non-negative finite half
// (normal, subnormal, zero) decodes exactly, scalar and lane-wise.
TEST(LutTest, HalfDecodeIsExact) {
    for (std::uint32_t h = 0; h < 0x7c00u; ++h) {
        Imath::half ref;
        ref.setBits(static_cast<unsigned short>(h));
        ASSERT_EQ(std::bit_cast<std::uint32_t>(shared::fv_half_to_float(h)), std::bit_cast<std::uint32_t>(float(ref)))
            << std::hex << h;
        ASSERT_EQ(shared::fv_half_to_float_lanes(h), float(ref)) << std::hex << h;
        // the upper half of a word is ignored (the kernels shift the other value out)
        ASSERT_EQ(shared::fv_half_to_float(h | 0x3c000000u), float(ref)) << std::hex << h;
    }
}

// Truth: the baked table is the transfer function's piecewise-linear rgba
// (opacity as extinction -ln(1 - a)) within binary16 rounding (relative
// 2^-11, or 2^-25 absolute near zero), and the packed table the kernels read
// decodes to exactly the baked numbers.
TEST(LutTest, BakedTableIsHalfExactAndPackedLosslessly) {
    Scene s = defaultScene();
    s.transfer.lut_size = 4097;  // domain [0, 1]: entry i at value i / 4096
    const auto lut = bakeTransferFunction(s.transfer);
    const auto words = packLut(lut);
    ASSERT_EQ(words.size(), 2 * lut.size());
    const auto& pts = s.transfer.points;
    for (std::size_t i = 0; i < lut.size(); ++i) {
        const shared::float4 e = shared::fv_lut_entry(words.data(), static_cast<int>(i));
        ASSERT_EQ(e.x, lut[i].x) << i;
        ASSERT_EQ(e.y, lut[i].y) << i;
        ASSERT_EQ(e.z, lut[i].z) << i;
        ASSERT_EQ(e.w, lut[i].w) << i;
        const double v = double(i) / 4096;
        std::size_t k = 1;
        while (k + 1 < pts.size() && pts[k].value < v) ++k;
        const double t = std::clamp((v - pts[k - 1].value) / (pts[k].value - pts[k - 1].value), 0.0, 1.0);
        for (int c = 0; c < 4; ++c) {
            double want = pts[k - 1].rgba[c] + (pts[k].rgba[c] - pts[k - 1].rgba[c]) * t;
            if (c == 3) want = -std::log1p(-std::min(want, 1 - 1e-6));
            const double got = c == 0 ? lut[i].x : c == 1 ? lut[i].y : c == 2 ? lut[i].z : lut[i].w;
            ASSERT_NEAR(got, want, std::max(std::ldexp(std::fabs(want), -11), std::ldexp(1.0, -25)))
                << "entry " << i << " component " << c;
        }
    }
}

INSTANTIATE_TEST_SUITE_P(Backends, RaycastTest, ::testing::Values("reference", "opencl"));

}  // namespace
}  // namespace fracvol
