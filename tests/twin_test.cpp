// The OpenCL kernels against the C++ twin on small scenes of every mode.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "host/common/error.h"
#include "host/render/frame_params.h"
#include "host/render/opencl_backend.h"
#include "tests/test_support.h"

namespace fracvol {
namespace {

struct TwinCase {
    std::string name;
    std::function<void(Scene&)> edit;
};

// gtest prints a failing case by its name, not as the bytes of the struct
void PrintTo(const TwinCase& c, std::ostream* os) { *os << c.name; }

class TwinTest : public ::testing::TestWithParam<TwinCase> {};

// Tolerance: mean |delta| <= 1e-5 over all channels and >= 99.5% of pixels
// within 1e-4 in every channel (float rounding differs between PoCL's LLVM
// and g++ in exp/pow/log; fractal boundaries amplify it in a few voxels).
TEST_P(TwinTest, KernelMatchesTwin) {
    Scene s = test::smallDefaultScene(64, 64);
    GetParam().edit(s);
    auto cl = test::openclBackend();
    auto ref = test::referenceBackend();
    const auto fp = makeFractalParams(s.fractal, s.lattice);
    // both render the same lattice (the twin's), so the test isolates ray casting
    ref->generateFractal(fp);
    cl->setLattice(ref->readLattice());
    const auto rp = makeRenderParams(s);
    const auto lut = bakeTransferFunction(s.transfer);
    const auto pal = periodPalette(s.transfer);
    Image a, b;
    const auto sa = cl->render(rp, lut, pal, a, {});
    const auto sb = ref->render(rp, lut, pal, b, {});
    const auto d = test::compareImages(a, b, 1e-4);
    const bool ok = d.mean_abs <= 1e-5 && d.fraction_within >= 0.995;
    EXPECT_TRUE(ok) << GetParam().name << ": mean " << d.mean_abs << " max " << d.max_abs << " within "
                    << d.fraction_within << "; "
                    << (ok ? "" : test::writeFailureImages("twin_" + GetParam().name, a, b));
    EXPECT_NEAR(double(sa.samples), double(sb.samples), 1e-3 * sb.samples);
    double alpha = 0;
    for (std::size_t i = 3; i < b.rgba.size(); i += 4) alpha += b.rgba[i];
    EXPECT_GT(alpha, 10.0) << "the scene must show something";
}

// Frames of several tiles (the OpenCL backend renders 128-pixel tiles, the
// twin 32-pixel ones), of sizes that are multiples of neither the tile nor the
// 4x4 packet: the kernel's tile offsets and the partial packets at every tile's
// edge, for each march (packets, back-to-front, MIP, isosurface). Same
// tolerance as KernelMatchesTwin, and also per 128-pixel block (mean |delta|
// <= 1e-5), so one tile rendered at another's offset fails where the rest agrees.
class MultiTileTest : public ::testing::TestWithParam<TwinCase> {};

TEST_P(MultiTileTest, KernelMatchesTwinOnFramesOfSeveralTiles) {
    Scene s = test::smallDefaultScene(64, 64);
    s.render.width = 301;
    s.render.height = 197;
    GetParam().edit(s);
    auto cl = test::openclBackend();
    auto ref = test::referenceBackend();
    ref->generateFractal(makeFractalParams(s.fractal, s.lattice));
    cl->setLattice(ref->readLattice());
    const auto rp = makeRenderParams(s);
    const auto lut = bakeTransferFunction(s.transfer);
    const auto pal = periodPalette(s.transfer);
    Image a, b;
    int tiles_done = 0;
    double last_fraction = 0;
    cl->render(rp, lut, pal, a, [&](double f) {
        ++tiles_done;
        last_fraction = f;
    });
    ref->render(rp, lut, pal, b, {});
    EXPECT_GE(tiles_done, 4) << "the frame must span several tiles in x and y";
    EXPECT_EQ(last_fraction, 1.0);
    const std::string& name = GetParam().name;
    const auto d = test::compareImages(a, b, 1e-4);
    const bool ok = d.mean_abs <= 1e-5 && d.fraction_within >= 0.995;
    EXPECT_TRUE(ok) << name << " 301x197: mean " << d.mean_abs << " max " << d.max_abs << " within "
                    << d.fraction_within << "; " << (ok ? "" : test::writeFailureImages("multitile_" + name, a, b));
    const int block = 128;
    for (int by = 0; by < a.height; by += block)
        for (int bx = 0; bx < a.width; bx += block) {
            double sum = 0;
            int n = 0;
            for (int y = by; y < std::min(by + block, a.height); ++y)
                for (int x = bx; x < std::min(bx + block, a.width); ++x)
                    for (int c = 0; c < 4; ++c, ++n) {
                        const std::size_t i = 4 * (std::size_t(y) * a.width + x) + c;
                        sum += std::fabs(double(a.rgba[i]) - b.rgba[i]);
                    }
            EXPECT_LE(sum / n, 1e-5) << name << ": the block at (" << bx << ", " << by << ")";
        }
    double alpha = 0;
    for (std::size_t i = 3; i < b.rgba.size(); i += 4) alpha += b.rgba[i];
    EXPECT_GT(alpha, 0.05 * a.width * a.height) << name << ": the scene must cover the frame";
}

INSTANTIATE_TEST_SUITE_P(Marches, MultiTileTest,
                         ::testing::Values(TwinCase{"packets", [](Scene&) {}},
                                           TwinCase{"phong_backtofront_orthographic",
                                                    [](Scene& s) {
                                                        s.shading.model = ShadingModel::Phong;
                                                        s.render.order = CompositeOrder::BackToFront;
                                                        s.camera.projection = Projection::Orthographic;
                                                    }},
                                           TwinCase{"mip", [](Scene& s) { s.render.mode = RenderMode::Mip; }},
                                           TwinCase{"isosurface",
                                                    [](Scene& s) {
                                                        s.render.mode = RenderMode::Isosurface;
                                                        s.render.iso_value = 0.9;
                                                    }}),
                         [](const auto& info) { return info.param.name; });

// Says so where the default build of this device takes the portable path
// too, so that an A/B test of the two is known to compare a build with itself
// (the ISA matrix of tools/test.sh runs the fast paths that exist).
void noteWhenNoFastPath(const std::string& default_path, const char* test) {
    if (default_path != "portable") return;
    std::printf("note: %s: this device's default kernel path is portable too, so the comparison is of a build "
                "with itself here\n", test);
    ::testing::Test::RecordProperty("compares_build_with_itself", "true");
}

// The portable path (-DFV_PORTABLE: element-wise gathers, the or-tree lane
// test) that OpenCL devices without AVX2 or AVX-512 run: the same tolerance
// on the default scene and on Phong with partial blocks.
TEST(PortableGathersTest, KernelMatchesTwin) {
    OpenClBackend cl("", "-DFV_PORTABLE"), fast("");
    ASSERT_EQ(cl.kernelPath(), "portable");
    noteWhenNoFastPath(fast.kernelPath(), "PortableGathersTest");
    for (bool phong : {false, true}) {
        Scene s = test::smallDefaultScene(64, 64);
        if (phong) {
            s.render.width = 45;
            s.render.height = 38;
            s.shading.model = ShadingModel::Phong;
        }
        auto ref = test::referenceBackend();
        ref->generateFractal(makeFractalParams(s.fractal, s.lattice));
        cl.setLattice(ref->readLattice());
        const auto rp = makeRenderParams(s);
        const auto lut = bakeTransferFunction(s.transfer);
        const auto pal = periodPalette(s.transfer);
        Image a, b;
        cl.render(rp, lut, pal, a, {});
        ref->render(rp, lut, pal, b, {});
        const auto d = test::compareImages(a, b, 1e-4);
        EXPECT_TRUE(d.mean_abs <= 1e-5 && d.fraction_within >= 0.995)
            << (phong ? "phong" : "default") << ": mean " << d.mean_abs << " within " << d.fraction_within;
    }
}

// The lattice kernel's escape loop with the portable lane test (fv_any) gives
// the same lattice, bit for bit, as the default build (which takes the mask
// register on AVX-512 and vmovmskps on AVX2).
TEST(PortableLaneTestTest, LatticeMatchesDefaultBuild) {
    const Scene s = test::smallDefaultScene(40, 8);
    OpenClBackend portable("", "-DFV_PORTABLE"), plain("", "");
    ASSERT_EQ(portable.kernelPath(), "portable");
    noteWhenNoFastPath(plain.kernelPath(), "PortableLaneTestTest");
    portable.generateFractal(makeFractalParams(s.fractal, s.lattice));
    plain.generateFractal(makeFractalParams(s.fractal, s.lattice));
    const HostLattice a = portable.readLattice(), b = plain.readLattice();
    EXPECT_EQ(a.values, b.values);
    EXPECT_EQ(a.periods, b.periods);
    EXPECT_GT(std::count_if(b.periods.begin(), b.periods.end(), [](std::uint8_t p) { return p > 0; }), 0)
        << "the lattice must hold interior points";
}

// Each frame runs on a ray caster built for its own march (FV_MARCH): one
// built for another (here -DFV_MARCH=3, MIP, given last, for a front-to-back
// frame) renders nothing and says so instead of returning a blank image.
TEST(MarchProgramTest, AProgramOfAnotherMarchIsRefused) {
    const Scene s = test::smallDefaultScene(24, 16);
    OpenClBackend cl("", "-DFV_MARCH=3");
    cl.generateFractal(makeFractalParams(s.fractal, s.lattice));
    Image img;
    try {
        cl.render(makeRenderParams(s), bakeTransferFunction(s.transfer), periodPalette(s.transfer), img, {});
        FAIL() << "a front-to-back frame rendered on a MIP-only ray caster";
    } catch (const RuntimeError& e) {
        EXPECT_NE(std::string(e.what()).find("another march"), std::string::npos) << e.what();
    }
}

INSTANTIATE_TEST_SUITE_P(Scenes, TwinTest,
                         ::testing::Values(TwinCase{"default", [](Scene&) {}},
                                           TwinCase{"phong_backtofront",
                                                    [](Scene& s) {
                                                        s.shading.model = ShadingModel::Phong;
                                                        s.render.order = CompositeOrder::BackToFront;
                                                    }},
                                           TwinCase{"orthographic_jitter",
                                                    [](Scene& s) {
                                                        s.camera.projection = Projection::Orthographic;
                                                        s.render.jitter = true;
                                                    }},
                                           TwinCase{"mip", [](Scene& s) { s.render.mode = RenderMode::Mip; }},
                                           TwinCase{"isosurface",
                                                    [](Scene& s) {
                                                        s.render.mode = RenderMode::Isosurface;
                                                        s.render.iso_value = 0.9;
                                                    }},
                                           TwinCase{"mandelbrot",
                                                    [](Scene& s) {
                                                        s.fractal.formula = Formula::Mandelbrot;
                                                        s.lattice.box_min = {-2.0, -1.3, -1.3};
                                                        s.lattice.box_max = {0.6, 1.3, 1.3};
                                                        s.camera.target = {-0.7, 0, 0};
                                                    }},
                                           // partial pixel blocks at the right and bottom edges, a Phong light loop
                                           TwinCase{"odd_size_two_lights",
                                                    [](Scene& s) {
                                                        s.render.width = 45;
                                                        s.render.height = 38;
                                                        s.shading.model = ShadingModel::Phong;
                                                        s.shading.lights = {
                                                            Light{{0.3, -0.5, 0.8}, {1.0, 0.9, 0.8}, 0.8},
                                                            Light{{-0.6, 0.2, 0.4}, {0.5, 0.6, 1.0}, 0.5}};
                                                    }}),
                         [](const auto& info) { return info.param.name; });

}  // namespace
}  // namespace fracvol
