#include "topology/paper_tables.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <set>
#include <tuple>
#include <vector>

#include "topology/table.h"

namespace fracvol::topology {
namespace {

using EntryKey = std::tuple<Kind, int, Metric>;

// The AMP row is amp_test's business (it must beat the seed, not equal it) and the slow one.
const std::vector<TableEntry>& tables() {
    static const std::vector<TableEntry> entries = [] {
        std::vector<Kind> kinds;
        for (Kind kind : allKinds()) {
            if (kind != Kind::kAmp) kinds.push_back(kind);
        }
        return computePaperTables(kinds);
    }();
    return entries;
}

std::set<EntryKey> listedDiscrepancies() {
    std::set<EntryKey> keys;
    for (const auto& d : kPaperDiscrepancies) keys.insert({d.kind, d.columnNodes, d.metric});
    return keys;
}

TEST(PaperTables, ColumnsUseTheConfigurationsOwnSizes) {
    EXPECT_EQ(tableNodes(Kind::kHypercube, 63), 64);  // "63 means the 64-node cube"
    EXPECT_EQ(tableNodes(Kind::kHypercube, 32), 32);
    EXPECT_FALSE(tableNodes(Kind::kHypercube, 42).has_value());
    EXPECT_FALSE(tableNodes(Kind::kCcc, 63).has_value());  // no N + 1 rule outside the cube
    EXPECT_EQ(tableNodes(Kind::kTorus, 63), 63);
    EXPECT_EQ(tables().size(), (kPaperTables.size() - 1) * kPaperSizes.size());
}

// Truth: the printed Tables 1 and 2. Diameters exactly, averages within kPaperAverageTolerance,
// and "-" exactly where the configuration does not exist, at every entry that the standard
// definitions reproduce (all but kPaperDiscrepancies). The AMP row is checked in amp_test.
TEST(PaperTables, EveryReproducibleEntryMatches) {
    const auto listed = listedDiscrepancies();
    int checked = 0;
    for (const auto& e : tables()) {
        const bool printed = e.paperDiameter != kNotGiven;
        if (!listed.contains({e.kind, e.columnNodes, Metric::kDiameter})) {
            EXPECT_EQ(e.nodes.has_value(), printed) << kindName(e.kind) << " " << e.columnNodes;
            if (e.nodes && printed) {
                EXPECT_EQ(e.diameter, e.paperDiameter) << kindName(e.kind) << " " << e.columnNodes;
            }
            ++checked;
        }
        if (!listed.contains({e.kind, e.columnNodes, Metric::kAverage})) {
            EXPECT_EQ(e.nodes.has_value(), printed) << kindName(e.kind) << " " << e.columnNodes;
            if (e.nodes && printed) {
                EXPECT_NEAR(e.averageDistance, e.paperAverage, kPaperAverageTolerance)
                    << kindName(e.kind) << " " << e.columnNodes << " total " << e.totalDistance;
            }
            ++checked;
        }
    }
    EXPECT_EQ(checked, 2 * 8 * 8 - static_cast<int>(kPaperDiscrepancies.size()));
}

// The printed entries the standard definitions do not reproduce: exactly the listed ones, each
// printed here with its computed value and reason, so the list cannot silently go stale.
TEST(PaperTables, EntriesThatDifferAreExactlyTheListedOnes) {
    const auto listed = listedDiscrepancies();
    std::set<EntryKey> differing;
    for (const auto& e : tables()) {
        if (e.diameterDiffers) differing.insert({e.kind, e.columnNodes, Metric::kDiameter});
        if (e.averageDiffers) differing.insert({e.kind, e.columnNodes, Metric::kAverage});
    }
    EXPECT_EQ(differing, listed);
    for (const auto& d : kPaperDiscrepancies) {
        for (const auto& e : tables()) {
            if (e.kind != d.kind || e.columnNodes != d.columnNodes) continue;
            const bool diameter = d.metric == Metric::kDiameter;
            std::cout << "[ differs  ] " << kindName(d.kind) << " " << d.columnNodes << " "
                      << (diameter ? "diameter" : "average") << ": printed "
                      << (diameter ? e.paperDiameter : e.paperAverage) << ", computed ";
            if (e.nodes) {
                std::cout << (diameter ? static_cast<double>(e.diameter) : e.averageDistance);
            } else {
                std::cout << "- (does not exist)";
            }
            std::cout << "; " << d.reason << "\n";
        }
    }
}

TEST(PaperTables, SpotValuesWithExactTotals) {
    for (const auto& e : tables()) {
        if (e.kind == Kind::kMesh && e.columnNodes == 63) {
            EXPECT_EQ(e.diameter, 14);
            EXPECT_NEAR(e.averageDistance, 48.0 / 21 + 80.0 / 27, 1e-12);
        }
        if (e.kind == Kind::kChain && e.columnNodes == 32) {
            EXPECT_NEAR(e.averageDistance, 1023.0 / 96, 1e-12);  // 10.656, printed 10.67
        }
        if (e.kind == Kind::kBinaryTree && e.columnNodes == 8) {
            EXPECT_EQ(e.totalDistance, 142);
        }
    }
}

}  // namespace
}  // namespace fracvol::topology
