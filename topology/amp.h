#pragma once

#include <cstdint>

#include "topology/graph.h"

namespace fracvol::topology {

// The paper's processors have four links each.
inline constexpr int kAmpMaxDegree = 4;

// Moore-type lower bounds for any network of `nodes` processors with at most `maxDegree` links
// each: a processor has at most maxDegree * (maxDegree - 1)^(d - 1) others at distance d
// (4, 12, 36, 108, ... for degree 4), so filling the nearest shells first bounds both its
// eccentricity and its distance sum from below.
struct MooreBound {
    int diameter = 0;
    std::int64_t totalDistance = 0;  // over all ordered pairs, as Metrics::totalDistance
    double averageDistance = 0.0;    // totalDistance / N^2
};
MooreBound mooreBound(int nodes, int maxDegree = kAmpMaxDegree);

inline constexpr std::uint64_t kAmpSeed = 0x5EED'0F'AC'EDULL;

// The search is a late-acceptance hill climb over degree-preserving link swaps; every random
// choice comes from a generator seeded with `seed`, and the budget is counted in steps, not
// time, so the same options give the same graph on every machine and every run.
struct AmpSearchOptions {
    std::uint64_t seed = kAmpSeed;
    int restarts = 1;
    std::int64_t stepsPerRestart = 1;
    int history = 1;  // late-acceptance list length
};
AmpSearchOptions defaultAmpOptions(int nodes);

// A network of 1..kMaxAmpNodes processors with at most four links each that minimises the
// diameter first and the total distance second, as far as the search finds. N <= 5 gives the
// complete graph (optimal); N >= 5 gives a 4-regular graph. Throws std::invalid_argument for N
// out of range.
Graph searchAmp(int nodes, const AmpSearchOptions& options);
inline Graph searchAmp(int nodes) { return searchAmp(nodes, defaultAmpOptions(nodes)); }

}  // namespace fracvol::topology
