// The AMP search (topology/amp.cpp) at the seed's table sizes and at 64, the largest one-word
// search: seconds per network with the default options (what `fracvol topology --kind amp` and
// the tables run), swap steps per second, and the whole AMP row of the tables. The goal the unit
// tests used to time: N = 64 well under ten seconds. CPU only; Google Benchmark prints the CPU.
#include <benchmark/benchmark.h>

#include <array>
#include <string>

#include "topology/amp.h"
#include "topology/graph.h"
#include "topology/metrics.h"
#include "topology/paper_tables.h"

namespace fracvol::topology {
namespace {

void BM_SearchAmp(benchmark::State& state) {
    const int n = static_cast<int>(state.range(0));
    const AmpSearchOptions options = defaultAmpOptions(n);
    int diameter = 0;
    std::int64_t total = 0;
    for (auto _ : state) {
        const Graph g = searchAmp(n, options);
        benchmark::DoNotOptimize(g.edgeCount());
        state.PauseTiming();
        const Metrics m = computeMetrics(g);
        diameter = m.diameter;
        total = m.totalDistance;
        state.ResumeTiming();
    }
    const auto iterations = static_cast<double>(state.iterations());
    state.SetItemsProcessed(state.iterations());  // networks per second
    state.counters["steps_per_s"] = benchmark::Counter(
        iterations * options.restarts * static_cast<double>(options.stepsPerRestart), benchmark::Counter::kIsRate);
    state.counters["diameter"] = diameter;
    state.counters["total_distance"] = static_cast<double>(total);
    state.SetLabel("N = " + std::to_string(n) + ", " + std::to_string(options.restarts) + " x " +
                   std::to_string(options.stepsPerRestart) + " steps");
}

BENCHMARK(BM_SearchAmp)
    ->ArgName("N")
    ->Arg(8)
    ->Arg(13)
    ->Arg(16)
    ->Arg(23)
    ->Arg(32)
    ->Arg(42)
    ->Arg(53)
    ->Arg(63)
    ->Arg(64)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// The eight networks of the tables' AMP row, one after another (computePaperTables' cost).
void BM_AmpTableRow(benchmark::State& state) {
    for (auto _ : state) {
        for (int n : kPaperSizes) benchmark::DoNotOptimize(searchAmp(n).edgeCount());
    }
    state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(kPaperSizes.size()));
    state.SetLabel("N = 8, 13, 16, 23, 32, 42, 53, 63");
}

BENCHMARK(BM_AmpTableRow)->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace fracvol::topology

BENCHMARK_MAIN();
