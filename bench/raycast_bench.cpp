// Ray casting: ms per 512x512 frame and samples/s for the 256^3 Julia lattice
// of the VTK comparison (the very data make_volume.py gives VTK; see
// bench/README.md), shading on and off, stepping the camera azimuth by 10
// degrees per frame like render_vtk.py.
#include <benchmark/benchmark.h>

#include "bench/bench_scenes.h"
#include "host/render/frame_params.h"
#include "host/render/opencl_backend.h"

namespace fracvol {
namespace {

void BM_Raycast(benchmark::State& state) {
    const bool shade = state.range(0) != 0;
    const int n = int(state.range(1));
    OpenClBackend backend("", bench::extraBuildOptions());
    Scene scene = bench::vtkComparisonScene(35, shade, n);
    backend.setLattice(bench::vtkJuliaLattice(n));
    const auto lut = bakeTransferFunction(scene.transfer);
    const auto palette = periodPalette(scene.transfer);
    Image img;
    backend.render(makeRenderParams(scene), lut, palette, img, {});  // warm-up (kernel compile)
    std::uint64_t samples = 0, frames = 0;
    for (auto _ : state) {
        const Scene s = bench::vtkComparisonScene(35 + 10.0 * double(frames % 10), shade, n);
        const auto stats = backend.render(makeRenderParams(s), lut, palette, img, {});
        state.SetIterationTime(stats.seconds);
        samples += stats.samples;
        ++frames;
    }
    state.counters["samples_per_s"] = benchmark::Counter(double(samples), benchmark::Counter::kIsRate);
    state.counters["samples_per_frame"] = double(samples) / double(frames);
    state.SetLabel(backend.deviceName() + (shade ? ", shading on" : ", shading off"));
}

BENCHMARK(BM_Raycast)
    ->ArgNames({"shade", "n"})
    ->Args({1, 256})
    ->Args({0, 256})
    ->Args({1, 128})
    ->Args({1, 64})
    ->Args({0, 128})
    ->Args({0, 64})
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(10);

}  // namespace
}  // namespace fracvol

BENCHMARK_MAIN();
