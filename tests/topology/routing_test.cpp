#include "topology/routing.h"

#include <gtest/gtest.h>

#include <stdexcept>

#include "topology/amp.h"
#include "topology/generators.h"
#include "topology/metrics.h"

namespace fracvol::topology {
namespace {

// Truth: BFS hop counts (HopMatrix). Every route must be a walk along links from source to
// destination of exactly that length, and its first hop the smallest-id neighbour one hop
// closer (the documented tie-break).
void expectShortestRoutes(const Graph& g, const char* name) {
    const RoutingTable table(g);
    const HopMatrix hops(g);
    const int n = g.nodeCount();
    for (int from = 0; from < n; ++from) {
        for (int to = 0; to < n; ++to) {
            const auto route = table.route(from, to);
            ASSERT_EQ(static_cast<int>(route.size()), hops.at(from, to) + 1)
                << name << " " << from << "->" << to;
            EXPECT_EQ(table.hops(from, to), hops.at(from, to));
            EXPECT_EQ(route.front(), from);
            EXPECT_EQ(route.back(), to);
            for (std::size_t i = 1; i < route.size(); ++i) {
                ASSERT_TRUE(g.hasEdge(route[i - 1], route[i]))
                    << name << " " << from << "->" << to << " hop " << i;
            }
            if (from != to) {
                int expected = -1;
                for (int v : g.neighbors(from)) {
                    if (hops.at(v, to) == hops.at(from, to) - 1) {
                        expected = v;
                        break;
                    }
                }
                EXPECT_EQ(table.nextHop(from, to), expected) << name << " " << from << "->" << to;
            } else {
                EXPECT_EQ(table.nextHop(from, to), from);
            }
        }
    }
}

TEST(Routing, EveryRouteIsShortestWithTheSmallestIdTieBreak) {
    expectShortestRoutes(searchAmp(23), "amp 23");
    expectShortestRoutes(generate(Kind::kHypercube, 16), "hypercube 16");
    expectShortestRoutes(generate(Kind::kTorus, 42), "torus 42");
    expectShortestRoutes(generate(Kind::kMesh, 63), "mesh 63");
    expectShortestRoutes(generate(Kind::kCcc, 24), "ccc 24");
    expectShortestRoutes(generate(Kind::kBinaryTree, 13), "binary-tree 13");
    expectShortestRoutes(generate(Kind::kRing, 8), "ring 8");
    expectShortestRoutes(generate(Kind::kChain, 1), "chain 1");
}

// Following next hops alone, with no route list, reaches every destination from every node in
// at most diameter steps (no loops).
TEST(Routing, NextHopsReachEveryNode) {
    const Graph g = generate(Kind::kTernaryTree, 42);
    const RoutingTable table(g);
    const int diameter = computeMetrics(g).diameter;
    for (int from = 0; from < g.nodeCount(); ++from) {
        for (int to = 0; to < g.nodeCount(); ++to) {
            int at = from;
            int steps = 0;
            while (at != to && steps <= diameter) {
                at = table.nextHop(at, to);
                ++steps;
            }
            EXPECT_EQ(at, to) << from << "->" << to;
        }
    }
}

TEST(Routing, RejectsDisconnectedGraphsAndStrangers) {
    Graph split(3);
    split.addEdge(0, 1);
    EXPECT_THROW(RoutingTable{split}, std::invalid_argument);
    const RoutingTable table(generate(Kind::kRing, 4));
    EXPECT_THROW(static_cast<void>(table.nextHop(0, 4)), std::out_of_range);
    EXPECT_THROW(static_cast<void>(table.route(-1, 2)), std::out_of_range);
    // Ring of 4, from 0 to 2: both 1 and 3 are a hop closer; the tie goes to 1.
    EXPECT_EQ(table.route(0, 2), (std::vector<int>{0, 1, 2}));
}

}  // namespace
}  // namespace fracvol::topology
