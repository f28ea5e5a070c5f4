// Two kernel builds of the ray caster side by side: `raycast_ab OPTIONS_A
// OPTIONS_B [FRAMES [SCENE]]` renders the VTK comparison frame (raycast_bench's
// shaded 512^2 / 256^3 case; SCENE "default": the default scene at 512^2, as
// skipping_bench; "default-full": at its own size, 768^2) alternately with OpenCL build options A and B
// (e.g. "" and "-DFV_PREFETCH_VOXELS=0.0f"), one frame each in turn, and
// prints the median and minimum kernel time of each and their ratio. With
// SCENE "default" each build also renders a frame with skipping off in each
// turn, so each build's skipping speed-up (off / on) comes from the same
// minutes. An OPTIONS string that starts with "m=N " renders that build with
// render.macro_cell N (e.g. "m=4 -DFOO"): the rest goes to the compiler.
//
// Why not two benchmark runs: the shared machine drifts by up to 35 %
// between phases lasting minutes, so only frames interleaved within seconds
// compare fairly.
#include <algorithm>
#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench/bench_scenes.h"
#include "host/render/frame_params.h"
#include "host/render/macro_grid.h"
#include "host/render/opencl_backend.h"

namespace fracvol {
namespace {

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

// One build: the argument as given, its macro cell (0: the scene's) and its
// OpenCL build options.
struct Build {
    std::string spec;
    int macro_cell = 0;
    std::string options;
};

// "m=N rest": macro cell N and the build options "rest"; throws on a bad N.
Build parseBuild(const std::string& spec) {
    if (spec.rfind("m=", 0) != 0) return {spec, 0, spec};
    const auto space = spec.find(' ');
    const std::string digits = spec.substr(2, space == std::string::npos ? std::string::npos : space - 2);
    int m = 0;
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), m);
    if (ec != std::errc() || end != digits.data() + digits.size())
        throw std::runtime_error("bad macro cell in '" + spec + "'");
    macroShift(m);  // a power of two in [2, 64], else InputError
    return {spec, m, space == std::string::npos ? "" : spec.substr(space + 1)};
}

int run(const Build& a, const Build& b, int frames, bool default_scene, bool full_size) {
    OpenClBackend backend_a("", a.options), backend_b("", b.options);
    Scene scene;
    if (default_scene) {
        scene = defaultScene();
        if (!full_size) scene.render.width = scene.render.height = 512;
        const auto fractal = makeFractalParams(scene.fractal, scene.lattice);
        backend_a.generateFractal(fractal);
        backend_b.generateFractal(fractal);
    } else {
        const HostLattice lattice = bench::vtkJuliaLattice(256);
        backend_a.setLattice(lattice);
        backend_b.setLattice(lattice);
        scene = bench::vtkComparisonScene(35, true, 256);
    }
    auto params_a = makeRenderParams(scene), params_b = params_a;
    if (a.macro_cell) params_a.macro_shift = macroShift(a.macro_cell);
    if (b.macro_cell) params_b.macro_shift = macroShift(b.macro_cell);
    const auto lut = bakeTransferFunction(scene.transfer);
    const auto palette = periodPalette(scene.transfer);
    auto params_off = params_a;
    params_off.skip_empty = 0;
    Image img;
    // warm-up (kernel compile, macro grid), whose counters are printed
    const FrameStats sa = backend_a.render(params_a, lut, palette, img, {});
    const FrameStats sb = backend_b.render(params_b, lut, palette, img, {});
    std::vector<double> ta, tb, ta_off, tb_off;
    for (int f = 0; f < frames; ++f) {
        ta.push_back(backend_a.render(params_a, lut, palette, img, {}).seconds * 1e3);
        tb.push_back(backend_b.render(params_b, lut, palette, img, {}).seconds * 1e3);
        if (default_scene) {
            ta_off.push_back(backend_a.render(params_off, lut, palette, img, {}).seconds * 1e3);
            tb_off.push_back(backend_b.render(params_off, lut, palette, img, {}).seconds * 1e3);
        }
    }
    const double ma = median(ta), mb = median(tb);
    std::printf("A [%s]: median %.1f ms, min %.1f ms\n", a.spec.c_str(), ma, *std::min_element(ta.begin(), ta.end()));
    std::printf("B [%s]: median %.1f ms, min %.1f ms\n", b.spec.c_str(), mb, *std::min_element(tb.begin(), tb.end()));
    std::printf("B / A = %.3f (medians of %d interleaved frames each, %s)\n", mb / ma, frames,
                backend_a.deviceName().c_str());
    std::printf("samples taken / skipped / cell lookups: A %.2f M / %.2f M / %.2f M, B %.2f M / %.2f M / %.2f M\n",
                sa.samples * 1e-6, sa.samples_skipped * 1e-6, sa.cells_visited * 1e-6, sb.samples * 1e-6,
                sb.samples_skipped * 1e-6, sb.cells_visited * 1e-6);
    if (!ta_off.empty()) {
        const double ma_off = median(ta_off), mb_off = median(tb_off);
        std::printf("skipping off: A %.1f ms, B %.1f ms; skipping speed-up (off / on): A %.3f, B %.3f\n", ma_off,
                    mb_off, ma_off / ma, mb_off / mb);
    }
    return 0;
}

}  // namespace
}  // namespace fracvol

int main(int argc, char** argv) {
    if (argc < 3 || argc > 5) {
        std::fprintf(stderr, "usage: raycast_ab [m=N ]OPTIONS_A [m=N ]OPTIONS_B [FRAMES=20 [vtk|default|default-full]]\n");
        return 2;
    }
    int frames = 20;
    if (argc >= 4) {
        const std::string f = argv[3];
        const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), frames);
        if (ec != std::errc() || end != f.data() + f.size()) frames = 0;  // refused below
    }
    const std::string scene = argc == 5 ? argv[4] : "vtk";
    if (scene != "vtk" && scene != "default" && scene != "default-full") {
        std::fprintf(stderr, "raycast_ab: SCENE must be vtk, default or default-full, got '%s'\n", scene.c_str());
        return 2;
    }
    if (frames < 1 || frames > 10000) {
        std::fprintf(stderr, "raycast_ab: FRAMES must be 1..10000, got '%s'\n", argv[3]);
        return 2;
    }
    fracvol::Build builds[2];
    for (int i = 0; i < 2; ++i) {
        try {
            builds[i] = fracvol::parseBuild(argv[1 + i]);
        } catch (const std::exception& e) {
            std::fprintf(stderr, "raycast_ab: options '%s': %s\n", argv[1 + i], e.what());
            return 2;
        }
    }
    try {
        return fracvol::run(builds[0], builds[1], frames, scene != "vtk", scene == "default-full");
    } catch (const std::exception& e) {
        std::fprintf(stderr, "raycast_ab: %s\n", e.what());
        return 1;
    }
}
