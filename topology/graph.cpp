#include "topology/graph.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace fracvol::topology {

Graph::Graph(int nodeCount) {
    if (nodeCount < 0) {
        throw std::invalid_argument("graph: node count " + std::to_string(nodeCount) +
                                    " is negative");
    }
    adjacency_.resize(static_cast<std::size_t>(nodeCount));
}

void Graph::checkNode(int node) const {
    if (node < 0 || node >= nodeCount()) {
        throw std::invalid_argument("graph: node " + std::to_string(node) + " is outside 0.." +
                                    std::to_string(nodeCount() - 1));
    }
}

void Graph::addEdge(int a, int b) {
    checkNode(a);
    checkNode(b);
    if (a == b) {
        throw std::invalid_argument("graph: self-link at node " + std::to_string(a));
    }
    if (hasEdge(a, b)) {
        throw std::invalid_argument("graph: duplicate link " + std::to_string(a) + "-" +
                                    std::to_string(b));
    }
    auto insertSorted = [](std::vector<int>& list, int value) {
        list.insert(std::lower_bound(list.begin(), list.end(), value), value);
    };
    insertSorted(adjacency_[static_cast<std::size_t>(a)], b);
    insertSorted(adjacency_[static_cast<std::size_t>(b)], a);
    ++edgeCount_;
}

bool Graph::hasEdge(int a, int b) const {
    checkNode(a);
    checkNode(b);
    const auto& list = adjacency_[static_cast<std::size_t>(a)];
    return std::binary_search(list.begin(), list.end(), b);
}

const std::vector<int>& Graph::neighbors(int node) const {
    checkNode(node);
    return adjacency_[static_cast<std::size_t>(node)];
}

int Graph::maxDegree() const {
    int best = 0;
    for (const auto& list : adjacency_) best = std::max(best, static_cast<int>(list.size()));
    return best;
}

std::vector<std::pair<int, int>> Graph::edges() const {
    std::vector<std::pair<int, int>> result;
    result.reserve(static_cast<std::size_t>(edgeCount_));
    for (int a = 0; a < nodeCount(); ++a) {
        for (int b : adjacency_[static_cast<std::size_t>(a)]) {
            if (a < b) result.emplace_back(a, b);
        }
    }
    return result;
}

}  // namespace fracvol::topology
