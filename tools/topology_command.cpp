#include "tools/topology_command.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <system_error>

#include "topology/amp.h"
#include "topology/generators.h"
#include "topology/graph.h"
#include "topology/metrics.h"
#include "topology/table.h"

namespace fracvol::cli {
namespace {

using topology::Kind;

constexpr int kExitOk = 0;
constexpr int kExitBadInput = 2;
constexpr char kPrefix[] = "fracvol topology: ";

struct TopologyOptions {
    // Kept as text and validated here, so a bad value gets our message and exit code 2 rather
    // than depending on how main() maps CLI11's parse errors.
    std::string kind;
    std::string nodes;
    std::string dotPath;
    std::string jsonPath;
    bool table = false;
    bool csv = false;
};

int badInput(const std::string& message) {
    std::cerr << kPrefix << message << "\n";
    return kExitBadInput;
}

std::string formatFixed(double value, int decimals) {
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, "%.*f", decimals, value);
    return buffer;
}

std::optional<int> parseInt(const std::string& text) {
    int value = 0;
    const char* end = text.data() + text.size();
    auto [ptr, ec] = std::from_chars(text.data(), end, value);
    if (ec != std::errc() || ptr != end) return std::nullopt;
    return value;
}

// Writes beside the target and renames, so a reader never sees half a file. Returns an error
// message naming the path, or nullopt.
std::optional<std::string> writeAtomically(const std::string& option, const std::string& path,
                                           const std::string& text) {
    const std::string temp = path + ".tmp";
    {
        errno = 0;
        std::ofstream out(temp, std::ios::binary | std::ios::trunc);
        if (!out) {
            const int error = errno;
            return "cannot write " + option + " '" + path +
                   "': " + (error != 0 ? std::generic_category().message(error) : "open failed");
        }
        out << text;
        out.close();
        if (!out) {
            std::filesystem::remove(temp);
            return "cannot write " + option + " '" + path + "': write failed";
        }
    }
    std::error_code ec;
    std::filesystem::rename(temp, path, ec);
    if (ec) {
        std::filesystem::remove(temp);
        return "cannot write " + option + " '" + path + "': " + ec.message();
    }
    return std::nullopt;
}

std::string toDot(Kind kind, const topology::Graph& graph) {
    std::ostringstream out;
    out << "graph \"" << topology::kindName(kind) << "_" << graph.nodeCount() << "\" {\n";
    for (int v = 0; v < graph.nodeCount(); ++v) {
        if (graph.degree(v) == 0) out << "  " << v << ";\n";
    }
    for (auto [a, b] : graph.edges()) out << "  " << a << " -- " << b << ";\n";
    out << "}\n";
    return out.str();
}

std::string toJson(Kind kind, const topology::Graph& graph) {
    // ordered_json keeps the documented key order: kind, nodes, edges.
    nlohmann::ordered_json json;
    json["kind"] = topology::kindName(kind);
    json["nodes"] = graph.nodeCount();
    json["edges"] = nlohmann::ordered_json::array();
    for (auto [a, b] : graph.edges()) json["edges"].push_back({a, b});
    return json.dump() + "\n";
}

void printMetrics(Kind kind, const topology::Graph& graph) {
    const topology::Metrics m = topology::computeMetrics(graph);
    int radius = m.nodes > 0 ? m.eccentricity[0] : 0;
    double meanEccentricity = 0.0;
    for (int e : m.eccentricity) {
        radius = std::min(radius, e);
        meanEccentricity += e;
    }
    if (m.nodes > 0) meanEccentricity /= m.nodes;
    int centre = 0;
    for (int e : m.eccentricity) centre += e == radius ? 1 : 0;

    std::cout << "topology          " << topology::kindName(kind) << "\n"
              << "nodes             " << m.nodes << "\n"
              << "links             " << m.links << "\n"
              << "diameter          " << m.diameter << "\n"
              << "average distance  " << formatFixed(m.averageDistance, 4) << "  (total "
              << m.totalDistance << " hops over " << static_cast<long long>(m.nodes) * m.nodes
              << " ordered pairs, self-pairs included)\n"
              << "eccentricity      min " << radius << " (radius, " << centre
              << " centre nodes), mean " << formatFixed(meanEccentricity, 2) << ", max "
              << m.diameter << "\n"
              << "degree histogram ";
    for (std::size_t d = 0; d < m.degreeHistogram.size(); ++d) {
        if (m.degreeHistogram[d] > 0) std::cout << " " << d << ":" << m.degreeHistogram[d];
    }
    std::cout << "  (links: nodes)\n";
    if (kind == Kind::kAmp) {
        const topology::MooreBound bound = topology::mooreBound(m.nodes);
        std::cout << "lower bound       diameter " << bound.diameter << ", average distance "
                  << formatFixed(bound.averageDistance, 4) << " (total " << bound.totalDistance
                  << "; Moore-type: at most 4, 12, 36, ... nodes at distance 1, 2, 3, ...)\n";
    }
}

void printCsvHeader() { std::cout << "topology,nodes,diameter,avg_distance\n"; }

void printCsvRow(Kind kind, int nodes, int diameter, double average) {
    std::cout << topology::kindName(kind) << "," << nodes << "," << diameter << ","
              << formatFixed(average, 4) << "\n";
}

void printTables(bool csv) {
    const auto entries = topology::computePaperTables();
    if (csv) {
        printCsvHeader();
        for (const auto& e : entries) {
            if (e.nodes) printCsvRow(e.kind, *e.nodes, e.diameter, e.averageDistance);
        }
        return;
    }
    constexpr int kLabelWidth = 14;
    constexpr int kCellWidth = 12;
    auto pad = [](const std::string& text, int width) {
        return std::string(
                   static_cast<std::size_t>(std::max(0, width - static_cast<int>(text.size()))),
                   ' ') +
               text;
    };
    bool cubeSubstituted = false;
    for (const auto metric : {topology::Metric::kDiameter, topology::Metric::kAverage}) {
        const bool diameter = metric == topology::Metric::kDiameter;
        std::cout << (diameter ? "Table 1: diameter" : "Table 2: average distance")
                  << " (computed; [x]: the seed printed x)\n";
        std::cout << std::string("topology") + std::string(kLabelWidth - 8, ' ');
        for (int n : topology::kPaperSizes) std::cout << pad(std::to_string(n), kCellWidth);
        std::cout << "\n";
        for (std::size_t i = 0; i < entries.size(); ++i) {
            const auto& e = entries[i];
            if (i % topology::kPaperSizes.size() == 0) {
                const std::string name(topology::kindName(e.kind));
                std::cout << name
                          << std::string(static_cast<std::size_t>(kLabelWidth) - name.size(), ' ');
            }
            std::string cell = "-";
            if (e.nodes) {
                cell = diameter ? std::to_string(e.diameter) : formatFixed(e.averageDistance, 3);
                if (*e.nodes != e.columnNodes) {
                    cell += "^";
                    cubeSubstituted = true;
                }
            }
            const bool differs = diameter ? e.diameterDiffers : e.averageDiffers;
            if (differs) {
                const bool given = e.paperDiameter != topology::kNotGiven;
                cell += "[" +
                        (given ? (diameter ? std::to_string(e.paperDiameter)
                                           : formatFixed(e.paperAverage, 2))
                               : std::string("-")) +
                        "]";
            }
            std::cout << ' ' << pad(cell, kCellWidth - 1);
            if ((i + 1) % topology::kPaperSizes.size() == 0) std::cout << "\n";
        }
        std::cout << "\n";
    }
    if (cubeSubstituted) std::cout << "^ the 64-node hypercube, which the seed shows at 63\n";
    std::cout
        << "amp: computed by the degree-4 search; a bracket there is where it beats the seed\n";
    std::cout << "Entries the standard definitions do not reproduce (docs/topology.md):\n";
    for (const auto& d : topology::kPaperDiscrepancies) {
        std::cout << "  " << topology::kindName(d.kind) << " " << d.columnNodes << " "
                  << (d.metric == topology::Metric::kDiameter ? "diameter" : "average") << ": "
                  << d.reason << "\n";
    }
}

int runTopology(const TopologyOptions& o) {
    if (o.table) {
        if (!o.kind.empty() || !o.nodes.empty() || !o.dotPath.empty() || !o.jsonPath.empty()) {
            return badInput(
                "--table prints the fixed tables; it takes no --kind, --nodes, "
                "--dot or --json");
        }
        printTables(o.csv);
        return kExitOk;
    }
    if (o.kind.empty() || o.nodes.empty()) {
        return badInput("give --kind KIND --nodes N (or --table); KIND is one of " +
                        topology::kindNameList());
    }
    const auto kind = topology::parseKind(o.kind);
    if (!kind) {
        return badInput("unknown --kind '" + o.kind + "'; expected one of " +
                        topology::kindNameList());
    }
    const auto nodes = parseInt(o.nodes);
    if (!nodes) return badInput("--nodes '" + o.nodes + "' is not an integer");
    if (auto reason = topology::unavailableReason(*kind, *nodes)) {
        return badInput("--kind " + o.kind + " --nodes " + o.nodes + ": " + *reason);
    }

    const topology::Graph graph = topology::generate(*kind, *nodes);
    // Files first: a bad path then fails before anything lands on stdout.
    if (!o.dotPath.empty()) {
        if (auto error = writeAtomically("--dot", o.dotPath, toDot(*kind, graph))) {
            return badInput(*error);
        }
    }
    if (!o.jsonPath.empty()) {
        if (auto error = writeAtomically("--json", o.jsonPath, toJson(*kind, graph))) {
            return badInput(*error);
        }
    }
    if (o.csv) {
        const topology::Metrics m = topology::computeMetrics(graph);
        printCsvHeader();
        printCsvRow(*kind, m.nodes, m.diameter, m.averageDistance);
    } else {
        printMetrics(*kind, graph);
    }
    return kExitOk;
}

}  // namespace

std::function<int()> addTopologyCommand(CLI::App& app) {
    // Shared with the returned action: CLI11 writes into it during parse, the action reads it.
    auto options = std::make_shared<TopologyOptions>();
    CLI::App* sub = app.add_subcommand(
        "topology", "Processor networks: metrics, AMP construction, the seed's Tables 1 and 2");
    sub->add_option("--kind", options->kind, "Configuration: " + topology::kindNameList())
        ->type_name("KIND");
    sub->add_option("--nodes", options->nodes, "Number of processors")->type_name("N");
    sub->add_option("--dot", options->dotPath, "Also write the graph as Graphviz DOT")
        ->type_name("FILE");
    sub->add_option("--json", options->jsonPath,
                    "Also write the graph as {\"kind\", \"nodes\", \"edges\": [[a, b], ...]}")
        ->type_name("FILE");
    sub->add_flag("--table", options->table,
                  "Print Tables 1 (diameter) and 2 (average distance), computed, at N = 8, 13, "
                  "16, 23, 32, 42, 53, 63");
    sub->add_flag("--csv", options->csv, "Print topology,nodes,diameter,avg_distance rows instead");
    return [options] { return runTopology(*options); };
}

}  // namespace fracvol::cli
