#pragma once

#include <cstdint>
#include <vector>

#include "topology/graph.h"

namespace fracvol::topology {

inline constexpr int kUnreachable = -1;

// Hop counts from one processor to every processor (itself 0), kUnreachable where no path exists.
std::vector<int> hopsFrom(const Graph& graph, int source);

// All-pairs hop counts, row-major: at(from, to).
class HopMatrix {
  public:
    explicit HopMatrix(const Graph& graph);
    int nodeCount() const { return nodes_; }
    int at(int from, int to) const {
        return hops_[static_cast<std::size_t>(from) * static_cast<std::size_t>(nodes_) +
                     static_cast<std::size_t>(to)];
    }

  private:
    int nodes_ = 0;
    std::vector<int> hops_;
};

bool isConnected(const Graph& graph);

struct Metrics {
    int nodes = 0;
    int links = 0;
    int diameter = 0;
    // Sum of hop counts over all ordered pairs (a, b), a == b included; averageDistance is this
    // over N^2. That is the definition that reproduces the paper's Table 2 (its 8-node ring is
    // 2.00 = 128 / 64, not 128 / 56).
    std::int64_t totalDistance = 0;
    double averageDistance = 0.0;
    std::vector<int> eccentricity;     // per node; the minimum is the radius
    std::vector<int> degreeHistogram;  // [d] = number of nodes with d links
};

// Throws std::invalid_argument for a disconnected graph (its diameter would be infinite).
Metrics computeMetrics(const Graph& graph);

}  // namespace fracvol::topology
