// Empty-space skipping: frame time with render.skip_empty off and on, on the
// default Julia scene, on a sparse volume (three small spheres in a 256^3
// box), on a dense one where nothing can be skipped (the overhead), and on
// the default scene in isosurface mode (cells that cannot hold the iso value).
// Manual time = the ray-casting kernel only; the occupancy derivation is
// reported as the skip_setup_ms counter.
#include <benchmark/benchmark.h>

#include "bench/bench_scenes.h"
#include "host/render/frame_params.h"
#include "host/render/opencl_backend.h"
#include "tests/test_support.h"

namespace fracvol {
namespace {

enum SceneKind { kDefault = 0, kSparse = 1, kDense = 2, kNearlyDense = 3, kIsosurface = 4 };

void BM_Skipping(benchmark::State& state) {
    const auto kind = SceneKind(state.range(0));
    const bool skip = state.range(1) != 0;
    const int macro_cell = int(state.range(2));
    const int n = 256;
    const int image = kind == kDense || kind == kNearlyDense ? 256 : 512;  // dense: every sample shaded, 4x the cost
    OpenClBackend backend("", bench::extraBuildOptions());
    Scene scene;
    if (kind == kDefault || kind == kIsosurface) {
        scene = defaultScene();
        scene.render.width = scene.render.height = image;
        if (kind == kIsosurface) scene.render.mode = RenderMode::Isosurface;
        backend.generateFractal(makeFractalParams(scene.fractal, scene.lattice));
    } else if (kind == kSparse) {
        scene = test::sparseSpheresScene(n, image);
        backend.setLattice(test::sparseSpheresLattice(n));
    } else if (kind == kDense) {
        scene = test::denseScene(n, image);
        backend.setLattice(test::denseLattice(n));
    } else {
        // one empty corner: the skipping lookups run everywhere (a volume with
        // no empty cell skips them, see anyEmptyCell), so this measures what
        // the traversal costs where almost nothing can be skipped
        scene = test::denseSceneWithEmptyCorner(n, image);
        backend.setLattice(test::denseLatticeWithEmptyCorner(n));
    }
    scene.render.skip_empty = skip;
    scene.render.macro_cell = macro_cell;
    const auto params = makeRenderParams(scene);
    const auto lut = bakeTransferFunction(scene.transfer);
    const auto palette = periodPalette(scene.transfer);
    Image img;
    backend.render(params, lut, palette, img, {});  // warm-up: kernel compile, macro grid
    std::uint64_t samples = 0, skipped = 0, frames = 0;
    double setup = 0;
    for (auto _ : state) {
        const auto stats = backend.render(params, lut, palette, img, {});
        state.SetIterationTime(stats.seconds);
        samples += stats.samples;
        skipped += stats.samples_skipped;
        setup += stats.skip_setup_seconds;
        ++frames;
    }
    state.counters["samples_per_s"] = benchmark::Counter(double(samples), benchmark::Counter::kIsRate);
    state.counters["samples_per_frame"] = double(samples) / double(frames);
    state.counters["skipped_per_frame"] = double(skipped) / double(frames);
    state.counters["skip_setup_ms"] = 1e3 * setup / double(frames);
    static const char* const names[] = {"default scene 512^2", "sparse spheres 256^3 512^2", "dense 256^3 256^2",
                                        "dense with an empty corner 256^3 256^2", "default scene as an isosurface 512^2"};
    state.SetLabel(std::string(names[kind]) + (skip ? ", skipping on" : ", skipping off") + ", " +
                   backend.deviceName());
}

BENCHMARK(BM_Skipping)
    ->ArgNames({"scene", "skip", "m"})
    ->Args({kDefault, 0, 8})
    ->Args({kDefault, 1, 4})
    ->Args({kDefault, 1, 8})
    ->Args({kDefault, 1, 16})
    ->Args({kSparse, 0, 8})
    ->Args({kSparse, 1, 4})
    ->Args({kSparse, 1, 8})
    ->Args({kSparse, 1, 16})
    ->Args({kDense, 0, 8})
    ->Args({kDense, 1, 8})
    ->Args({kNearlyDense, 0, 8})
    ->Args({kNearlyDense, 1, 4})
    ->Args({kNearlyDense, 1, 8})
    ->Args({kIsosurface, 0, 8})
    ->Args({kIsosurface, 1, 4})
    ->Args({kIsosurface, 1, 8})
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

}  // namespace
}  // namespace fracvol

BENCHMARK_MAIN();
