#include "topology/metrics.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace fracvol::topology {

std::vector<int> hopsFrom(const Graph& graph, int source) {
    const int n = graph.nodeCount();
    std::vector<int> hops(static_cast<std::size_t>(n), kUnreachable);
    std::vector<int> queue;
    queue.reserve(static_cast<std::size_t>(n));
    hops[static_cast<std::size_t>(source)] = 0;
    queue.push_back(source);
    for (std::size_t head = 0; head < queue.size(); ++head) {
        const int u = queue[head];
        for (int v : graph.neighbors(u)) {
            if (hops[static_cast<std::size_t>(v)] == kUnreachable) {
                hops[static_cast<std::size_t>(v)] = hops[static_cast<std::size_t>(u)] + 1;
                queue.push_back(v);
            }
        }
    }
    return hops;
}

HopMatrix::HopMatrix(const Graph& graph) : nodes_(graph.nodeCount()) {
    hops_.reserve(static_cast<std::size_t>(nodes_) * static_cast<std::size_t>(nodes_));
    for (int s = 0; s < nodes_; ++s) {
        auto row = hopsFrom(graph, s);
        hops_.insert(hops_.end(), row.begin(), row.end());
    }
}

bool isConnected(const Graph& graph) {
    if (graph.nodeCount() == 0) return true;
    auto hops = hopsFrom(graph, 0);
    return std::find(hops.begin(), hops.end(), kUnreachable) == hops.end();
}

Metrics computeMetrics(const Graph& graph) {
    Metrics m;
    m.nodes = graph.nodeCount();
    m.links = graph.edgeCount();
    m.eccentricity.assign(static_cast<std::size_t>(m.nodes), 0);
    m.degreeHistogram.assign(static_cast<std::size_t>(graph.maxDegree()) + 1, 0);
    for (int s = 0; s < m.nodes; ++s) {
        ++m.degreeHistogram[static_cast<std::size_t>(graph.degree(s))];
        const auto hops = hopsFrom(graph, s);
        int farthest = 0;
        for (int h : hops) {
            if (h == kUnreachable) {
                throw std::invalid_argument("metrics: the graph is disconnected (node " +
                                            std::to_string(s) + " cannot reach every node)");
            }
            farthest = std::max(farthest, h);
            m.totalDistance += h;
        }
        m.eccentricity[static_cast<std::size_t>(s)] = farthest;
        m.diameter = std::max(m.diameter, farthest);
    }
    if (m.nodes > 0) {
        m.averageDistance = static_cast<double>(m.totalDistance) /
                            (static_cast<double>(m.nodes) * static_cast<double>(m.nodes));
    }
    return m;
}

}  // namespace fracvol::topology
