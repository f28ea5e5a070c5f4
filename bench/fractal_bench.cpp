// Field generation: useful quaternion iterations per second (iterations each
// voxel needs before it escapes, or max_iterations, summed, over kernel time).
#include <benchmark/benchmark.h>

#include "bench/bench_scenes.h"
#include "host/reference/reference_backend.h"
#include "host/render/frame_params.h"
#include "host/render/opencl_backend.h"

namespace fracvol {
namespace {

void runLattice(benchmark::State& state, RenderBackend& backend, const Scene& scene) {
    const auto params = makeFractalParams(scene.fractal, scene.lattice);
    backend.generateFractal(params);  // warm-up: PoCL compiles the kernel at first launch
    std::uint64_t iterations = 0;
    for (auto _ : state) {
        const auto stats = backend.generateFractal(params);
        state.SetIterationTime(stats.seconds);
        iterations += stats.iterations;
    }
    state.counters["iterations_per_s"] = benchmark::Counter(double(iterations), benchmark::Counter::kIsRate);
    state.counters["voxels"] = double(std::uint64_t(params.dims_x) * params.dims_y * params.dims_z);
    state.SetLabel(backend.deviceName());
}

void BM_FractalLattice_BenchC(benchmark::State& state) {
    OpenClBackend b("", bench::extraBuildOptions());
    runLattice(state, b, bench::juliaBenchScene(int(state.range(0))));
}
void BM_FractalLattice_DefaultC(benchmark::State& state) {
    OpenClBackend b("", bench::extraBuildOptions());
    Scene s = defaultScene();
    s.lattice.dims = {int(state.range(0)), int(state.range(0)), int(state.range(0))};
    runLattice(state, b, s);
}
// The twin, for scale: the same math one voxel at a time on host threads.
void BM_FractalLattice_Reference_BenchC(benchmark::State& state) {
    ReferenceBackend b;
    runLattice(state, b, bench::juliaBenchScene(int(state.range(0))));
}

BENCHMARK(BM_FractalLattice_BenchC)->Arg(256)->UseManualTime()->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_FractalLattice_DefaultC)->Arg(256)->UseManualTime()->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_FractalLattice_Reference_BenchC)->Arg(128)->UseManualTime()->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace fracvol

BENCHMARK_MAIN();
