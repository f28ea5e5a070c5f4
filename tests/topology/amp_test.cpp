#include "topology/amp.h"

#include <gtest/gtest.h>

#include <map>
#include <stdexcept>

#include "topology/generators.h"
#include "topology/metrics.h"
#include "topology/paper_tables.h"

namespace fracvol::topology {
namespace {

const Graph& ampFor(int n) {
    static std::map<int, Graph> cache;
    auto it = cache.find(n);
    if (it == cache.end()) it = cache.emplace(n, searchAmp(n)).first;
    return it->second;
}

TEST(MooreBound, ShellsOfFourTwelveThirtySix) {
    // N = 53 = 1 + 4 + 12 + 36 fills three shells exactly: 4*1 + 12*2 + 36*3 = 136 per node.
    const MooreBound b53 = mooreBound(53);
    EXPECT_EQ(b53.diameter, 3);
    EXPECT_EQ(b53.totalDistance, 136 * 53);
    EXPECT_NEAR(b53.averageDistance, 136.0 / 53, 1e-12);
    EXPECT_EQ(mooreBound(17).diameter, 2);
    EXPECT_EQ(mooreBound(18).diameter, 3);
    EXPECT_EQ(mooreBound(5).diameter, 1);
    EXPECT_EQ(mooreBound(1).diameter, 0);
    EXPECT_EQ(mooreBound(1).totalDistance, 0);
    EXPECT_THROW(mooreBound(0), std::invalid_argument);
}

// Truth: the seed's AMP rows. The search must match or beat each diameter and beat each printed
// average, while never passing below the Moore-type bound (a bug in the metric would).
TEST(Amp, BeatsTheSeedAtEveryTableSize) {
    const auto& row = kPaperTables[0];
    ASSERT_EQ(row.kind, Kind::kAmp);
    for (std::size_t c = 0; c < kPaperSizes.size(); ++c) {
        const int n = kPaperSizes[c];
        const Graph& g = ampFor(n);
        const Metrics m = computeMetrics(g);
        const MooreBound bound = mooreBound(n);
        EXPECT_LE(m.diameter, row.diameter[c]) << "N=" << n;
        EXPECT_LT(m.averageDistance, row.average[c]) << "N=" << n;
        EXPECT_GE(m.diameter, bound.diameter) << "N=" << n;
        EXPECT_GE(m.totalDistance, bound.totalDistance) << "N=" << n;
        EXPECT_LE(g.maxDegree(), kAmpMaxDegree) << "N=" << n;
        EXPECT_TRUE(isConnected(g)) << "N=" << n;
        EXPECT_EQ(g.edgeCount(), 2 * n) << "N=" << n << ": a 4-regular graph has 2N links";
    }
}

// Results measured when the search was tuned; a change to the search that loses quality shows
// here first. (23 and 32 reach the Moore bound.)
TEST(Amp, KnownTotals) {
    EXPECT_EQ(computeMetrics(ampFor(8)).totalDistance, 80);
    EXPECT_EQ(computeMetrics(ampFor(13)).totalDistance, 260);
    EXPECT_EQ(computeMetrics(ampFor(23)).totalDistance, mooreBound(23).totalDistance);
    EXPECT_EQ(computeMetrics(ampFor(32)).totalDistance, mooreBound(32).totalDistance);
}

TEST(Amp, SmallSizesAreCompleteAndAllSizesValid) {
    for (int n = 1; n <= 5; ++n) {
        const Graph g = searchAmp(n);
        EXPECT_EQ(g.edgeCount(), n * (n - 1) / 2) << "N=" << n;
    }
    for (int n = 2; n <= 24; ++n) {
        const Graph g = searchAmp(n);
        const Metrics m = computeMetrics(g);
        EXPECT_LE(g.maxDegree(), 4) << "N=" << n;
        EXPECT_GE(m.totalDistance, mooreBound(n).totalDistance) << "N=" << n;
        EXPECT_GE(m.diameter, mooreBound(n).diameter) << "N=" << n;
    }
}

// Within one process; tests/topology_cli_test.cpp compares the graphs of separate processes, and
// bench/amp_bench.cpp keeps the search's speed in view (no wall-clock limit in a unit test).
TEST(Amp, SameGraphOnEveryRun) {
    for (int n : {8, 16, 23, 42}) {
        EXPECT_EQ(searchAmp(n), ampFor(n)) << "N=" << n;
        EXPECT_EQ(generate(Kind::kAmp, n), ampFor(n)) << "N=" << n;
    }
    AmpSearchOptions other = defaultAmpOptions(16);
    other.seed = 1;
    EXPECT_LE(computeMetrics(searchAmp(16, other)).diameter, 3);
}

TEST(Amp, RejectsBadInput) {
    EXPECT_THROW(searchAmp(0), std::invalid_argument);
    EXPECT_THROW(searchAmp(kMaxAmpNodes + 1), std::invalid_argument);
    AmpSearchOptions bad = defaultAmpOptions(10);
    bad.restarts = 0;
    EXPECT_THROW(searchAmp(10, bad), std::invalid_argument);
}

}  // namespace
}  // namespace fracvol::topology
