#pragma once

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>

#include "topology/graph.h"

namespace fracvol::topology {

// The nine processor configurations of the paper's Tables 1 and 2, in the tables' row order.
enum class Kind { kAmp, kHypercube, kTorus, kTernaryTree, kCcc, kMesh, kBinaryTree, kRing, kChain };

std::span<const Kind> allKinds();
// Command-line names: amp, hypercube, torus, ternary-tree, ccc, mesh, binary-tree, ring, chain.
std::string_view kindName(Kind kind);
std::optional<Kind> parseKind(std::string_view name);
// "amp, hypercube, ..." for error messages.
std::string kindNameList();

// Generic configurations stop here: all-pairs routing tables are N^2 entries, and beyond this a
// user has almost certainly mistyped.
inline constexpr int kMaxNodes = 4096;
// The AMP search keeps each node's reach in at most four 64-bit words.
inline constexpr int kMaxAmpNodes = 256;

// Why `kind` has no network of `nodes` processors ("hypercube needs a power-of-two node count,
// got 12"), or nullopt when it has one.
std::optional<std::string> unavailableReason(Kind kind, int nodes);
bool exists(Kind kind, int nodes);

// Throws std::invalid_argument with unavailableReason() when the configuration does not exist.
Graph generate(Kind kind, int nodes);

// The building blocks, for callers that know the shape they want.
Graph makeChain(int nodes);
Graph makeRing(int nodes);
// Rows x cols grid, node id = row * cols + col.
Graph makeMesh(int rows, int cols);
// As the mesh plus wrap-around links; a dimension of length 2 gets one link, not two, because
// the wrap-around link would duplicate the grid link.
Graph makeTorus(int rows, int cols);
Graph makeHypercube(int dimension);
// Complete tree, nodes numbered breadth-first: the parent of node i is (i - 1) / arity.
Graph makeCompleteTree(int nodes, int arity);
// Cube-connected cycles CCC(k): the k-cube with each corner replaced by a k-cycle; node
// (corner x, position i) has id x * k + i and its cube link flips bit i of x. k * 2^k nodes.
// For k <= 2 the cycle degenerates (k = 2: one link, k = 1: none), so CCC(2) is an 8-ring.
Graph makeCcc(int k);

// The most square factorisation rows x cols = nodes with rows <= cols, rows as large as possible;
// rows == 1 for a prime.
std::pair<int, int> squarestFactors(int nodes);

}  // namespace fracvol::topology
