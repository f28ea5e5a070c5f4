// Phong and Blinn-Phong shading against the formulas, written here in double:
//   lit = rgb ka + sum over lights of (rgb kd max(0, n.l) + ks s) * light colour, clamped to [0, 1],
//   s = max(0, n.h)^shininess, h = |l + v| (Blinn-Phong) or s = max(0, r.v)^shininess,
//   r = 2 (n.l) n - l (Phong), and s = 0 where n.l <= 0;
// n = -gradient / |gradient| (world space) turned towards the viewer v, the headlight
// l = -forward of colour white. Both the shared functions called from C++ (the
// per-pixel fv_shade and the packets' fv_shade_lanes) and renders of a plane on
// both backends, in the three marches that shade (isosurface, front to back in
// packets, back to front per pixel).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <sstream>
#include <tuple>

#include "host/render/frame_params.h"
#include "kernels/shared/raycast_lanes.h"
#include "tests/oracle/vec3.h"
#include "tests/test_support.h"

namespace fracvol {
namespace {

using namespace oracle;  // double-precision vector arithmetic

// a rotated by `deg` about the unit axis k (Rodrigues)
Vec3 rotate(const Vec3& a, const Vec3& k, double deg) {
    const double t = deg * std::numbers::pi / 180, c = std::cos(t), s = std::sin(t);
    return add(add(mul(a, c), mul(cross3(k, a), s)), mul(k, dot3(k, a) * (1 - c)));
}

// The formula of the file comment, for unit n (already facing the viewer), v and light directions.
Vec3 expectedLit(const ShadingSettings& sh, const Vec3& rgb, const Vec3& n, const Vec3& v, const Vec3& forward) {
    std::vector<Light> lights = sh.lights;
    if (sh.headlight) lights.push_back(Light{mul(forward, -1), {1, 1, 1}, 1.0});
    Vec3 lit = mul(rgb, sh.ambient);
    for (const Light& light : lights) {
        const Vec3 l = unit(light.direction);
        const double ndl = std::max(0.0, dot3(n, l));
        double s = 0;
        if (ndl > 0) {
            const double base = sh.model == ShadingModel::BlinnPhong ? dot3(n, unit(add(l, v)))
                                                                     : dot3(sub(mul(n, 2 * dot3(n, l)), l), v);
            s = std::pow(std::max(0.0, base), sh.shininess);
        }
        for (int c = 0; c < 3; ++c)
            lit[c] += (rgb[c] * sh.diffuse * ndl + sh.specular * s) * light.color[c] * light.intensity;
    }
    for (double& c : lit) c = std::clamp(c, 0.0, 1.0);
    return lit;
}

// n from a world-space gradient, two-sided as documented: -g / |g|, turned towards the viewer.
Vec3 normalFacing(const Vec3& g_world, const Vec3& v) {
    const Vec3 n = mul(unit(g_world), -1);
    return dot3(n, v) < 0 ? mul(n, -1) : n;
}

ShadingSettings shadingOf(ShadingModel model) {
    ShadingSettings sh;
    sh.model = model;
    sh.ambient = 0.2;
    sh.diffuse = 0.6;
    sh.specular = 0.3;
    sh.shininess = 8;
    sh.gradient_reference = 0.05;  // below every gradient here: full shading
    sh.headlight = false;
    sh.lights.clear();
    return sh;
}

const char* modelName(ShadingModel m) { return m == ShadingModel::Phong ? "phong" : "blinn-phong"; }

// ---------------------------------------------------------------------------
// The shared functions, called from C++ (the twin; the kernels compile the same code).

// A scene with unequal voxel spacings (voxel_per_world 2, 0.8, 1.25), so that
// the voxel-to-world gradient conversion matters, and an oblique camera (the
// headlight's direction).
Scene anisotropicScene(ShadingModel model) {
    Scene s = test::syntheticScene({9, 9, 9}, 0.5);
    s.lattice.box_max = {4, 10, 6.4};
    s.camera.projection = Projection::Perspective;
    s.camera.eye = {-3, -4, 12};
    s.camera.target = {2, 5, 3};
    s.camera.up = {0, 0, 1};
    s.shading = shadingOf(model);
    return s;
}

struct DirectCase {
    Vec3 n;         // unit, world space, before the two-sided turn
    Vec3 v;         // unit, towards the eye
    Vec3 g_voxel;   // the gradient (voxel units) that has normal n
    Vec3 rgb;
};

// Random normals, views and colours; gradients of magnitude >= gradient_reference.
std::vector<DirectCase> directCases(const FvRenderParams& P, std::mt19937& rng) {
    std::normal_distribution<double> g(0, 1);
    std::uniform_real_distribution<double> u(0.05, 1), mag(1, 4);
    std::vector<DirectCase> out;
    for (int i = 0; i < 400; ++i) {
        DirectCase c;
        c.n = unit({g(rng), g(rng), g(rng)});
        c.v = unit({g(rng), g(rng), g(rng)});
        // world gradient along -n; voxel gradient = world gradient / voxel_per_world
        const Vec3 gw = mul(c.n, -mag(rng) * 0.05 * 8);
        c.g_voxel = {gw[0] / P.voxel_per_world.x, gw[1] / P.voxel_per_world.y, gw[2] / P.voxel_per_world.z};
        c.rgb = {u(rng), u(rng), u(rng)};
        out.push_back(c);
    }
    return out;
}

std::vector<Light> randomLights(std::mt19937& rng, int count) {
    std::normal_distribution<double> g(0, 1);
    std::uniform_real_distribution<double> u(0, 1), k(0.2, 1.2);
    std::vector<Light> lights;
    for (int i = 0; i < count; ++i) lights.push_back(Light{{g(rng), g(rng), g(rng)}, {u(rng), u(rng), u(rng)}, k(rng)});
    return lights;
}

shared::float4 f4(const Vec3& a) { return shared::float4{float(a[0]), float(a[1]), float(a[2]), 0.0f}; }

// Runs check(scene, P, case, want, label) for every configuration the formula
// tests cover: both models, integer and fractional shininess, one to three
// random lights with and without the headlight, and the random normals, views
// and colours of directCases; `want` is the formula's colour.
template <class Check>
void forEachShadingCase(std::mt19937& rng, Check&& check) {
    for (ShadingModel model : {ShadingModel::Phong, ShadingModel::BlinnPhong})
        for (double shininess : {8.0, 12.5})
            for (int lights = 1; lights <= 3; ++lights)
                for (bool headlight : {false, true}) {
                    Scene s = anisotropicScene(model);
                    s.shading.shininess = shininess;
                    s.shading.lights = randomLights(rng, lights);
                    s.shading.headlight = headlight;
                    const FvRenderParams P = makeRenderParams(s);
                    const Vec3 forward{P.forward.x, P.forward.y, P.forward.z};
                    for (const DirectCase& c : directCases(P, rng)) {
                        const Vec3 want = expectedLit(s.shading, c.rgb, normalFacing(mul(c.n, -1), c.v), c.v, forward);
                        std::ostringstream label;
                        label << modelName(model) << " shininess " << shininess << " lights " << lights << " headlight "
                              << headlight << " n " << str(c.n) << " v " << str(c.v) << " rgb " << str(c.rgb);
                        check(P, c, want, label.str());
                        if (::testing::Test::HasFatalFailure()) return;
                    }
                }
}

// Truth: fv_shade (isosurface and back-to-front marches) is the formula, within
// 2e-5 (float against double), for both models, one to three lights with and
// without the headlight, integer and fractional shininess.
TEST(ShadingFormulaTest, PerPixelShadeIsPhongOrBlinnPhong) {
    std::mt19937 rng(11);
    forEachShadingCase(rng, [](const FvRenderParams& P, const DirectCase& c, const Vec3& want, const std::string& label) {
        const shared::float4 got = shared::fv_shade(&P, f4(c.rgb), f4(c.g_voxel), f4(c.v), 1.0f);
        const float g3[3] = {got.x, got.y, got.z};
        for (int ch = 0; ch < 3; ++ch) ASSERT_NEAR(g3[ch], want[ch], 2e-5) << label << " channel " << ch;
    });
}

// Truth: fv_shade_lanes (front-to-back packets) is the same formula, within 2e-5.
TEST(ShadingFormulaTest, PacketShadeIsPhongOrBlinnPhong) {
    std::mt19937 rng(12);
    forEachShadingCase(rng, [](const FvRenderParams& P, const DirectCase& c, const Vec3& want, const std::string& label) {
        shared::FvRayLanes r{};
        r.ex = float(c.v[0]);
        r.ey = float(c.v[1]);
        r.ez = float(c.v[2]);
        float cr = float(c.rgb[0]), cg = float(c.rgb[1]), cb = float(c.rgb[2]);
        shared::fv_shade_lanes(&P, &r, float(c.g_voxel[0]), float(c.g_voxel[1]), float(c.g_voxel[2]), FV_MASK_TRUE, &cr,
                               &cg, &cb);
        const float g3[3] = {cr, cg, cb};
        for (int ch = 0; ch < 3; ++ch) ASSERT_NEAR(g3[ch], want[ch], 2e-5) << label << " channel " << ch;
    });
}

// ---------------------------------------------------------------------------
// Renders of a plane: the field f = g . p (voxel p, world = voxel), whose
// gradient g is the same at every voxel (central differences are exact for a
// linear field, and g's components are exact in the packed gradient format:
// 32, -24, -128 times 2^-10). Orthographic view along +z, so v = (0, 0, -1) at
// every pixel, and every pixel shows the same colour.

constexpr int kN = 16;
const Vec3 kGradient{0.03125, -0.0234375, -0.125};
const Vec3 kView{0, 0, -1};
const Vec3 kForward{0, 0, 1};
const Vec3 kColour{0.75, 0.5, 0.25};  // exact in the half-precision table

enum class March { Isosurface, FrontToBack, BackToFront };
const char* marchName(March m) {
    return m == March::Isosurface ? "isosurface" : m == March::FrontToBack ? "front_to_back" : "back_to_front";
}

void PrintTo(March m, std::ostream* os) { *os << marchName(m); }

using RenderParam = std::tuple<std::string, March>;

class ShadingRenderTest : public ::testing::TestWithParam<RenderParam> {
protected:
    void SetUp() override {
        backend_ = std::get<0>(GetParam()) == "opencl" ? test::openclBackend() : test::referenceBackend();
        backend_->setLattice(test::syntheticLattice({kN, kN, kN}, [](int x, int y, int z) {
            return float(kGradient[0] * x + kGradient[1] * y + kGradient[2] * z);
        }));
    }
    Scene scene(ShadingModel model) const {
        Scene s = test::syntheticScene({kN, kN, kN}, 0.3);
        s.transfer.domain = {-4, 2};  // the field's range is [-3.2, 0.5]
        s.transfer.points = {{-4, {kColour[0], kColour[1], kColour[2], 0.3}}, {2, {kColour[0], kColour[1], kColour[2], 0.3}}};
        s.shading = shadingOf(model);
        switch (std::get<1>(GetParam())) {
            case March::Isosurface:
                s.render.mode = RenderMode::Isosurface;
                // the plane through the box centre: every pixel's ray meets it inside the box
                s.render.iso_value = dot3(kGradient, {7.5, 7.5, 7.5});
                break;
            case March::FrontToBack: s.render.order = CompositeOrder::FrontToBack; break;
            case March::BackToFront: s.render.order = CompositeOrder::BackToFront; break;
        }
        return s;
    }
    // The shaded colour of every pixel: the isosurface's rgb, or composite rgb / alpha
    // (every sample has the same colour, so premultiplied rgb = colour * alpha).
    // Returns the largest deviation from `want` and says where.
    double worstDeviation(const Scene& s, const Vec3& want, std::string* where) {
        Image img;
        backend_->render(makeRenderParams(s), bakeTransferFunction(s.transfer), periodPalette(s.transfer), img, {});
        double worst = 0;
        for (int i = 0; i < img.width * img.height; ++i) {
            const float a = img.rgba[4 * i + 3];
            const double min_alpha = std::get<1>(GetParam()) == March::Isosurface ? 1.0 : 0.99;
            if (!(a >= min_alpha)) {
                *where = "pixel " + std::to_string(i) + " alpha " + std::to_string(a);
                return INFINITY;
            }
            for (int c = 0; c < 3; ++c) {
                const double got = img.rgba[4 * i + c] / a, e = std::fabs(got - want[c]);
                if (!(e <= worst)) {
                    worst = std::isnan(e) ? INFINITY : e;
                    *where = "pixel " + std::to_string(i) + " channel " + std::to_string(c) + ": got " +
                             std::to_string(got) + " want " + std::to_string(want[c]);
                }
            }
        }
        return worst;
    }
    std::unique_ptr<RenderBackend> backend_;
};

// Render tolerance: 1e-4 per channel (float rounding and, on the device, the
// native_ rsqrt/exp2/log2 of the shading; 8-bit output resolves 4e-3).
constexpr double kRenderTolerance = 1e-4;

const Vec3 kNormal = normalFacing(kGradient, kView);  // world = voxel units here

// Truth: with no specular term, colour = rgb (ka + kd max(0, n.l)), for lights
// from straight on to grazing to behind the plane.
TEST_P(ShadingRenderTest, DiffuseIsKdTimesClampedNDotL) {
    const Vec3 axis = unit(cross3(kNormal, {1, 0, 0}));
    for (ShadingModel model : {ShadingModel::Phong, ShadingModel::BlinnPhong})
        for (double deg : {0.0, 30.0, 60.0, 85.0, 100.0, 150.0}) {
            Scene s = scene(model);
            s.shading.specular = 0;
            const Vec3 l = rotate(kNormal, axis, deg);  // n.l = cos(deg)
            s.shading.lights = {Light{l, {1, 1, 1}, 1.0}};
            const double ndl = std::max(0.0, dot3(kNormal, l));
            const Vec3 want = mul(kColour, s.shading.ambient + s.shading.diffuse * ndl);
            std::string where;
            EXPECT_LE(worstDeviation(s, want, &where), kRenderTolerance)
                << modelName(model) << ", light " << deg << " degrees from the normal " << str(kNormal)
                << ", n.l " << ndl << ": " << where;
        }
}

// Truth: a light behind the surface (n.l < 0; the normal faces the viewer)
// leaves ambient alone, rgb ka, with the specular term on.
TEST_P(ShadingRenderTest, LightBehindLeavesAmbientAlone) {
    for (ShadingModel model : {ShadingModel::Phong, ShadingModel::BlinnPhong})
        for (const Vec3& l : {mul(kNormal, -1), Vec3{0.2, 0.1, 1}, Vec3{-1, 0.3, 0.5}}) {
            Scene s = scene(model);
            s.shading.lights = {Light{l, {1, 1, 1}, 1.0}};
            ASSERT_LT(dot3(kNormal, unit(l)), 0) << "test set-up: the light must be behind";
            std::string where;
            EXPECT_LE(worstDeviation(s, mul(kColour, s.shading.ambient), &where), kRenderTolerance)
                << modelName(model) << ", light " << str(l) << " behind normal " << str(kNormal) << ": " << where;
        }
}

// Truth: the specular term is ks exactly where the half vector |l + v| meets
// the normal (equivalently the mirrored light r = 2(n.l)n - l meets v), so
// colour = rgb (ka + kd n.l) + ks there; a light turned by theta from there
// gets ks (n.h)^shininess (Blinn-Phong) or ks (r.v)^shininess (Phong), less.
TEST_P(ShadingRenderTest, SpecularPeaksWhereTheHalfVectorMeetsTheNormal) {
    const Vec3 peak = sub(mul(kNormal, 2 * dot3(kNormal, kView)), kView);  // v mirrored about n
    const Vec3 axis = unit(cross3(kNormal, peak));
    for (ShadingModel model : {ShadingModel::Phong, ShadingModel::BlinnPhong})
        for (double deg : {0.0, 8.0, 20.0}) {
            Scene s = scene(model);
            const Vec3 l = rotate(peak, axis, deg);
            s.shading.lights = {Light{l, {1, 1, 1}, 1.0}};
            const double ndl = dot3(kNormal, l);
            const double base = model == ShadingModel::BlinnPhong ? dot3(kNormal, unit(add(l, kView)))
                                                                  : dot3(sub(mul(kNormal, 2 * ndl), l), kView);
            const double spec = deg == 0 ? s.shading.specular : s.shading.specular * std::pow(base, s.shading.shininess);
            const Vec3 want = add(mul(kColour, s.shading.ambient + s.shading.diffuse * ndl), Vec3{spec, spec, spec});
            std::string where;
            EXPECT_LE(worstDeviation(s, want, &where), kRenderTolerance)
                << modelName(model) << ", light " << deg << " degrees from the mirror direction " << str(peak)
                << ", specular " << spec << ": " << where;
        }
}

// Truth: the headlight is a white light of intensity 1 along -forward (= v for
// this view): colour = rgb (ka + kd n.v) + ks s, s = (n.v)^shininess for
// Blinn-Phong (h = v), (2 (n.v)^2 - 1)^shininess for Phong (r.v).
TEST_P(ShadingRenderTest, HeadlightIsAWhiteLightFromTheCamera) {
    for (ShadingModel model : {ShadingModel::Phong, ShadingModel::BlinnPhong}) {
        Scene s = scene(model);
        s.shading.headlight = true;
        const double ndv = dot3(kNormal, kView);
        const double base = model == ShadingModel::BlinnPhong ? ndv : 2 * ndv * ndv - 1;
        const double spec = s.shading.specular * std::pow(base, s.shading.shininess);
        const Vec3 want = add(mul(kColour, s.shading.ambient + s.shading.diffuse * ndv), Vec3{spec, spec, spec});
        std::string where;
        EXPECT_LE(worstDeviation(s, want, &where), kRenderTolerance) << modelName(model) << ", n.v " << ndv << ": " << where;
    }
}

// Truth: two coloured lights add: colour = the formula with both, and = the
// sum of the one-light colours minus one ambient term (no channel clamps here).
TEST_P(ShadingRenderTest, TwoLightsAdd) {
    const Light a{{-0.4, 0.3, -1}, {1, 0.5, 0.25}, 0.8};
    const Light b{{0.5, -0.6, -0.7}, {0.25, 0.5, 1}, 0.6};
    for (ShadingModel model : {ShadingModel::Phong, ShadingModel::BlinnPhong}) {
        Scene s = scene(model);
        s.shading.lights = {a, b};
        const Vec3 both = expectedLit(s.shading, kColour, kNormal, kView, kForward);
        s.shading.lights = {a};
        const Vec3 only_a = expectedLit(s.shading, kColour, kNormal, kView, kForward);
        s.shading.lights = {b};
        const Vec3 only_b = expectedLit(s.shading, kColour, kNormal, kView, kForward);
        const Vec3 sum = sub(add(only_a, only_b), mul(kColour, s.shading.ambient));
        for (int c = 0; c < 3; ++c) {
            ASSERT_LT(both[c], 1.0) << "test set-up: no clamping";
            ASSERT_NEAR(both[c], sum[c], 1e-12) << "test set-up: the formula adds";
            ASSERT_GT(only_a[c] - s.shading.ambient * kColour[c], 0.01) << "test set-up: light a matters";
            ASSERT_GT(only_b[c] - s.shading.ambient * kColour[c], 0.01) << "test set-up: light b matters";
        }
        s.shading.lights = {a, b};
        std::string where;
        EXPECT_LE(worstDeviation(s, both, &where), kRenderTolerance)
            << modelName(model) << ", two lights, expected " << str(both) << ": " << where;
    }
}

INSTANTIATE_TEST_SUITE_P(Backends, ShadingRenderTest,
                         ::testing::Combine(::testing::Values("reference", "opencl"),
                                            ::testing::Values(March::Isosurface, March::FrontToBack,
                                                              March::BackToFront)),
                         [](const ::testing::TestParamInfo<RenderParam>& info) {
                             return std::get<0>(info.param) + "_" + marchName(std::get<1>(info.param));
                         });

}  // namespace
}  // namespace fracvol
