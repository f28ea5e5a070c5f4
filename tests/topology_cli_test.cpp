// `fracvol topology` end to end: the files and reports it writes, parsed back and compared with
// the topology library in this process; the AMP graph built by separate processes; refusals.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "topology/amp.h"
#include "topology/generators.h"
#include "topology/graph.h"
#include "topology/metrics.h"
#include "topology/paper_tables.h"
#include "topology/table.h"

namespace fs = std::filesystem;
namespace topo = fracvol::topology;

namespace {

using EdgeSet = std::set<std::pair<int, int>>;

struct RunResult {
    int code = -1;
    std::string out;  // stdout
    std::string err;  // stderr
};

std::string readFile(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
}

std::string quoted(const std::string& text) { return "'" + text + "'"; }

// Runs `fracvol topology ARGS` with stdout and stderr kept apart. `env` ("NAME=value ...") goes
// in front of the command.
class Process {
public:
    Process(const std::string& args, const fs::path& errPath, const std::string& env = "") : errPath_(errPath) {
        const std::string cmd = (env.empty() ? "" : "env " + env + " ") + quoted(FRACVOL_BINARY) + " topology " + args +
                                " 2>" + quoted(errPath.string());
        pipe_ = popen(cmd.c_str(), "r");
    }
    RunResult wait() {
        RunResult r;
        if (pipe_ == nullptr) return r;
        char buf[4096];
        while (std::size_t n = fread(buf, 1, sizeof buf, pipe_)) r.out.append(buf, n);
        const int status = pclose(pipe_);
        pipe_ = nullptr;
        r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        r.err = readFile(errPath_);
        return r;
    }
    ~Process() {
        if (pipe_ != nullptr) pclose(pipe_);
    }
    Process(const Process&) = delete;
    Process& operator=(const Process&) = delete;

private:
    fs::path errPath_;
    FILE* pipe_ = nullptr;
};

class TopologyCli : public ::testing::Test {
protected:
    void SetUp() override {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        std::string name = std::string(info->test_suite_name()) + "_" + info->name();
        std::replace(name.begin(), name.end(), '/', '_');
        dir_ = fs::temp_directory_path() / ("fracvol_topology_cli_" + std::to_string(getpid()) + "_" + name);
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }
    std::string path(const std::string& name) const { return (dir_ / name).string(); }
    RunResult run(const std::string& args, const std::string& env = "") {
        return Process(args, dir_ / ("stderr" + std::to_string(runs_++)), env).wait();
    }
    fs::path dir_;
    int runs_ = 0;
};

EdgeSet edgeSet(const topo::Graph& g) {
    const auto edges = g.edges();
    return {edges.begin(), edges.end()};
}

// "" when equal, else the links one side lacks (the first few of each).
std::string edgeDifference(const EdgeSet& expected, const EdgeSet& got) {
    std::ostringstream out;
    auto list = [&](const char* what, const EdgeSet& a, const EdgeSet& b) {
        std::vector<std::pair<int, int>> only;
        std::set_difference(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(only));
        if (only.empty()) return;
        out << what << " " << only.size() << ":";
        for (std::size_t i = 0; i < std::min<std::size_t>(only.size(), 5); ++i) {
            out << " " << only[i].first << "--" << only[i].second;
        }
        out << (only.size() > 5 ? " ...; " : "; ");
    };
    list("missing", expected, got);
    list("extra", got, expected);
    return out.str();
}

struct Config {
    topo::Kind kind;
    int nodes;
};
std::string argsOf(const Config& c) {
    return "--kind " + std::string(topo::kindName(c.kind)) + " --nodes " + std::to_string(c.nodes);
}
std::string nameOf(const Config& c) { return std::string(topo::kindName(c.kind)) + " " + std::to_string(c.nodes); }

// Every kind, a few sizes, and the degenerate ones (one node, a 2-ring that is one link).
const std::vector<Config> kConfigs = {
    {topo::Kind::kAmp, 1},         {topo::Kind::kAmp, 5},          {topo::Kind::kAmp, 16}, {topo::Kind::kHypercube, 16},
    {topo::Kind::kTorus, 42},      {topo::Kind::kTernaryTree, 13}, {topo::Kind::kCcc, 24}, {topo::Kind::kMesh, 63},
    {topo::Kind::kBinaryTree, 23}, {topo::Kind::kRing, 2},         {topo::Kind::kRing, 8}, {topo::Kind::kChain, 1},
    {topo::Kind::kChain, 32},
};

// The DOT the command writes, read back strictly: `graph "NAME" {`, then lines `  v;` (a node
// with no links) or `  a -- b;`, then `}`. Anything else fails the test.
struct Dot {
    std::string name;
    std::set<int> isolated;
    EdgeSet edges;
    int edgeLines = 0;
};

int parseNode(const std::string& text) {
    if (text.empty() || text.size() > 6 || !std::all_of(text.begin(), text.end(), ::isdigit)) {
        throw std::invalid_argument("bad node id '" + text + "'");
    }
    return std::stoi(text);
}

Dot parseDot(const std::string& text) {
    Dot dot;
    std::istringstream in(text);
    std::string line;
    if (!std::getline(in, line) || line.rfind("graph \"", 0) != 0 || line.size() < 10 ||
        line.substr(line.size() - 3) != "\" {") {
        throw std::invalid_argument("bad first line '" + line + "'");
    }
    dot.name = line.substr(7, line.size() - 10);
    bool closed = false;
    while (std::getline(in, line)) {
        if (closed) throw std::invalid_argument("text after '}': '" + line + "'");
        if (line == "}") {
            closed = true;
            continue;
        }
        if (line.rfind("  ", 0) != 0 || line.back() != ';') {
            throw std::invalid_argument("bad line '" + line + "'");
        }
        const std::string body = line.substr(2, line.size() - 3);
        const auto dash = body.find(" -- ");
        if (dash == std::string::npos) {
            dot.isolated.insert(parseNode(body));
        } else {
            int a = parseNode(body.substr(0, dash));
            int b = parseNode(body.substr(dash + 4));
            if (a > b) std::swap(a, b);
            dot.edges.insert({a, b});
            ++dot.edgeLines;
        }
    }
    if (!closed) throw std::invalid_argument("no closing '}'");
    return dot;
}

// Truth: the graph topo::generate() builds in this process. The file names it "KIND_N", lists
// each link once, and lists exactly the nodes without links on their own, so node count and
// link set both come back.
TEST_F(TopologyCli, DotFileIsTheLibrarysGraph) {
    for (const Config& c : kConfigs) {
        const topo::Graph g = topo::generate(c.kind, c.nodes);
        const std::string file = path("g.dot");
        const RunResult r = run(argsOf(c) + " --dot " + quoted(file));
        ASSERT_EQ(r.code, 0) << nameOf(c) << "\n" << r.err;
        Dot dot;
        try {
            dot = parseDot(readFile(file));
        } catch (const std::exception& e) {
            FAIL() << nameOf(c) << ": " << e.what() << "\n" << readFile(file);
        }
        EXPECT_EQ(dot.name, std::string(topo::kindName(c.kind)) + "_" + std::to_string(c.nodes));
        EXPECT_EQ(dot.edgeLines, g.edgeCount()) << nameOf(c) << ": a link listed twice or missing";
        EXPECT_EQ(edgeDifference(edgeSet(g), dot.edges), "") << nameOf(c);
        std::set<int> mentioned = dot.isolated;
        std::set<int> expectedIsolated;
        for (auto [a, b] : dot.edges) mentioned.insert({a, b});
        for (int v = 0; v < g.nodeCount(); ++v) {
            if (g.degree(v) == 0) expectedIsolated.insert(v);
        }
        EXPECT_EQ(dot.isolated, expectedIsolated) << nameOf(c);
        ASSERT_FALSE(mentioned.empty()) << nameOf(c);
        EXPECT_EQ(*mentioned.begin(), 0) << nameOf(c);
        EXPECT_EQ(*mentioned.rbegin(), c.nodes - 1) << nameOf(c);
        EXPECT_EQ(static_cast<int>(mentioned.size()), c.nodes) << nameOf(c);
        for (const auto& e : fs::directory_iterator(fs::path(file).parent_path()))
            EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << nameOf(c) << ": " << e.path();
    }
}

// Truth: as above. The documented shape {"kind", "nodes", "edges": [[a, b], ...]}, each link
// once with a < b.
TEST_F(TopologyCli, JsonFileIsTheLibrarysGraph) {
    for (const Config& c : kConfigs) {
        const topo::Graph g = topo::generate(c.kind, c.nodes);
        const std::string file = path("g.json");
        const RunResult r = run(argsOf(c) + " --json " + quoted(file));
        ASSERT_EQ(r.code, 0) << nameOf(c) << "\n" << r.err;
        const std::string text = readFile(file);
        nlohmann::json json;
        try {
            json = nlohmann::json::parse(text);
            ASSERT_TRUE(json.is_object()) << text;
            EXPECT_EQ(json.size(), 3U) << nameOf(c) << ": " << text;
            EXPECT_EQ(json.at("kind").get<std::string>(), topo::kindName(c.kind));
            EXPECT_EQ(json.at("nodes").get<int>(), g.nodeCount()) << nameOf(c);
            const auto& edges = json.at("edges");
            ASSERT_TRUE(edges.is_array()) << text;
            EdgeSet got;
            int misordered = 0;
            std::string firstMisordered;
            for (const auto& e : edges) {
                ASSERT_TRUE(e.is_array() && e.size() == 2) << nameOf(c) << ": " << e.dump();
                const int a = e[0].get<int>(), b = e[1].get<int>();
                ASSERT_TRUE(a >= 0 && a < c.nodes && b >= 0 && b < c.nodes) << nameOf(c) << ": " << e.dump();
                if (a >= b && misordered++ == 0) firstMisordered = e.dump();
                got.insert({std::min(a, b), std::max(a, b)});
            }
            EXPECT_EQ(misordered, 0) << nameOf(c) << ": links not as [a, b] with a < b, the first " << firstMisordered;
            EXPECT_EQ(static_cast<int>(edges.size()), g.edgeCount()) << nameOf(c);
            EXPECT_EQ(edgeDifference(edgeSet(g), got), "") << nameOf(c);
        } catch (const nlohmann::json::exception& e) {
            FAIL() << nameOf(c) << ": " << e.what() << "\n" << text;
        }
    }
}

// The report's "label   value" lines, by label.
std::map<std::string, std::string> reportLines(const std::string& out) {
    std::map<std::string, std::string> lines;
    std::istringstream in(out);
    std::string line;
    while (std::getline(in, line)) {
        const auto gap = line.find("  ");
        if (gap == std::string::npos) continue;
        const auto value = line.find_first_not_of(' ', gap);
        lines[line.substr(0, gap)] = value == std::string::npos ? "" : line.substr(value);
    }
    return lines;
}

std::string fixed(double value, int decimals) {
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, "%.*f", decimals, value);
    return buffer;
}

// Truth: computeMetrics() and mooreBound() in this process, and for the ring and the hypercube
// values by hand (8-ring: distances 0,1,2,3,4,3,2,1 from each node, 16 per node, 128 in all;
// 4-cube: 0 + 4*1 + 6*2 + 4*3 + 1*4 = 32 per node, 512 in all).
TEST_F(TopologyCli, ReportMatchesTheLibrarysMetrics) {
    struct Case {
        Config config;
        int diameter;  // by hand, or -1
        long long total;
    };
    for (const Case& k : {Case{{topo::Kind::kRing, 8}, 4, 128}, Case{{topo::Kind::kHypercube, 16}, 4, 512},
                          Case{{topo::Kind::kMesh, 42}, -1, 0}, Case{{topo::Kind::kAmp, 23}, -1, 0},
                          Case{{topo::Kind::kChain, 1}, 0, 0}}) {
        const Config& c = k.config;
        const topo::Graph g = topo::generate(c.kind, c.nodes);
        const topo::Metrics m = topo::computeMetrics(g);
        if (k.diameter >= 0) {
            ASSERT_EQ(m.diameter, k.diameter) << nameOf(c);
            ASSERT_EQ(m.totalDistance, k.total) << nameOf(c);
        }
        const RunResult r = run(argsOf(c));
        ASSERT_EQ(r.code, 0) << nameOf(c) << "\n" << r.err;
        EXPECT_TRUE(r.err.empty()) << r.err;
        auto lines = reportLines(r.out);
        const auto nn = static_cast<long long>(c.nodes) * c.nodes;
        EXPECT_EQ(lines["topology"], topo::kindName(c.kind)) << r.out;
        EXPECT_EQ(lines["nodes"], std::to_string(c.nodes)) << r.out;
        EXPECT_EQ(lines["links"], std::to_string(g.edgeCount())) << r.out;
        EXPECT_EQ(lines["diameter"], std::to_string(m.diameter)) << r.out;
        EXPECT_EQ(lines["average distance"], fixed(m.averageDistance, 4) + "  (total " +
                                                 std::to_string(m.totalDistance) + " hops over " + std::to_string(nn) +
                                                 " ordered pairs, self-pairs included)")
            << r.out;
        const int radius = *std::min_element(m.eccentricity.begin(), m.eccentricity.end());
        double meanEcc = 0;
        int centre = 0;
        for (int e : m.eccentricity) {
            meanEcc += e;
            centre += e == radius ? 1 : 0;
        }
        meanEcc /= c.nodes;
        EXPECT_EQ(lines["eccentricity"], "min " + std::to_string(radius) + " (radius, " + std::to_string(centre) +
                                             " centre nodes), mean " + fixed(meanEcc, 2) + ", max " +
                                             std::to_string(m.diameter))
            << r.out;
        // Rebuilt from the degrees, not from Metrics::degreeHistogram.
        std::string histogram;
        std::map<int, int> byDegree;
        for (int v = 0; v < g.nodeCount(); ++v) ++byDegree[g.degree(v)];
        for (auto [d, count] : byDegree) {
            histogram += " " + std::to_string(d) + ":" + std::to_string(count);
        }
        EXPECT_NE(r.out.find("degree histogram " + histogram + "  (links: nodes)\n"), std::string::npos) << r.out;
        if (c.kind == topo::Kind::kAmp) {
            const topo::MooreBound b = topo::mooreBound(c.nodes);
            EXPECT_EQ(lines["lower bound"].rfind("diameter " + std::to_string(b.diameter) + ", average distance " +
                                                     fixed(b.averageDistance, 4) + " (total " +
                                                     std::to_string(b.totalDistance) + ";",
                                                 0),
                      0U)
                << r.out;
        } else {
            EXPECT_EQ(lines.count("lower bound"), 0U) << r.out;
        }
    }
}

std::vector<std::string> splitLines(const std::string& text) {
    std::vector<std::string> lines;
    std::istringstream in(text);
    std::string line;
    while (std::getline(in, line)) lines.push_back(line);
    return lines;
}

std::vector<std::string> splitCsv(const std::string& line) {
    std::vector<std::string> fields;
    std::istringstream in(line);
    std::string field;
    while (std::getline(in, field, ',')) fields.push_back(field);
    return fields;
}

// Truth: computeMetrics() in this process. Exactly a header and one row; the average to four
// decimals.
TEST_F(TopologyCli, CsvRowMatchesTheLibrarysMetrics) {
    for (const Config& c : {Config{topo::Kind::kTorus, 32}, Config{topo::Kind::kCcc, 64}, Config{topo::Kind::kAmp, 13},
                            Config{topo::Kind::kRing, 8}}) {
        const topo::Metrics m = topo::computeMetrics(topo::generate(c.kind, c.nodes));
        const RunResult r = run(argsOf(c) + " --csv");
        ASSERT_EQ(r.code, 0) << nameOf(c) << "\n" << r.err;
        const auto lines = splitLines(r.out);
        ASSERT_EQ(lines.size(), 2U) << r.out;
        EXPECT_EQ(lines[0], "topology,nodes,diameter,avg_distance");
        const auto f = splitCsv(lines[1]);
        ASSERT_EQ(f.size(), 4U) << lines[1];
        EXPECT_EQ(f[0], topo::kindName(c.kind)) << lines[1];
        EXPECT_EQ(f[1], std::to_string(c.nodes)) << lines[1];
        EXPECT_EQ(f[2], std::to_string(m.diameter)) << lines[1];
        EXPECT_NEAR(std::stod(f[3]), m.averageDistance, 0.5e-4 + 1e-12) << lines[1];
        EXPECT_EQ(f[3], fixed(m.averageDistance, 4)) << lines[1];
    }
}

// The table's rows without the AMP row, whose eight searches would double the test's time; the
// AMP entries are checked for the sizes that search fast, and against the paper and the bound for
// the rest.
const std::vector<topo::Kind> kNonAmpKinds = [] {
    std::vector<topo::Kind> kinds;
    for (topo::Kind k : topo::allKinds()) {
        if (k != topo::Kind::kAmp) kinds.push_back(k);
    }
    return kinds;
}();
constexpr int kAmpCheckedUpTo = 23;

// What the tables should show, from the library: every non-AMP entry, and the AMP metrics for the
// sizes up to kAmpCheckedUpTo (searched here while the command searches its own).
struct LibraryTables {
    std::vector<topo::TableEntry> entries;
    std::map<int, topo::Metrics> amp;
};
LibraryTables libraryTables() {
    LibraryTables t{topo::computePaperTables(kNonAmpKinds), {}};
    for (int n : topo::kPaperSizes) {
        if (n <= kAmpCheckedUpTo) t.amp[n] = topo::computeMetrics(topo::searchAmp(n));
    }
    return t;
}

// Truth: computePaperTables() for every row but AMP, computeMetrics(searchAmp(N)) for AMP up to
// kAmpCheckedUpTo nodes, and for all AMP sizes the paper's diameter (never exceeded) and the
// Moore-type bound (never beaten). One row per existing configuration, in table order.
TEST_F(TopologyCli, TableCsvMatchesTheLibrary) {
    // The command's AMP searches run while this process computes its own.
    Process command("--table --csv", dir_ / "table.err");
    auto [entries, amp] = libraryTables();
    const RunResult r = command.wait();
    ASSERT_EQ(r.code, 0) << r.err;
    const auto lines = splitLines(r.out);
    ASSERT_FALSE(lines.empty());
    EXPECT_EQ(lines[0], "topology,nodes,diameter,avg_distance");
    std::vector<std::vector<std::string>> rows;
    for (std::size_t i = 1; i < lines.size(); ++i) rows.push_back(splitCsv(lines[i]));
    // The AMP row: all eight sizes exist.
    ASSERT_GE(rows.size(), topo::kPaperSizes.size()) << r.out;
    for (std::size_t c = 0; c < topo::kPaperSizes.size(); ++c) {
        const auto& f = rows[c];
        const int n = topo::kPaperSizes[c];
        ASSERT_EQ(f.size(), 4U) << lines[c + 1];
        EXPECT_EQ(f[0], "amp");
        EXPECT_EQ(f[1], std::to_string(n));
        const int diameter = std::stoi(f[2]);
        EXPECT_LE(diameter, topo::kPaperTables[0].diameter[c]) << lines[c + 1];
        EXPECT_GE(diameter, topo::mooreBound(n).diameter) << lines[c + 1];
        EXPECT_GE(std::stod(f[3]) + 1e-4, topo::mooreBound(n).averageDistance) << lines[c + 1];
        if (n <= kAmpCheckedUpTo) {
            const topo::Metrics& m = amp[n];
            EXPECT_EQ(f[2], std::to_string(m.diameter)) << lines[c + 1];
            EXPECT_EQ(f[3], fixed(m.averageDistance, 4)) << lines[c + 1];
        }
    }
    std::size_t row = topo::kPaperSizes.size();
    for (const auto& e : entries) {
        if (!e.nodes) continue;
        ASSERT_LT(row, rows.size()) << "missing " << topo::kindName(e.kind) << " " << *e.nodes;
        const auto& f = rows[row];
        const std::string& line = lines[row + 1];
        ++row;
        ASSERT_EQ(f.size(), 4U) << line;
        EXPECT_EQ(f[0], topo::kindName(e.kind)) << line;
        EXPECT_EQ(f[1], std::to_string(*e.nodes)) << line;
        EXPECT_EQ(f[2], std::to_string(e.diameter)) << line;
        EXPECT_EQ(f[3], fixed(e.averageDistance, 4)) << line;
    }
    EXPECT_EQ(row, rows.size()) << "extra rows:\n" << r.out;
}

// One cell of the printed tables: "-" or a value, "^" where the 64-node hypercube stands in the
// 63 column, "[x]" where the computed value differs from the paper's x.
struct Cell {
    std::string value;
    bool substituted = false;
    std::string paper;  // empty: no bracket
};

Cell parseCell(const std::string& text) {
    Cell cell;
    std::string rest = text;
    if (const auto open = rest.find('['); open != std::string::npos) {
        if (rest.back() != ']') throw std::invalid_argument("bad cell '" + text + "'");
        cell.paper = rest.substr(open + 1, rest.size() - open - 2);
        rest = rest.substr(0, open);
    }
    if (!rest.empty() && rest.back() == '^') {
        cell.substituted = true;
        rest.pop_back();
    }
    cell.value = rest;
    return cell;
}

// Truth: as the CSV test, and the paper's printed values (paper_tables.h) for the brackets: a
// bracket appears exactly where the library says the computed value differs, and shows the
// paper's value.
TEST_F(TopologyCli, PrintedTablesMatchTheLibrary) {
    Process command("--table", dir_ / "table.err");
    auto [entries, amp] = libraryTables();
    const RunResult r = command.wait();
    ASSERT_EQ(r.code, 0) << r.err;
    const auto lines = splitLines(r.out);
    // Rows by table and kind name: the cells after the label.
    std::map<std::pair<int, std::string>, std::vector<std::string>> cells;
    int table = 0;
    for (const auto& line : lines) {
        if (line.rfind("Table 1:", 0) == 0) table = 1;
        if (line.rfind("Table 2:", 0) == 0) table = 2;
        if (line.empty()) table = 0;
        if (table == 0 || line.rfind("Table", 0) == 0) continue;
        std::istringstream in(line);
        std::string label, cell;
        in >> label;
        std::vector<std::string> row;
        while (in >> cell) row.push_back(cell);
        cells[{table, label}] = row;
    }
    std::vector<std::string> header;
    for (int n : topo::kPaperSizes) header.push_back(std::to_string(n));
    EXPECT_EQ(cells[std::make_pair(1, std::string("topology"))], header) << r.out;
    EXPECT_EQ(cells[std::make_pair(2, std::string("topology"))], header) << r.out;
    EXPECT_EQ(cells.size(), 2 * (topo::kPaperTables.size() + 1)) << r.out;

    auto check = [&](topo::Kind kind, std::size_t c, int diameter, double average, const std::optional<int>& nodes,
                     bool diameterDiffers, bool averageDiffers) {
        const std::string name(topo::kindName(kind));
        const std::string where = name + " column " + std::to_string(topo::kPaperSizes[c]);
        const auto& row = *std::find_if(topo::kPaperTables.begin(), topo::kPaperTables.end(),
                                        [&](const topo::PaperRow& p) { return p.kind == kind; });
        for (int t : {1, 2}) {
            const auto& printed = cells[{t, name}];
            ASSERT_EQ(printed.size(), topo::kPaperSizes.size()) << where << "\n" << r.out;
            const Cell cell = parseCell(printed[c]);
            const bool isDiameter = t == 1;
            const std::string expected = !nodes ? "-" : isDiameter ? std::to_string(diameter) : fixed(average, 3);
            EXPECT_EQ(cell.value, expected) << where << " table " << t << ": " << printed[c];
            EXPECT_EQ(cell.substituted, nodes && *nodes != topo::kPaperSizes[c]) << where;
            const bool differs = isDiameter ? diameterDiffers : averageDiffers;
            std::string paper;
            if (differs) {
                paper = row.diameter[c] == topo::kNotGiven ? "-"
                        : isDiameter                       ? std::to_string(row.diameter[c])
                                                           : fixed(row.average[c], 2);
            }
            EXPECT_EQ(cell.paper, paper) << where << " table " << t << ": " << printed[c];
        }
    };
    for (const auto& e : entries) {
        const auto c = static_cast<std::size_t>(
            std::find(topo::kPaperSizes.begin(), topo::kPaperSizes.end(), e.columnNodes) - topo::kPaperSizes.begin());
        check(e.kind, c, e.diameter, e.averageDistance, e.nodes, e.diameterDiffers, e.averageDiffers);
    }
    for (std::size_t c = 0; c < topo::kPaperSizes.size(); ++c) {
        const int n = topo::kPaperSizes[c];
        if (n > kAmpCheckedUpTo) continue;
        const topo::Metrics& m = amp[n];
        const auto& row = topo::kPaperTables[0];
        check(topo::Kind::kAmp, c, m.diameter, m.averageDistance, n, m.diameter != row.diameter[c],
              std::abs(m.averageDistance - row.average[c]) > topo::kPaperAverageTolerance);
    }
}

// Separate processes build the same AMP graph: the command run twice at once (the second time
// with malloc filling fresh and freed memory with a pattern, so a read of uninitialised heap
// memory, or anything else that differs between processes, shows), compared byte for byte, whole
// edge lists; up to kAmpInProcessUpTo nodes also against the library in this process. (Above it
// a third search would cost a third more time under ASan, where one N = 64 search takes seconds.)
constexpr int kAmpInProcessUpTo = 42;

class AmpAcrossProcesses : public TopologyCli, public ::testing::WithParamInterface<int> {};

TEST_P(AmpAcrossProcesses, SameEdgeListInEveryProcess) {
    const int n = GetParam();
    const std::string args = "--kind amp --nodes " + std::to_string(n) + " --csv --json ";
    Process first(args + quoted(path("first.json")), dir_ / "first.err");
    Process second(args + quoted(path("second.json")), dir_ / "second.err", "MALLOC_PERTURB_=165");
    const RunResult a = first.wait();
    const RunResult b = second.wait();
    ASSERT_EQ(a.code, 0) << a.err;
    ASSERT_EQ(b.code, 0) << b.err;
    const std::string textA = readFile(path("first.json"));
    const std::string textB = readFile(path("second.json"));
    ASSERT_FALSE(textA.empty()) << "N=" << n;
    auto edgesOf = [](const std::string& text) {
        EdgeSet edges;
        const auto json = nlohmann::json::parse(text);
        for (const auto& e : json.at("edges")) {
            const int x = e[0].get<int>(), y = e[1].get<int>();
            edges.insert({std::min(x, y), std::max(x, y)});
        }
        return edges;
    };
    const EdgeSet edgesA = edgesOf(textA);
    if (textA != textB) {
        ADD_FAILURE() << "N=" << n << ": two processes wrote different files; links of the second against the first: "
                      << edgeDifference(edgesA, edgesOf(textB));
    }
    EXPECT_EQ(a.out, b.out);
    if (n <= kAmpInProcessUpTo) {
        EXPECT_EQ(edgeDifference(edgeSet(topo::searchAmp(n)), edgesA), "")
            << "N=" << n << ": this process built another graph";
    }
    // The search's promise at these sizes: 4-regular and connected.
    topo::Graph g(n);
    for (auto [x, y] : edgesA) g.addEdge(x, y);
    for (int v = 0; v < n; ++v) EXPECT_EQ(g.degree(v), 4) << "N=" << n << " node " << v;
    EXPECT_TRUE(topo::isConnected(g)) << "N=" << n;
}

// 63 is the tables' largest size, 64 the largest one-word search.
INSTANTIATE_TEST_SUITE_P(TopologyCli, AmpAcrossProcesses, ::testing::Values(8, 23, 42, 63, 64));

// Refusals: exit code 2, a message on stderr that names the bad value, nothing on stdout, no
// file written (nor its temporary), no uncaught exception.
TEST_F(TopologyCli, BadArgumentsExitTwoNamingTheCulprit) {
    const std::string dot = path("refused.dot");
    const std::string missingDir = path("no/such/dir/g.dot");
    struct Case {
        std::string args;
        std::string culprit;
    };
    const std::vector<Case> cases = {
        {"--kind torus2d --nodes 8", "'torus2d'"},
        {"--kind Ring --nodes 8", "'Ring'"},
        {"--kind ring --nodes abc", "'abc'"},
        {"--kind ring --nodes 8x", "'8x'"},
        {"--kind ring --nodes 2.5", "'2.5'"},
        {"--kind ring --nodes=-3", "got -3"},
        {"--kind ring --nodes 0", "got 0"},
        {"--kind hypercube --nodes 12", "power-of-two node count (1, 2, 4, 8, 16, ...), got 12"},
        {"--kind mesh --nodes 13", "got 13"},
        {"--kind ccc --nodes 16", "got 16"},
        {"--kind amp --nodes 257", "at most 256 nodes, got 257"},
        {"--kind chain --nodes 4097", "at most 4096 nodes, got 4097"},
        {"--kind ring", "--nodes"},
        {"--nodes 8", "--kind"},
        {"--table --kind ring", "--kind"},
        {"--table --dot " + quoted(dot), "--dot"},
        {"--kind hypercube --nodes 12 --dot " + quoted(dot), "got 12"},
        {"--kind ring --nodes 8 --dot " + quoted(missingDir), missingDir},
        {"--kind ring --nodes 8 --json " + quoted(missingDir), missingDir},
        {"--kind ring --nodes 8 --bogus", "--bogus"},
    };
    for (const Case& c : cases) {
        const RunResult r = run(c.args);
        EXPECT_EQ(r.code, 2) << c.args << "\n" << r.err;
        EXPECT_NE(r.err.find(c.culprit), std::string::npos)
            << c.args << ": the message should name '" << c.culprit << "': " << r.err;
        EXPECT_TRUE(r.out.empty()) << c.args << ": " << r.out;
        EXPECT_EQ(r.err.find("terminate called"), std::string::npos) << c.args << ": " << r.err;
        EXPECT_FALSE(fs::exists(dot)) << c.args;
        for (const auto& e : fs::directory_iterator(fs::path(dot).parent_path()))
            EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << c.args << ": " << e.path();
        EXPECT_FALSE(fs::exists(missingDir)) << c.args;
    }
}

// Issue 17: `--dot ok --json /proc/x` left the .dot and failed; `--dot g.dot` wrote through
// whatever was at the fixed name g.dot.tmp. Now both files or neither, checked before the search,
// through the one output writer (unique O_EXCL temporaries).
TEST_F(TopologyCli, OutputsAreWrittenAllOrNoneAndNothingBesideThemIsTouched) {
    RunResult r = run("--kind amp --nodes 64 --dot " + quoted(path("ok.dot")) + " --json /proc/x/g.json");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("--json '/proc/x/g.json'"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(path("ok.dot"))) << "the --dot file was written although --json failed";
    // a link at the old fixed temporary name: neither followed nor removed
    fs::create_symlink(path("victim"), path("g.dot.tmp"));
    std::ofstream(path("g.dot")) << "old";
    r = run("--kind ring --nodes 8 --dot " + quoted(path("g.dot")));
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_FALSE(fs::exists(path("victim"))) << "wrote through the link at g.dot.tmp";
    EXPECT_TRUE(fs::is_symlink(path("g.dot.tmp")));
    EXPECT_EQ(parseDot(readFile(path("g.dot"))).name, "ring_8");
    // both outputs at one file
    r = run("--kind ring --nodes 8 --dot " + quoted(path("same")) + " --json " + quoted(dir_.string() + "/./same"));
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("the same file as --dot"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(path("same")));
}

// Users know the paper, not "the seed" (issue 17): the help and the tables name it.
TEST_F(TopologyCli, HelpAndTablesNameThePaper) {
    for (const char* args : {"--help", "--table"}) {
        const RunResult r = run(args);
        EXPECT_EQ(r.code, 0) << r.err;
        EXPECT_EQ(r.out.find("seed"), std::string::npos) << args << ":\n" << r.out;
    }
    EXPECT_NE(run("--help").out.find("\"Fractal Volumes\" paper (after Chalmers 1991)"), std::string::npos);
}

// Truth: the flags tools/topology_command.cpp defines, each listed in the help.
TEST_F(TopologyCli, HelpListsEveryFlag) {
    const RunResult r = run("--help");
    EXPECT_EQ(r.code, 0) << r.err;
    for (const char* flag : {"--kind", "--nodes", "--dot", "--json", "--table", "--csv"}) {
        EXPECT_NE(r.out.find(flag), std::string::npos) << flag << " missing from:\n" << r.out;
    }
}

}  // namespace
