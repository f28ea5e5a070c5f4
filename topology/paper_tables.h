#pragma once

#include <array>

#include "topology/generators.h"

namespace fracvol::topology {

// The "Fractal Volumes" paper's Tables 1 (diameter) and 2 (average inter-processor distance) as printed. They are
// the truth the tests check against; the table printout compares with them, it never shows them
// in place of computed values.
inline constexpr std::array<int, 8> kPaperSizes = {8, 13, 16, 23, 32, 42, 53, 63};
inline constexpr int kNotGiven = -1;  // the tables' "-"
// Printed averages are two decimals and not always rounded to nearest (a 32-node chain
// averages 10.656, printed 10.67).
inline constexpr double kPaperAverageTolerance = 0.015;

struct PaperRow {
    Kind kind;
    std::array<int, 8> diameter;
    std::array<double, 8> average;  // kNotGiven where "-"
};

inline constexpr std::array<PaperRow, 9> kPaperTables = {{
    {Kind::kAmp, {2, 2, 3, 3, 3, 4, 4, 4}, {1.28, 1.55, 1.74, 2.06, 2.31, 2.55, 2.77, 2.92}},
    {Kind::kHypercube,
     {3, kNotGiven, 4, kNotGiven, 5, kNotGiven, kNotGiven, 6},
     {1.50, kNotGiven, 2.00, kNotGiven, 2.50, kNotGiven, kNotGiven, 3.00}},
    {Kind::kTorus,
     {3, kNotGiven, 4, kNotGiven, 6, 6, kNotGiven, 7},
     {1.50, kNotGiven, 2.00, kNotGiven, 3.00, 3.21, kNotGiven, 3.94}},
    {Kind::kTernaryTree,
     {4, 4, 5, 6, 6, 7, 7, 7},
     {1.97, 2.56, 2.91, 3.39, 3.93, 4.37, 4.77, 4.99}},
    {Kind::kCcc,
     {4, kNotGiven, 6, kNotGiven, 7, kNotGiven, kNotGiven, kNotGiven},
     {2.00, kNotGiven, 3.06, kNotGiven, 3.84, kNotGiven, kNotGiven, kNotGiven}},
    {Kind::kMesh,
     {4, kNotGiven, 6, kNotGiven, 10, 11, kNotGiven, 14},
     {1.75, kNotGiven, 2.50, kNotGiven, 3.88, 4.23, kNotGiven, 4.91}},
    {Kind::kBinaryTree,
     {5, 6, 7, 7, 9, 9, 10, 10},
     {2.20, 3.03, 3.44, 4.08, 4.89, 5.50, 6.08, 6.48}},
    {Kind::kRing,
     {4, 6, 8, 11, 16, 21, 26, 31},
     {2.00, 3.23, 4.00, 5.74, 8.00, 10.50, 13.25, 15.75}},
    {Kind::kChain,
     {7, 12, 15, 22, 31, 41, 52, 62},
     {2.63, 4.31, 5.31, 7.65, 10.67, 13.99, 17.66, 20.99}},
}};

enum class Metric { kDiameter, kAverage };

// Printed entries that the standard definitions (docs/topology.md) do not reproduce. The AMP row
// is not listed: our search is required to beat it, and does at every size.
struct PaperDiscrepancy {
    Kind kind;
    int columnNodes;
    Metric metric;
    const char* reason;
};

inline constexpr std::array<PaperDiscrepancy, 6> kPaperDiscrepancies = {{
    {Kind::kBinaryTree, 8, Metric::kAverage,
     "the 8-node complete binary tree totals 142 hops over ordered pairs, 142/64 = 2.22; a "
     "total over ordered pairs is always even, so 140/64 = 2.19 and 142/64 = 2.22 are the "
     "nearest any 8-node network can print, and 2.20 is unreachable"},
    {Kind::kCcc, 16, Metric::kDiameter,
     "cube-connected cycles have k * 2^k nodes (8, 24, 64, ...), none has 16; CCC(3) with 24 "
     "nodes has diameter 6"},
    {Kind::kCcc, 16, Metric::kAverage,
     "no 16-node cube-connected cycles exist; CCC(3) with 24 nodes averages 3.08"},
    {Kind::kCcc, 32, Metric::kDiameter,
     "no 32-node cube-connected cycles exist; CCC(4) with 64 nodes has diameter 8"},
    {Kind::kCcc, 32, Metric::kAverage,
     "no 32-node cube-connected cycles exist; CCC(4) with 64 nodes averages 4.63"},
    {Kind::kMesh, 63, Metric::kAverage,
     "the 7 x 9 mesh averages 48/21 + 80/27 = 5.25 (the 8 x 8 mesh also 5.25); its diameter 14 "
     "matches the printed one, so 4.91 is likely a misprint"},
}};

}  // namespace fracvol::topology
