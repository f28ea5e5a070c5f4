#pragma once

#include <cstdint>
#include <vector>

#include "topology/graph.h"

namespace fracvol::topology {

// Shortest-path next hops for every (source, destination) pair. Ties go to the neighbour with
// the smallest id, so two runs (or two nodes computing their own tables) agree on every route.
class RoutingTable {
  public:
    // Throws std::invalid_argument for a disconnected graph.
    explicit RoutingTable(const Graph& graph);

    int nodeCount() const { return nodes_; }
    // The neighbour of `from` a message for `to` goes to next; `from` itself when from == to.
    int nextHop(int from, int to) const;
    int hops(int from, int to) const;
    // The nodes a message visits, from `from` to `to` inclusive: hops(from, to) + 1 entries.
    std::vector<int> route(int from, int to) const;

  private:
    std::size_t index(int from, int to) const;

    int nodes_ = 0;
    // N <= kMaxNodes (4096) fits 16 bits; at that size the two tables take 64 MiB, not 128.
    std::vector<std::uint16_t> next_;
    std::vector<std::uint16_t> hops_;
};

}  // namespace fracvol::topology
