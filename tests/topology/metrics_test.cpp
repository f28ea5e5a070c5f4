#include "topology/metrics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <stdexcept>

#include "topology/generators.h"

namespace fracvol::topology {
namespace {

// Truths: closed forms over ordered pairs including self-pairs, divided by N^2.
TEST(Metrics, ClosedFormsForRingChainAndCube) {
    for (int n : {1, 2, 3, 8, 13, 64, 65}) {
        const Metrics ring = computeMetrics(generate(Kind::kRing, n));
        // Ring: N/4 for even N, (N^2 - 1) / (4N) for odd N; diameter floor(N/2).
        const double ringAverage = n % 2 == 0 ? n / 4.0 : (n * n - 1.0) / (4.0 * n);
        EXPECT_NEAR(ring.averageDistance, ringAverage, 1e-12) << "ring " << n;
        EXPECT_EQ(ring.diameter, n / 2) << "ring " << n;
        const Metrics chain = computeMetrics(generate(Kind::kChain, n));
        EXPECT_NEAR(chain.averageDistance, (n * n - 1.0) / (3.0 * n), 1e-12) << "chain " << n;
        EXPECT_EQ(chain.diameter, n - 1) << "chain " << n;
    }
    for (int d = 0; d <= 8; ++d) {
        const Metrics cube = computeMetrics(makeHypercube(d));
        EXPECT_EQ(cube.diameter, d);
        EXPECT_NEAR(cube.averageDistance, d / 2.0, 1e-12) << "dimension " << d;
    }
}

TEST(Metrics, EccentricityAndDegreeHistogram) {
    // Chain of 5: eccentricities 4 3 2 3 4; degrees 1 (two nodes) and 2 (three).
    const Metrics m = computeMetrics(generate(Kind::kChain, 5));
    EXPECT_EQ(m.eccentricity, (std::vector<int>{4, 3, 2, 3, 4}));
    EXPECT_EQ(m.degreeHistogram, (std::vector<int>{0, 2, 3}));
    EXPECT_EQ(m.totalDistance, 2 * (4 + 3 + 2 + 1 + 3 + 2 + 1 + 2 + 1 + 1));
    EXPECT_EQ(m.links, 4);
    const Metrics mesh = computeMetrics(makeMesh(3, 3));
    EXPECT_EQ(*std::min_element(mesh.eccentricity.begin(), mesh.eccentricity.end()), 2);
    EXPECT_EQ(mesh.degreeHistogram, (std::vector<int>{0, 0, 4, 4, 1}));
}

TEST(Metrics, SingleNodeAndDisconnected) {
    const Metrics one = computeMetrics(Graph(1));
    EXPECT_EQ(one.diameter, 0);
    EXPECT_EQ(one.averageDistance, 0.0);
    Graph split(4);
    split.addEdge(0, 1);
    split.addEdge(2, 3);
    EXPECT_FALSE(isConnected(split));
    EXPECT_THROW(computeMetrics(split), std::invalid_argument);
    EXPECT_EQ(hopsFrom(split, 0), (std::vector<int>{0, 1, kUnreachable, kUnreachable}));
    const HopMatrix hops(generate(Kind::kRing, 6));
    EXPECT_EQ(hops.at(0, 3), 3);
    EXPECT_EQ(hops.at(5, 1), 2);
}

}  // namespace
}  // namespace fracvol::topology
