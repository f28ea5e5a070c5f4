#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "topology/paper_tables.h"

namespace fracvol::topology {

// The node count whose network fills the tables' column `columnNodes`, or nullopt for "-". The
// configuration's own count, except that a hypercube fills a column N when N + 1 is a power of
// two: the paper's 63 column shows the 64-node cube (6 / 3.00).
std::optional<int> tableNodes(Kind kind, int columnNodes);

struct TableEntry {
    Kind kind = Kind::kAmp;
    int columnNodes = 0;
    std::optional<int> nodes;  // nullopt: does not exist, shown as "-"
    int diameter = 0;
    double averageDistance = 0.0;
    std::int64_t totalDistance = 0;
    int paperDiameter = kNotGiven;
    double paperAverage = kNotGiven;
    // Differs: one side is "-" and the other is not, or the values differ (averages by more than
    // kPaperAverageTolerance). For AMP a difference is where the search beats the paper.
    bool diameterDiffers = false;
    bool averageDiffers = false;
};

// Tables 1 and 2 computed from the generators, row-major in kPaperTables order, 8 entries per
// row; rows whose kind is not in `kinds` are left out. The AMP row builds eight AMP networks,
// about a second here; the other rows take milliseconds.
std::vector<TableEntry> computePaperTables(std::span<const Kind> kinds = allKinds());

}  // namespace fracvol::topology
