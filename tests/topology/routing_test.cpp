#include "topology/routing.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "topology/amp.h"
#include "topology/generators.h"

namespace fracvol::topology {
namespace {

// The oracle: all-pairs distances by Floyd-Warshall on an adjacency matrix made from the graph's
// edge list. It shares nothing with the BFS (hopsFrom) that fills the routing table, so a bug
// there cannot hide behind the same bug here. O(N^3): only for small graphs.
class Oracle {
public:
    static constexpr int kInf = 1 << 20;

    explicit Oracle(const Graph& g) : n_(g.nodeCount()) {
        const auto size = static_cast<std::size_t>(n_) * static_cast<std::size_t>(n_);
        adjacent_.assign(size, false);
        dist_.assign(size, kInf);
        for (int v = 0; v < n_; ++v) at(v, v) = 0;
        for (auto [a, b] : g.edges()) {
            adjacent_[index(a, b)] = adjacent_[index(b, a)] = true;
            at(a, b) = at(b, a) = 1;
        }
        for (int k = 0; k < n_; ++k) {
            for (int i = 0; i < n_; ++i) {
                for (int j = 0; j < n_; ++j) at(i, j) = std::min(at(i, j), at(i, k) + at(k, j));
            }
        }
    }

    int distance(int from, int to) const { return dist_[index(from, to)]; }
    bool adjacent(int a, int b) const { return adjacent_[index(a, b)]; }
    // The documented tie-break (routing.h): of the neighbours one hop closer to `to`, the one
    // with the smallest id. Scans ids in order rather than the graph's neighbour lists.
    int expectedNextHop(int from, int to) const {
        if (from == to) return from;
        for (int v = 0; v < n_; ++v) {
            if (adjacent(from, v) && distance(v, to) == distance(from, to) - 1) return v;
        }
        return -1;
    }

private:
    std::size_t index(int a, int b) const {
        return static_cast<std::size_t>(a) * static_cast<std::size_t>(n_) + static_cast<std::size_t>(b);
    }
    int& at(int a, int b) { return dist_[index(a, b)]; }

    int n_;
    std::vector<bool> adjacent_;
    std::vector<int> dist_;
};

std::string show(const std::vector<int>& route) {
    std::ostringstream out;
    for (std::size_t i = 0; i < route.size(); ++i) out << (i ? " " : "") << route[i];
    return out.str();
}

// Truth: the oracle's distances and tie-break. For every ordered pair: hops() equals the oracle
// distance; nextHop() is a neighbour exactly one hop closer, and the smallest-id such neighbour;
// route() starts and ends right, follows links, has distance + 1 entries and agrees with
// nextHop() at each step. Reports the first pair that breaks any of these.
::testing::AssertionResult routesMatchOracle(const Graph& g, const std::string& name) {
    const Oracle oracle(g);
    const RoutingTable table(g);
    const int n = g.nodeCount();
    if (table.nodeCount() != n) {
        return ::testing::AssertionFailure() << name << ": table has " << table.nodeCount() << " nodes, graph " << n;
    }
    for (int from = 0; from < n; ++from) {
        for (int to = 0; to < n; ++to) {
            const int d = oracle.distance(from, to);
            auto fail = [&] {
                return ::testing::AssertionFailure() << name << " (" << n << " nodes, " << g.edgeCount() << " links) "
                                                     << from << "->" << to << ", oracle distance " << d << ": ";
            };
            if (d >= Oracle::kInf) return fail() << "the oracle says disconnected";
            if (table.hops(from, to) != d) return fail() << "hops() = " << table.hops(from, to);
            const int next = table.nextHop(from, to);
            if (from == to) {
                if (next != from) return fail() << "nextHop() to itself = " << next;
            } else {
                if (next < 0 || next >= n || !oracle.adjacent(from, next)) {
                    return fail() << "nextHop() = " << next << " is not a neighbour";
                }
                if (oracle.distance(next, to) != d - 1) {
                    return fail() << "nextHop() = " << next << " is at distance " << oracle.distance(next, to)
                                  << ", not " << d - 1;
                }
                if (next != oracle.expectedNextHop(from, to)) {
                    return fail() << "nextHop() = " << next << ", the smallest-id neighbour one "
                                  << "hop closer is " << oracle.expectedNextHop(from, to);
                }
            }
            const auto route = table.route(from, to);
            if (static_cast<int>(route.size()) != d + 1 || route.front() != from || route.back() != to) {
                return fail() << "route() = [" << show(route) << "]";
            }
            for (std::size_t i = 1; i < route.size(); ++i) {
                if (!oracle.adjacent(route[i - 1], route[i]) || route[i] != table.nextHop(route[i - 1], to)) {
                    return fail() << "route() = [" << show(route) << "] breaks at entry " << i;
                }
            }
        }
    }
    return ::testing::AssertionSuccess();
}

// A connected graph on `nodes` nodes: a random recursive tree (each node links to a random
// earlier one) plus `extra` random links, with the ids shuffled so that the tree's order says
// nothing about the ids. std::mt19937_64's raw output is fixed by the standard (distributions
// are not), so the graphs are the same everywhere.
Graph randomConnected(int nodes, int extra, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    auto below = [&](int bound) { return static_cast<int>(rng() % static_cast<std::uint64_t>(bound)); };
    std::vector<int> id(static_cast<std::size_t>(nodes));
    for (int i = 0; i < nodes; ++i) id[static_cast<std::size_t>(i)] = i;
    for (int i = nodes - 1; i > 0; --i)
        std::swap(id[static_cast<std::size_t>(i)], id[static_cast<std::size_t>(below(i + 1))]);
    Graph g(nodes);
    for (int i = 1; i < nodes; ++i) {
        g.addEdge(id[static_cast<std::size_t>(i)], id[static_cast<std::size_t>(below(i))]);
    }
    for (int tries = 0; tries < 4 * extra && extra > 0; ++tries) {
        const int a = below(nodes), b = below(nodes);
        if (a == b || g.hasEdge(a, b)) continue;
        g.addEdge(a, b);
        if (--extra == 0) break;
    }
    return g;
}

Graph fromEdges(int nodes, const std::vector<std::pair<int, int>>& edges) {
    Graph g(nodes);
    for (auto [a, b] : edges) g.addEdge(a, b);
    return g;
}

TEST(Routing, RingsChainsMeshesAndToriMatchTheOracle) {
    for (int n = 1; n <= 12; ++n) {
        EXPECT_TRUE(routesMatchOracle(makeRing(n), "ring " + std::to_string(n)));
        EXPECT_TRUE(routesMatchOracle(makeChain(n), "chain " + std::to_string(n)));
    }
    for (auto [rows, cols] : {std::pair{1, 5}, {2, 2}, {2, 5}, {3, 4}, {4, 4}, {5, 3}, {6, 7}}) {
        const std::string shape = std::to_string(rows) + "x" + std::to_string(cols);
        EXPECT_TRUE(routesMatchOracle(makeMesh(rows, cols), "mesh " + shape));
        EXPECT_TRUE(routesMatchOracle(makeTorus(rows, cols), "torus " + shape));
    }
}

TEST(Routing, HypercubesTreesAndCccMatchTheOracle) {
    for (int dim = 0; dim <= 6; ++dim) {
        EXPECT_TRUE(routesMatchOracle(makeHypercube(dim), "hypercube dim " + std::to_string(dim)));
    }
    for (int n : {1, 2, 7, 13, 31}) {
        EXPECT_TRUE(routesMatchOracle(makeCompleteTree(n, 2), "binary tree " + std::to_string(n)));
        EXPECT_TRUE(routesMatchOracle(makeCompleteTree(n, 3), "ternary tree " + std::to_string(n)));
    }
    for (int k = 1; k <= 4; ++k) {
        EXPECT_TRUE(routesMatchOracle(makeCcc(k), "ccc k=" + std::to_string(k)));
    }
}

TEST(Routing, RandomConnectedGraphsMatchTheOracle) {
    for (std::uint64_t seed = 1; seed <= 40; ++seed) {
        const int nodes = 2 + static_cast<int>(seed % 39);               // 2..40
        const int extra = static_cast<int>((seed * 7) % 3) * nodes / 2;  // tree, sparse, denser
        EXPECT_TRUE(routesMatchOracle(randomConnected(nodes, extra, seed),
                                      "random seed " + std::to_string(seed) + " extra " + std::to_string(extra)));
    }
}

TEST(Routing, AmpGraphsMatchTheOracle) {
    for (int n : {1, 2, 5, 6, 8, 11, 13, 16, 23, 32}) {
        EXPECT_TRUE(routesMatchOracle(searchAmp(n), "amp " + std::to_string(n)));
    }
}

// Truth: distances and next hops worked out by hand, for the graph and for the oracle too (so the
// oracle is checked against something other than itself).
TEST(Routing, HandMadeHouseGraph) {
    // A square 0-1-2-3 with a roof node 4 on the edge 0-1:
    //      4
    //     / \   (the roof)
    //    0---1
    //    |   |
    //    3---2
    const Graph house = fromEdges(5, {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {0, 4}, {1, 4}});
    const int dist[5][5] = {
        {0, 1, 2, 1, 1}, {1, 0, 1, 2, 1}, {2, 1, 0, 1, 2}, {1, 2, 1, 0, 2}, {1, 1, 2, 2, 0},
    };
    // next[from][to]. Ties: 0->2 via 1 or 3, 2->0 via 1 or 3 (both go to 1), 1->3 and 3->1 via
    // 0 or 2 (both go to 0). 4->2 must go via 1 and 4->3 via 0 (the other roof end is farther).
    const int next[5][5] = {
        {0, 1, 1, 3, 4}, {0, 1, 2, 0, 4}, {1, 1, 2, 3, 1}, {0, 0, 2, 3, 0}, {0, 1, 1, 0, 4},
    };
    const Oracle oracle(house);
    const RoutingTable table(house);
    for (int from = 0; from < 5; ++from) {
        for (int to = 0; to < 5; ++to) {
            EXPECT_EQ(oracle.distance(from, to), dist[from][to]) << from << "->" << to;
            EXPECT_EQ(oracle.expectedNextHop(from, to), next[from][to]) << from << "->" << to;
            EXPECT_EQ(table.hops(from, to), dist[from][to]) << from << "->" << to;
            EXPECT_EQ(table.nextHop(from, to), next[from][to]) << from << "->" << to;
        }
    }
    EXPECT_EQ(table.route(2, 0), (std::vector<int>{2, 1, 0}));
    EXPECT_EQ(table.route(3, 4), (std::vector<int>{3, 0, 4}));
    EXPECT_EQ(table.route(2, 4), (std::vector<int>{2, 1, 4}));
}

TEST(Routing, HandMadePetersenGraph) {
    // Outer 5-cycle 0..4, spokes i -- i+5, inner pentagram 5-7-9-6-8-5. Diameter 2, and two
    // non-adjacent nodes have exactly one common neighbour, so no route has a tie.
    const Graph petersen = fromEdges(10, {{0, 1},
                                          {1, 2},
                                          {2, 3},
                                          {3, 4},
                                          {4, 0},
                                          {0, 5},
                                          {1, 6},
                                          {2, 7},
                                          {3, 8},
                                          {4, 9},
                                          {5, 7},
                                          {7, 9},
                                          {9, 6},
                                          {6, 8},
                                          {8, 5}});
    const Oracle oracle(petersen);
    const RoutingTable table(petersen);
    for (int from = 0; from < 10; ++from) {
        for (int to = 0; to < 10; ++to) {
            const int d = from == to ? 0 : petersen.hasEdge(from, to) ? 1 : 2;
            EXPECT_EQ(oracle.distance(from, to), d) << from << "->" << to;
            EXPECT_EQ(table.hops(from, to), d) << from << "->" << to;
        }
    }
    // The common neighbours, read off the drawing.
    EXPECT_EQ(table.route(0, 2), (std::vector<int>{0, 1, 2}));
    EXPECT_EQ(table.route(0, 7), (std::vector<int>{0, 5, 7}));
    EXPECT_EQ(table.route(0, 6), (std::vector<int>{0, 1, 6}));
    EXPECT_EQ(table.route(0, 9), (std::vector<int>{0, 4, 9}));
    EXPECT_EQ(table.route(5, 6), (std::vector<int>{5, 8, 6}));
    EXPECT_EQ(table.route(7, 3), (std::vector<int>{7, 2, 3}));
    EXPECT_EQ(table.route(9, 8), (std::vector<int>{9, 6, 8}));
}

// Following next hops alone, with no route list, reaches every destination from every node in
// at most diameter steps (no loops).
TEST(Routing, NextHopsReachEveryNode) {
    const Graph g = generate(Kind::kTernaryTree, 42);
    const RoutingTable table(g);
    const Oracle oracle(g);
    int diameter = 0;
    for (int a = 0; a < g.nodeCount(); ++a) {
        for (int b = 0; b < g.nodeCount(); ++b) diameter = std::max(diameter, oracle.distance(a, b));
    }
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
