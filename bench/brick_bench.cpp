// Brick size B: ms per 512x512 frame of the 256^3 Julia lattice of the VTK
// comparison (bench/raycast_bench's scene, shading on, camera stepped by 10
// degrees per frame) for B = 8, 16, 32, 64, and the pool build time. One
// backend and one lattice for all B (configureBricks rebuilds the pool), so
// the sizes are measured side by side in one run.
#include <benchmark/benchmark.h>

#include <chrono>
#include <memory>

#include "bench/bench_scenes.h"
#include "host/render/frame_params.h"
#include "host/render/opencl_backend.h"

namespace fracvol {
namespace {

constexpr int kN = 256;

OpenClBackend& backend() {
    static std::unique_ptr<OpenClBackend> b = [] {
        auto p = std::make_unique<OpenClBackend>("", bench::extraBuildOptions());
        p->setLattice(bench::vtkJuliaLattice(kN));
        return p;
    }();
    return *b;
}

void BM_BrickSize(benchmark::State& state) {
    const int brick = int(state.range(0));
    OpenClBackend& be = backend();
    const auto t0 = std::chrono::steady_clock::now();
    be.configureBricks(brick);
    const double build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    Scene scene = bench::vtkComparisonScene(35, true, kN);
    const auto lut = bakeTransferFunction(scene.transfer);
    const auto palette = periodPalette(scene.transfer);
    Image img;
    be.render(makeRenderParams(scene), lut, palette, img, {});  // warm-up (kernel compile, first touch)
    std::uint64_t samples = 0, frames = 0, touched = 0, bricks = 0;
    for (auto _ : state) {
        const Scene s = bench::vtkComparisonScene(35 + 10.0 * double(frames % 10), true, kN);
        const auto stats = be.render(makeRenderParams(s), lut, palette, img, {});
        state.SetIterationTime(stats.seconds);
        samples += stats.samples;
        touched += stats.bricks_touched;
        bricks = stats.bricks;
        ++frames;
    }
    state.counters["samples_per_s"] = benchmark::Counter(double(samples), benchmark::Counter::kIsRate);
    state.counters["bricks"] = double(bricks);
    state.counters["pool_build_ms"] = 1e3 * build_s;
    state.counters["touched_per_frame"] = double(touched) / double(frames);
    state.SetLabel(be.deviceName() + ", B = " + std::to_string(brick));
}

BENCHMARK(BM_BrickSize)
    ->ArgNames({"B"})
    ->Arg(8)
    ->Arg(16)
    ->Arg(32)
    ->Arg(64)
    ->Arg(8)  // the sizes again: the machine is shared and noisy, so compare rounds
    ->Arg(16)
    ->Arg(32)
    ->Arg(64)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

}  // namespace
}  // namespace fracvol

BENCHMARK_MAIN();
