#include "topology/generators.h"

#include <array>
#include <stdexcept>

#include "topology/amp.h"

namespace fracvol::topology {
namespace {

constexpr std::array kKinds = {Kind::kAmp,         Kind::kHypercube, Kind::kTorus,
                               Kind::kTernaryTree, Kind::kCcc,       Kind::kMesh,
                               Kind::kBinaryTree,  Kind::kRing,      Kind::kChain};
constexpr std::array<std::string_view, kKinds.size()> kNames = {
    "amp", "hypercube", "torus", "ternary-tree", "ccc", "mesh", "binary-tree", "ring", "chain"};

bool isPowerOfTwo(int n) { return n > 0 && (n & (n - 1)) == 0; }

int log2Exact(int n) {
    int d = 0;
    while ((1 << d) < n) ++d;
    return d;
}

// k with k * 2^k == nodes, or 0.
int cccOrder(int nodes) {
    for (int k = 1; k * (1 << k) <= nodes; ++k) {
        if (k * (1 << k) == nodes) return k;
    }
    return 0;
}

void addLinkOnce(Graph& graph, int a, int b) {
    if (a != b && !graph.hasEdge(a, b)) graph.addEdge(a, b);
}

}  // namespace

std::span<const Kind> allKinds() { return kKinds; }

std::string_view kindName(Kind kind) { return kNames[static_cast<std::size_t>(kind)]; }

std::optional<Kind> parseKind(std::string_view name) {
    for (std::size_t i = 0; i < kKinds.size(); ++i) {
        if (kNames[i] == name) return kKinds[i];
    }
    return std::nullopt;
}

std::string kindNameList() {
    std::string list;
    for (auto name : kNames) {
        if (!list.empty()) list += ", ";
        list += name;
    }
    return list;
}

std::pair<int, int> squarestFactors(int nodes) {
    int rows = 1;
    for (int r = 1; r * r <= nodes; ++r) {
        if (nodes % r == 0) rows = r;
    }
    return {rows, nodes / rows};
}

std::optional<std::string> unavailableReason(Kind kind, int nodes) {
    const std::string name(kindName(kind));
    const std::string got = ", got " + std::to_string(nodes);
    if (nodes < 1) return name + " needs at least 1 node" + got;
    const int limit = kind == Kind::kAmp ? kMaxAmpNodes : kMaxNodes;
    if (nodes > limit) return name + " supports at most " + std::to_string(limit) + " nodes" + got;
    switch (kind) {
        case Kind::kHypercube:
            if (!isPowerOfTwo(nodes)) {
                return name + " needs a power-of-two node count (1, 2, 4, 8, 16, ...)" + got;
            }
            break;
        case Kind::kTorus:
        case Kind::kMesh:
            // A prime count only factors as 1 x N, which is a ring or a chain, not a 2-D grid.
            if (squarestFactors(nodes).first < 2) {
                return name + " needs a node count with a factorisation rows x cols, both >= 2" +
                       got;
            }
            break;
        case Kind::kCcc:
            if (cccOrder(nodes) == 0) {
                return name + " needs k * 2^k nodes (2, 8, 24, 64, 160, 384, 896, 2048)" + got;
            }
            break;
        default:
            break;
    }
    return std::nullopt;
}

bool exists(Kind kind, int nodes) { return !unavailableReason(kind, nodes).has_value(); }

Graph generate(Kind kind, int nodes) {
    if (auto reason = unavailableReason(kind, nodes)) throw std::invalid_argument(*reason);
    switch (kind) {
        case Kind::kAmp:
            return searchAmp(nodes);
        case Kind::kHypercube:
            return makeHypercube(log2Exact(nodes));
        case Kind::kTorus: {
            auto [rows, cols] = squarestFactors(nodes);
            return makeTorus(rows, cols);
        }
        case Kind::kTernaryTree:
            return makeCompleteTree(nodes, 3);
        case Kind::kCcc:
            return makeCcc(cccOrder(nodes));
        case Kind::kMesh: {
            auto [rows, cols] = squarestFactors(nodes);
            return makeMesh(rows, cols);
        }
        case Kind::kBinaryTree:
            return makeCompleteTree(nodes, 2);
        case Kind::kRing:
            return makeRing(nodes);
        case Kind::kChain:
            return makeChain(nodes);
    }
    throw std::logic_error("generate: unhandled kind");
}

Graph makeChain(int nodes) {
    Graph graph(nodes);
    for (int i = 1; i < nodes; ++i) graph.addEdge(i - 1, i);
    return graph;
}

Graph makeRing(int nodes) {
    Graph graph = makeChain(nodes);
    // Two nodes already share the chain's link; one node has nobody to link to.
    if (nodes >= 3) graph.addEdge(nodes - 1, 0);
    return graph;
}

Graph makeMesh(int rows, int cols) {
    if (rows < 1 || cols < 1) throw std::invalid_argument("mesh: rows and cols must be >= 1");
    Graph graph(rows * cols);
    for (int r = 0; r < rows; ++r) {
        for (int c = 0; c < cols; ++c) {
            const int id = r * cols + c;
            if (c + 1 < cols) graph.addEdge(id, id + 1);
            if (r + 1 < rows) graph.addEdge(id, id + cols);
        }
    }
    return graph;
}

Graph makeTorus(int rows, int cols) {
    Graph graph = makeMesh(rows, cols);
    for (int r = 0; r < rows; ++r) addLinkOnce(graph, r * cols + cols - 1, r * cols);
    for (int c = 0; c < cols; ++c) addLinkOnce(graph, (rows - 1) * cols + c, c);
    return graph;
}

Graph makeHypercube(int dimension) {
    if (dimension < 0 || dimension > 12) {
        throw std::invalid_argument("hypercube: dimension must be 0..12");
    }
    const int nodes = 1 << dimension;
    Graph graph(nodes);
    for (int x = 0; x < nodes; ++x) {
        for (int bit = 0; bit < dimension; ++bit) {
            const int y = x ^ (1 << bit);
            if (x < y) graph.addEdge(x, y);
        }
    }
    return graph;
}

Graph makeCompleteTree(int nodes, int arity) {
    if (arity < 1) throw std::invalid_argument("tree: arity must be >= 1");
    Graph graph(nodes);
    for (int i = 1; i < nodes; ++i) graph.addEdge((i - 1) / arity, i);
    return graph;
}

Graph makeCcc(int k) {
    if (k < 1 || k > 8) throw std::invalid_argument("ccc: k must be 1..8");
    const int corners = 1 << k;
    Graph graph(k * corners);
    for (int x = 0; x < corners; ++x) {
        for (int i = 0; i < k; ++i) {
            const int id = x * k + i;
            addLinkOnce(graph, id, x * k + (i + 1) % k);
            addLinkOnce(graph, id, (x ^ (1 << i)) * k + i);
        }
    }
    return graph;
}

}  // namespace fracvol::topology
