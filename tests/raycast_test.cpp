// Ray casting against analytic truths, on synthetic lattices, on both backends.
#include <gtest/gtest.h>

#include <Imath/half.h>

#include <algorithm>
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

// The ray of pixel (px, py) of a perspective camera, as docs/scene.md
// defines it (fov vertical, right = forward x up, row 0 at the top), in double.
std::array<double, 3> perspectiveDir(const Scene& s, int px, int py) {
    using V = std::array<double, 3>;
    const auto& c = s.camera;
    auto unit = [](V a) {
        const double l = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
        return V{a[0] / l, a[1] / l, a[2] / l};
    };
    auto cross = [](V a, V b) { return V{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}; };
    const V f = unit({c.target[0] - c.eye[0], c.target[1] - c.eye[1], c.target[2] - c.eye[2]});
    const V r = unit(cross(f, c.up)), u = cross(r, f);
    const double h = std::tan(c.fov_deg * M_PI / 360), aspect = double(s.render.width) / s.render.height;
    const double sx = (px + 0.5) / s.render.width * 2 - 1, sy = 1 - (py + 0.5) / s.render.height * 2;
    V d;
    for (int a = 0; a < 3; ++a) d[a] = f[a] + r[a] * h * aspect * sx + u[a] * h * sy;
    return unit(d);
}

// Truth: in composite mode the depth Z is where the accumulated opacity first
// reaches 0.5: in a slab of constant extinction sigma (per voxel of path) that
// is L = ln 2 / sigma voxels of path past the slab's entry (6.58 voxels here),
// measured in world units from the eye plane (orthographic) or the eye
// (perspective). Z is the position of the sample whose segment
// [t - step/2, t + step/2] takes the opacity past 0.5, so the tolerance is half
// a step (in world units along the ray) plus the table's half-precision
// extinction (relative 2^-11 in L; 1e-3 L allowed). Both orders, several
// steps, a slab whose voxels are 2 world units deep, and oblique rays. Path is
// counted in the smallest voxel spacing in the world (docs/scene.md,
// render.step), so the deep voxels change nothing: x and y keep spacing 1.
TEST_P(RaycastTest, CompositeDepthIsWhereOpacityFirstReachesHalf) {
    auto b = backend();
    const int L = 20;
    const std::array<int, 3> dims{8, 8, L + 1};
    b->setLattice(test::syntheticLattice(dims, [](int, int, int) { return 0.5f; }));
    const double opacity = 0.1, sigma = -std::log(1 - opacity), half = std::log(2.0) / sigma;
    for (CompositeOrder order : {CompositeOrder::FrontToBack, CompositeOrder::BackToFront})
        for (double step : {0.25, 0.5, 1.0, 0.37})
            for (int camera = 0; camera < 3; ++camera) {
                Scene s = test::syntheticScene(dims, opacity);
                s.render.order = order;
                s.render.step = step;
                // 0: orthographic along +z, eye plane at z = -10, slab entry at z = 0
                // 1: the same with voxels 2 world units deep (the smallest spacing, of x and y,
                //    stays 1: the same depth in the world)
                // 2: perspective from (3.5, 3.5, -10), fov 10 degrees: every ray enters
                //    through z = 0 and stays in the box past L (within 1.4 voxels of the axis)
                double spacing_z = 1;
                if (camera == 1) {
                    spacing_z = 2;
                    s.lattice.box_max[2] = spacing_z * L;
                } else if (camera == 2) {
                    s.camera.projection = Projection::Perspective;
                    s.camera.fov_deg = 10;
                }
                const Image img = render(*b, s);
                for (int py = 0; py < img.height; ++py)
                    for (int px = 0; px < img.width; ++px) {
                        double want, tol;
                        if (camera < 2) {
                            want = 10 + half;
                            tol = step / 2 + 1e-3 * half;
                        } else {
                            const double dz = perspectiveDir(s, px, py)[2];
                            want = 10 / dz + half;  // world = voxel units
                            tol = step / 2 + 1e-3 * half;
                        }
                        ASSERT_NEAR(img.depth[px + img.width * py], want, tol)
                            << (order == CompositeOrder::FrontToBack ? "front to back" : "back to front") << ", step "
                            << step << ", camera " << camera << ", pixel " << px << "," << py
                            << ": Z must be where 1 - exp(-sigma d) reaches 0.5, d = ln 2 / sigma = " << half
                            << " voxels past the entry, within half a step";
                    }
            }
}

// Truth: the kernel's depths are the twin's, within 1e-5 relative (the same
// shared code; float rounding of exp may differ), with jitter on and off, in
// both orders, orthographic and perspective.
TEST(CompositeDepthTest, KernelAndTwinDepthsAgree) {
    auto cl = test::openclBackend();
    auto ref = test::referenceBackend();
    const int L = 20;
    const std::array<int, 3> dims{8, 8, L + 1};
    const auto lat = test::syntheticLattice(dims, [](int, int, int) { return 0.5f; });
    cl->setLattice(lat);
    ref->setLattice(lat);
    for (CompositeOrder order : {CompositeOrder::FrontToBack, CompositeOrder::BackToFront})
        for (bool jitter : {false, true})
            for (Projection projection : {Projection::Orthographic, Projection::Perspective}) {
                Scene s = test::syntheticScene(dims, 0.1);
                s.render.order = order;
                s.render.jitter = jitter;
                s.render.step = 0.37;
                s.camera.projection = projection;
                s.camera.fov_deg = 10;
                const auto p = makeRenderParams(s);
                const auto lut = bakeTransferFunction(s.transfer);
                Image a, r;
                cl->render(p, lut, {}, a, {});
                ref->render(p, lut, {}, r, {});
                ASSERT_EQ(a.depth.size(), r.depth.size());
                for (std::size_t i = 0; i < r.depth.size(); ++i) {
                    ASSERT_TRUE(std::isfinite(r.depth[i])) << "pixel " << i << ": the slab reaches opacity 0.5";
                    ASSERT_NEAR(a.depth[i], r.depth[i], 1e-5 * r.depth[i])
                        << (order == CompositeOrder::FrontToBack ? "front to back" : "back to front") << ", jitter "
                        << jitter << ", " << (projection == Projection::Perspective ? "perspective" : "orthographic")
                        << ", pixel " << i << ": kernel depth vs twin depth";
                }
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

// The sphere field R - |x - c| on an n^3 lattice (world = voxel units).
HostLattice sphereLattice(int n, double R) {
    const double c = (n - 1) / 2.0;
    return test::syntheticLattice({n, n, n}, [=](int x, int y, int z) {
        return float(R - std::sqrt((x - c) * (x - c) + (y - c) * (y - c) + (z - c) * (z - c)));
    });
}

// Normals, on both backends' gradients (the OpenCL backend computes them on
// the device, fv_voxel_gradients, and readLattice returns them).
class IsosurfaceNormalTest : public RaycastTest {};

// Truth: the gradient at the hit, from precomputed central differences packed
// (fv_pack_gradient) and interpolated trilinearly, is radial within 2 degrees;
// a gradient that is zero, or not finite, fails (checked with the shared
// functions, which the kernel runs unchanged, on the backend's gradients).
TEST_P(IsosurfaceNormalTest, NormalsAreRadial) {
    auto b = backend();
    const int n = 48;
    const std::array<int, 3> dims{n, n, n};
    const double c = (n - 1) / 2.0, R = 16.0;
    b->setLattice(sphereLattice(n, R));
    const auto lat = b->readLattice();
    Scene s = test::syntheticScene(dims, 1.0);
    s.render.mode = RenderMode::Isosurface;
    s.render.iso_value = 0.0;
    s.render.width = s.render.height = 97;  // rays between voxel columns too
    const auto P = makeRenderParams(s);
    const HostBrickPool pool = buildBrickPool(lat, 8);
    const shared::FvVolumeView v = brickedView(pool);
    double worst = 0;
    int hits = 0, degenerate = 0;
    std::string first_degenerate;
    for (int py = 0; py < 97; ++py)
        for (int px = 0; px < 97; ++px) {
            const auto ray = shared::fv_camera_ray(&P, px, py);
            shared::FvPixel counts = shared::fv_empty_pixel();
            const auto hit = shared::fv_find_iso(&P, &v, &ray, &counts);
            if (hit.t < 0) continue;
            const float4 g = shared::fv_sample_gradient(&v, hit.position);
            const double rx = hit.position.x - c, ry = hit.position.y - c, rz = hit.position.z - c;
            // rays grazing the silhouette are excluded: their hit is where trilinear R-|x| flattens
            if (rz > -0.3 * R) continue;
            const double rl = std::sqrt(rx * rx + ry * ry + rz * rz);
            const double gl = std::sqrt(double(g.x) * g.x + double(g.y) * g.y + double(g.z) * g.z);
            const double cosang = -(g.x * rx + g.y * ry + g.z * rz) / (gl * rl);
            ++hits;
            // a zero gradient gives 0/0 = NaN: no angle, a failure (std::min(1.0, NaN) is 1: 0 degrees)
            if (!(gl > 0) || !std::isfinite(cosang)) {
                if (degenerate++ == 0)
                    first_degenerate = "pixel " + std::to_string(px) + "," + std::to_string(py) + " gradient (" +
                                       std::to_string(g.x) + ", " + std::to_string(g.y) + ", " + std::to_string(g.z) + ")";
                continue;
            }
            worst = test::worseOf(worst, std::acos(std::clamp(cosang, -1.0, 1.0)) * 180 / M_PI);
        }
    EXPECT_GT(hits, 1000);
    EXPECT_EQ(degenerate, 0) << "hits whose gradient is zero or not finite; first: " << first_degenerate;
    EXPECT_LT(worst, 2.0) << "worst normal error in degrees";
}

// Truth: the rendered isosurface of the sphere, lit by one directional light l
// with ambient 0, diffuse 1, no specular and a white surface, shows
// max(0, n.l) per pixel, n the radial normal at the exact hit (where the ray
// meets the sphere of radius R), within 0.01 (0.6 degrees of normal error;
// 0.0023 seen: central differences of R - |x| at radius 16, the packing's
// rounding, the hit's offset along the ray). That checks the gradients the
// backend computed and packed into its own brick pool (on the device for
// OpenCL), as the render's shading sees them.
TEST_P(IsosurfaceNormalTest, ShadedSphereShowsNDotLOfTheRadialNormal) {
    auto b = backend();
    const int n = 48;
    const std::array<int, 3> dims{n, n, n};
    const double c = (n - 1) / 2.0, R = 16.0;
    b->setLattice(sphereLattice(n, R));
    Scene s = test::syntheticScene(dims, 1.0);
    s.render.mode = RenderMode::Isosurface;
    s.render.iso_value = 0.0;
    s.transfer.domain = {-30, 30};
    s.transfer.points = {{-30, {1, 1, 1, 1}}, {30, {1, 1, 1, 1}}};
    s.shading.model = ShadingModel::Phong;
    s.shading.ambient = 0;
    s.shading.diffuse = 1;
    s.shading.specular = 0;
    s.shading.headlight = false;
    const std::array<double, 3> l0{1, -0.8, -0.6};  // towards the light: left of and below the view, a little in front
    const double ll = std::sqrt(l0[0] * l0[0] + l0[1] * l0[1] + l0[2] * l0[2]);
    const std::array<double, 3> l{l0[0] / ll, l0[1] / ll, l0[2] / ll};
    s.shading.lights = {Light{l0, {1, 1, 1}, 1.0}};
    const Image img = render(*b, s);
    double worst = 0;
    int checked = 0, lit = 0, dark = 0;
    std::string where;
    for (int py = 0; py < n; ++py)
        for (int px = 0; px < n; ++px) {
            // pixel (px, py) looks along +z through voxel column (n-1-px, n-1-py)
            const double x = n - 1 - px - c, y = n - 1 - py - c, r2 = x * x + y * y;
            if (r2 > (0.95 * R) * (0.95 * R)) continue;  // as NormalsAreRadial: grazing rays excluded
            const double z = -std::sqrt(R * R - r2);     // the near side of the sphere
            const double ndl = (x * l[0] + y * l[1] + z * l[2]) / R;
            const double want = std::max(0.0, ndl), got = img.rgba[4 * (px + n * py)];
            const double e = std::isfinite(got) ? std::fabs(got - want) : INFINITY;
            if (e > worst) {
                worst = e;
                where = "pixel " + std::to_string(px) + "," + std::to_string(py) + ": got " + std::to_string(got) +
                        " want max(0, n.l) = " + std::to_string(want);
            }
            ++checked;
            if (ndl > 0.05) ++lit;
            if (ndl < -0.05) ++dark;
        }
    EXPECT_GT(checked, 500);
    EXPECT_GT(lit, 300);
    EXPECT_GT(dark, 50) << "the test needs pixels facing away from the light";
    EXPECT_LE(worst, 0.01) << where;
}

INSTANTIATE_TEST_SUITE_P(Backends, IsosurfaceNormalTest, ::testing::Values("reference", "opencl"));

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
