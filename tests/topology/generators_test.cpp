#include "topology/generators.h"

#include <gtest/gtest.h>

#include <set>
#include <stdexcept>
#include <string>

#include "topology/metrics.h"

namespace fracvol::topology {
namespace {

TEST(Generators, KindNamesRoundTrip) {
    EXPECT_EQ(allKinds().size(), 9U);
    for (Kind kind : allKinds()) {
        EXPECT_EQ(parseKind(kindName(kind)), kind) << kindName(kind);
    }
    EXPECT_EQ(parseKind("ternary-tree"), Kind::kTernaryTree);
    EXPECT_FALSE(parseKind("Ring").has_value());
    EXPECT_FALSE(parseKind("torus2d").has_value());
    EXPECT_FALSE(parseKind("").has_value());
}

TEST(Generators, MostSquareFactorisation) {
    EXPECT_EQ(squarestFactors(8), std::make_pair(2, 4));
    EXPECT_EQ(squarestFactors(16), std::make_pair(4, 4));
    EXPECT_EQ(squarestFactors(32), std::make_pair(4, 8));
    EXPECT_EQ(squarestFactors(42), std::make_pair(6, 7));
    EXPECT_EQ(squarestFactors(63), std::make_pair(7, 9));
    EXPECT_EQ(squarestFactors(53), std::make_pair(1, 53));
}

TEST(Generators, WhichSizesExist) {
    EXPECT_TRUE(exists(Kind::kHypercube, 64));
    EXPECT_FALSE(exists(Kind::kHypercube, 12));
    EXPECT_FALSE(exists(Kind::kHypercube, 63));
    EXPECT_TRUE(exists(Kind::kCcc, 8));
    EXPECT_TRUE(exists(Kind::kCcc, 24));
    EXPECT_TRUE(exists(Kind::kCcc, 64));
    EXPECT_FALSE(exists(Kind::kCcc, 16));
    EXPECT_FALSE(exists(Kind::kCcc, 32));
    EXPECT_FALSE(exists(Kind::kTorus, 13));
    EXPECT_FALSE(exists(Kind::kMesh, 53));
    EXPECT_TRUE(exists(Kind::kMesh, 4));
    EXPECT_TRUE(exists(Kind::kRing, 1));
    EXPECT_TRUE(exists(Kind::kAmp, kMaxAmpNodes));
    EXPECT_FALSE(exists(Kind::kAmp, kMaxAmpNodes + 1));
    EXPECT_TRUE(exists(Kind::kChain, kMaxNodes));
    for (Kind kind : allKinds()) {
        EXPECT_FALSE(exists(kind, 0)) << kindName(kind);
        EXPECT_FALSE(exists(kind, -3)) << kindName(kind);
        EXPECT_FALSE(exists(kind, kMaxNodes + 1)) << kindName(kind);
    }
}

TEST(Generators, BadInputNamesTheCulprit) {
    try {
        generate(Kind::kHypercube, 12);
        FAIL() << "a 12-node hypercube was generated";
    } catch (const std::invalid_argument& e) {
        const std::string message = e.what();
        EXPECT_NE(message.find("hypercube"), std::string::npos) << message;
        EXPECT_NE(message.find("12"), std::string::npos) << message;
    }
    EXPECT_THROW(generate(Kind::kRing, 0), std::invalid_argument);
    EXPECT_THROW(generate(Kind::kChain, kMaxNodes + 1), std::invalid_argument);
    EXPECT_THROW(generate(Kind::kAmp, 300), std::invalid_argument);
    EXPECT_THROW(generate(Kind::kTorus, 23), std::invalid_argument);
    EXPECT_THROW(makeMesh(0, 3), std::invalid_argument);
    EXPECT_THROW(makeHypercube(13), std::invalid_argument);
    EXPECT_THROW(makeCcc(0), std::invalid_argument);
}

// Truth: every configuration is connected, has the requested size and keeps to four links per
// processor where the configuration allows it (a hypercube above 16 nodes cannot). Duplicate
// links cannot occur: Graph::addEdge refuses them.
TEST(Generators, EveryConfigurationIsConnectedAndKeepsFourLinks) {
    for (Kind kind : allKinds()) {
        if (kind == Kind::kAmp) continue;  // amp_test covers it, at its own cost
        for (int n = 1; n <= 70; ++n) {
            if (!exists(kind, n)) continue;
            const Graph g = generate(kind, n);
            EXPECT_EQ(g.nodeCount(), n) << kindName(kind);
            EXPECT_TRUE(isConnected(g)) << kindName(kind) << " " << n;
            if (kind != Kind::kHypercube || n <= 16) {
                EXPECT_LE(g.maxDegree(), 4) << kindName(kind) << " " << n;
            }
        }
    }
}

TEST(Generators, LinkCountsMatchTheDefinitions) {
    EXPECT_EQ(generate(Kind::kRing, 2).edgeCount(), 1);  // not two links between the pair
    EXPECT_EQ(generate(Kind::kRing, 13).edgeCount(), 13);
    EXPECT_EQ(generate(Kind::kChain, 13).edgeCount(), 12);
    EXPECT_EQ(generate(Kind::kMesh, 42).edgeCount(), 6 * 6 + 7 * 5);
    EXPECT_EQ(generate(Kind::kTorus, 42).edgeCount(), 2 * 42);
    EXPECT_EQ(generate(Kind::kTorus, 8).edgeCount(), 4 + 8);  // 2 x 4: one link per column pair
    EXPECT_EQ(generate(Kind::kHypercube, 64).edgeCount(), 64 * 6 / 2);
    EXPECT_EQ(generate(Kind::kCcc, 24).edgeCount(), 24 * 3 / 2);
    EXPECT_EQ(generate(Kind::kBinaryTree, 23).edgeCount(), 22);
    // Breadth-first: node 7 of a binary tree hangs under node 3, of a ternary tree under node 2.
    EXPECT_TRUE(generate(Kind::kBinaryTree, 8).hasEdge(3, 7));
    EXPECT_TRUE(generate(Kind::kTernaryTree, 8).hasEdge(2, 7));
}

TEST(Generators, CccOfOrderTwoIsAnEightRing) {
    const Graph g = generate(Kind::kCcc, 8);
    EXPECT_EQ(g.edgeCount(), 8);
    for (int v = 0; v < 8; ++v) EXPECT_EQ(g.degree(v), 2) << "node " << v;
    EXPECT_TRUE(isConnected(g));
}

}  // namespace
}  // namespace fracvol::topology
