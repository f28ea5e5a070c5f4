#include "tools/topology_command.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>
#include <system_error>

#include "host/common/atomic_file.h"
#include "host/common/error.h"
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
                  << " (computed; [x]: the paper printed x)\n";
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
    if (cubeSubstituted) std::cout << "^ the 64-node hypercube, which the paper shows at 63\n";
    std::cout
        << "amp: computed by the degree-4 search; a bracket there is where it beats the paper\n";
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

    // Every output path is checked before the search (which takes a while for large AMP
    // networks), and the files are written all or none before anything lands on stdout.
    std::vector<std::pair<std::string, std::string>> outputs;  // option, path
    if (!o.dotPath.empty()) outputs.emplace_back("--dot", o.dotPath);
    if (!o.jsonPath.empty()) outputs.emplace_back("--json", o.jsonPath);
    try {
        if (outputs.size() == 2 && sameOutputFile(o.dotPath, o.jsonPath))
            return badInput("--json " + quotedPath(o.jsonPath) + ": the same file as --dot " + quotedPath(o.dotPath));
        for (const auto& [option, path] : outputs) checkCanCreateBeside(path, option);
    } catch (const InputError& e) {
        return badInput(e.what());
    }
    const topology::Graph graph = topology::generate(*kind, *nodes);
    std::vector<TextOutput> files;
    if (!o.dotPath.empty()) files.push_back({o.dotPath, "--dot", toDot(*kind, graph)});
    if (!o.jsonPath.empty()) files.push_back({o.jsonPath, "--json", toJson(*kind, graph)});
    try {
        writeTextFilesTogether(files);
    } catch (const InputError& e) {
        return badInput(e.what());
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
        "topology", "Processor networks: metrics, AMP construction, and Tables 1-2 of the \"Fractal Volumes\" "
                    "paper (after Chalmers 1991)");
    sub->add_option("--kind", options->kind, "Configuration: " + topology::kindNameList())
        ->type_name("KIND");
    sub->add_option("--nodes", options->nodes, "Number of processors")->type_name("N");
    sub->add_option("--dot", options->dotPath, "Also write the graph as Graphviz DOT")
        ->type_name("FILE");
    sub->add_option("--json", options->jsonPath,
                    "Also write the graph as {\"kind\", \"nodes\", \"edges\": [[a, b], ...]}")
        ->type_name("FILE");
    sub->add_flag("--table", options->table,
                  "Print the paper's Tables 1 (diameter) and 2 (average distance), computed, at N = 8, 13, "
                  "16, 23, 32, 42, 53, 63");
    sub->add_flag("--csv", options->csv, "Print topology,nodes,diameter,avg_distance rows instead");
    return [options] { return runTopology(*options); };
}

}  // namespace fracvol::cli
