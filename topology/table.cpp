#include "topology/table.h"

#include <algorithm>
#include <cmath>

#include "topology/metrics.h"

namespace fracvol::topology {

std::optional<int> tableNodes(Kind kind, int columnNodes) {
    if (exists(kind, columnNodes)) return columnNodes;
    if (kind == Kind::kHypercube && exists(kind, columnNodes + 1)) return columnNodes + 1;
    return std::nullopt;
}

std::vector<TableEntry> computePaperTables(std::span<const Kind> kinds) {
    std::vector<TableEntry> entries;
    for (const auto& row : kPaperTables) {
        if (std::find(kinds.begin(), kinds.end(), row.kind) == kinds.end()) continue;
        for (std::size_t c = 0; c < kPaperSizes.size(); ++c) {
            TableEntry e;
            e.kind = row.kind;
            e.columnNodes = kPaperSizes[c];
            e.nodes = tableNodes(row.kind, e.columnNodes);
            e.paperDiameter = row.diameter[c];
            e.paperAverage = row.average[c];
            const bool printed = e.paperDiameter != kNotGiven;
            if (e.nodes) {
                const Metrics m = computeMetrics(generate(row.kind, *e.nodes));
                e.diameter = m.diameter;
                e.averageDistance = m.averageDistance;
                e.totalDistance = m.totalDistance;
                e.diameterDiffers = !printed || e.diameter != e.paperDiameter;
                e.averageDiffers = !printed || std::abs(e.averageDistance - e.paperAverage) >
                                                   kPaperAverageTolerance;
            } else {
                e.diameterDiffers = printed;
                e.averageDiffers = printed;
            }
            entries.push_back(e);
        }
    }
    return entries;
}

}  // namespace fracvol::topology
