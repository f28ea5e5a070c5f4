#include "topology/graph.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <utility>
#include <vector>

namespace fracvol::topology {
namespace {

TEST(Graph, KeepsNeighboursSortedAndLinksOnce) {
    Graph g(4);
    g.addEdge(2, 0);
    g.addEdge(0, 1);
    g.addEdge(3, 0);
    EXPECT_EQ(g.neighbors(0), (std::vector<int>{1, 2, 3}));
    EXPECT_EQ(g.edgeCount(), 3);
    EXPECT_EQ(g.edges(), (std::vector<std::pair<int, int>>{{0, 1}, {0, 2}, {0, 3}}));
    EXPECT_TRUE(g.hasEdge(2, 0));
    EXPECT_FALSE(g.hasEdge(1, 2));
    EXPECT_EQ(g.maxDegree(), 3);
}

// A processor's four links are scarce: a self-link or a second link to the same processor is an
// error, not silently merged.
TEST(Graph, RejectsSelfLinksDuplicatesAndStrangers) {
    Graph g(3);
    g.addEdge(0, 1);
    EXPECT_THROW(g.addEdge(1, 0), std::invalid_argument);
    EXPECT_THROW(g.addEdge(2, 2), std::invalid_argument);
    EXPECT_THROW(g.addEdge(0, 3), std::invalid_argument);
    EXPECT_THROW(g.addEdge(-1, 0), std::invalid_argument);
    EXPECT_THROW(Graph(-1), std::invalid_argument);
    EXPECT_THROW(static_cast<void>(g.neighbors(5)), std::invalid_argument);
    EXPECT_EQ(g.edgeCount(), 1);
}

}  // namespace
}  // namespace fracvol::topology
