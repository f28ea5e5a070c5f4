#pragma once
// The simulated cost of a node's work, from deterministic counts (the same
// whatever renders a tile or in which order), so that a schedule in simulated
// time, and every figure derived from it, is a pure function of the scene.
#include <cstdint>
#include <string>
#include <vector>

namespace fracvol::distrib {

struct WorkCounts {
    std::uint64_t rays = 0;
    std::uint64_t samples = 0;     // classified
    std::uint64_t skipped = 0;     // passed over in empty macro cells
    std::uint64_t cells = 0;       // macro-cell lookups
    std::uint64_t iterations = 0;  // quaternion iterations of bricks produced
};

// Seconds per counted unit of work, and per tile.
struct WorkCosts {
    double per_tile = 0;
    double per_ray = 0;
    double per_sample = 0;
    double per_skipped = 0;
    double per_cell = 0;
    double per_iteration = 0;
    std::string origin;  // where the figures come from, for the summary
};

// Measured on this project's machine (an AMD EPYC Zen 5-class CPU with AVX-512, 2 cores, PoCL 3.1)
// by `fracvol render --calibrate` on the default scene; bench/README.md has the run.
WorkCosts defaultWorkCosts();

double workSeconds(const WorkCosts& costs, const WorkCounts& counts, int tiles);

// Every cost times `factor`: nodes that compute `factor` times slower than a core of this machine
// (about 1000 for a T800 Transputer of the paper's time against a Zen 5 core: tens of MFLOPS
// against tens of GFLOPS, the order of magnitude only).
WorkCosts scaleWorkCosts(WorkCosts costs, double factor);

// Least-squares fit of per_tile, per_ray, per_sample, per_skipped and per_cell to measured tile
// times (seconds[i] for counts[i], one tile each), with coefficients kept >= 0; per_iteration
// from the production totals (iterations / seconds). Fewer tiles than coefficients fit what they can.
WorkCosts fitWorkCosts(const std::vector<WorkCounts>& tiles, const std::vector<double>& seconds,
                       std::uint64_t iterations, double production_seconds);

// "tile 12.0 us + ray 4.1 ns + sample 1.9 ns + skipped 0.3 ns + cell 2.2 ns; iteration 0.64 ns (ORIGIN)"
std::string describeWorkCosts(const WorkCosts& costs);

}  // namespace fracvol::distrib
