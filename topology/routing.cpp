#include "topology/routing.h"

#include <limits>
#include <stdexcept>
#include <string>

#include "topology/metrics.h"

namespace fracvol::topology {

RoutingTable::RoutingTable(const Graph& graph) : nodes_(graph.nodeCount()) {
    if (nodes_ > std::numeric_limits<std::uint16_t>::max()) {
        throw std::invalid_argument("routing: " + std::to_string(nodes_) +
                                    " nodes do not fit 16-bit hop tables");
    }
    const auto size = static_cast<std::size_t>(nodes_) * static_cast<std::size_t>(nodes_);
    next_.resize(size);
    hops_.resize(size);
    // Distances *to* each destination; the graph is undirected, so BFS from it gives them.
    for (int to = 0; to < nodes_; ++to) {
        const auto dist = hopsFrom(graph, to);
        for (int from = 0; from < nodes_; ++from) {
            const int h = dist[static_cast<std::size_t>(from)];
            if (h == kUnreachable) {
                throw std::invalid_argument("routing: the graph is disconnected (node " +
                                            std::to_string(from) + " cannot reach node " +
                                            std::to_string(to) + ")");
            }
            hops_[index(from, to)] = static_cast<std::uint16_t>(h);
            int next = from;
            // neighbors() is sorted, so the first one a hop closer is the smallest id.
            for (int v : graph.neighbors(from)) {
                if (dist[static_cast<std::size_t>(v)] == h - 1) {
                    next = v;
                    break;
                }
            }
            next_[index(from, to)] = static_cast<std::uint16_t>(next);
        }
    }
}

std::size_t RoutingTable::index(int from, int to) const {
    if (from < 0 || from >= nodes_ || to < 0 || to >= nodes_) {
        throw std::out_of_range("routing: node pair (" + std::to_string(from) + ", " +
                                std::to_string(to) + ") is outside 0.." +
                                std::to_string(nodes_ - 1));
    }
    return static_cast<std::size_t>(from) * static_cast<std::size_t>(nodes_) +
           static_cast<std::size_t>(to);
}

int RoutingTable::nextHop(int from, int to) const { return next_[index(from, to)]; }

int RoutingTable::hops(int from, int to) const { return hops_[index(from, to)]; }

std::vector<int> RoutingTable::route(int from, int to) const {
    std::vector<int> path{from};
    path.reserve(static_cast<std::size_t>(hops(from, to)) + 1);
    for (int at = from; at != to;) {
        at = nextHop(at, to);
        path.push_back(at);
    }
    return path;
}

}  // namespace fracvol::topology
