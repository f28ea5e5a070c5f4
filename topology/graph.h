#pragma once

#include <cstddef>
#include <utility>
#include <vector>

namespace fracvol::topology {

// An undirected simple graph on nodes 0..N-1: a processor network where a link is a pair of
// processors. Self-links and a second link between the same two processors are refused, because
// a processor's links are a scarce resource (four of them) and a duplicate would waste one.
class Graph {
  public:
    Graph() = default;
    explicit Graph(int nodeCount);

    int nodeCount() const { return static_cast<int>(adjacency_.size()); }
    int edgeCount() const { return edgeCount_; }

    // Throws std::invalid_argument naming the nodes for an out-of-range node, a self-link or a
    // duplicate link.
    void addEdge(int a, int b);
    bool hasEdge(int a, int b) const;

    // Sorted ascending, so every traversal (and therefore every tie-break) is deterministic.
    const std::vector<int>& neighbors(int node) const;
    int degree(int node) const { return static_cast<int>(neighbors(node).size()); }
    int maxDegree() const;

    // Each link once as (a, b) with a < b, sorted.
    std::vector<std::pair<int, int>> edges() const;

    friend bool operator==(const Graph&, const Graph&) = default;

  private:
    void checkNode(int node) const;

    std::vector<std::vector<int>> adjacency_;
    int edgeCount_ = 0;
};

}  // namespace fracvol::topology
