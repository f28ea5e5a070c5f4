// `fracvol simulate` end to end: its CSV parsed back, its determinism, its agreement with what
// `fracvol render --stats-json` reports for the same configuration, and its refusals.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "tests/test_support.h"

namespace fs = std::filesystem;

namespace {

struct RunResult {
    int code = -1;
    std::string out;  // stdout
    std::string err;  // stderr
};

using fracvol::test::readFile;

std::vector<std::string> split(const std::string& text, char sep) {
    std::vector<std::string> parts;
    std::string part;
    std::istringstream in(text);
    while (std::getline(in, part, sep)) parts.push_back(part);
    return parts;
}

// The scene of every run here: small, so a recording render takes well under a second.
const std::string kSmall = "--set lattice.dims=[48,48,48] --width 64 --height 64";
const std::string kScene = kSmall + " --tile 16";
const std::string kGrid = kScene + " --nodes 2,4 --topology amp,ring --schedule static,dynamic";
const std::vector<std::string> kColumns = {"nodes",      "topology", "schedule", "makespan_s", "efficiency", "imbalance",
                                           "comm_share", "messages", "bytes",    "hop_bytes",  "hits",       "misses",
                                           "tiles_start_s", "tile_efficiency", "tile_imbalance"};

class SimulateCliTest : public ::testing::Test {
protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("fracvol_simulate_" + std::to_string(getpid()) + "_" +
                                            ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }
    std::string path(const std::string& name) const { return (dir_ / name).string(); }

    // `fracvol ARGS` with stdout and stderr kept apart.
    RunResult run(const std::string& args) const {
        const fracvol::test::CommandResult c =
            fracvol::test::runCommand("'" + std::string(FRACVOL_BINARY) + "' " + args, path("stderr.txt"));
        return {c.code, c.out, c.err};
    }

    // Refused with exit code 2, before any render, by one message naming `culprit`.
    void expectRefused(const std::string& args, const std::string& culprit) const {
        const RunResult r = run("simulate " + kSmall + " --csv " + args);
        EXPECT_EQ(r.code, 2) << args << "\n" << r.err;
        EXPECT_NE(r.err.find(culprit), std::string::npos) << "message should name " << culprit << ": " << r.err;
        EXPECT_TRUE(r.out.empty()) << args << ": " << r.out;
        EXPECT_EQ(r.err.find("terminate called"), std::string::npos) << r.err;
    }

    fs::path dir_;
};

// Header + rows, each split at the commas.
std::vector<std::vector<std::string>> parseCsv(const std::string& text) {
    std::vector<std::vector<std::string>> rows;
    for (const std::string& line : split(text, '\n'))
        if (!line.empty()) rows.push_back(split(line, ','));
    return rows;
}

TEST_F(SimulateCliTest, CsvHasOneRowPerCombinationInOrder) {
    const RunResult r = run("simulate " + kGrid + " --csv -q");
    ASSERT_EQ(r.code, 0) << r.err;
    const auto rows = parseCsv(r.out);
    ASSERT_EQ(rows.size(), 1u + 2 * 2 * 2) << r.out;
    EXPECT_EQ(rows[0], kColumns);
    std::size_t i = 1;
    for (const char* nodes : {"2", "4"})
        for (const char* topo : {"amp", "ring"})
            for (const char* sched : {"static", "dynamic"}) {
                ASSERT_EQ(rows[i].size(), kColumns.size()) << "row " << i << ": " << r.out;
                EXPECT_EQ(rows[i][0], nodes);
                EXPECT_EQ(rows[i][1], topo);
                EXPECT_EQ(rows[i][2], sched);
                const double efficiency = std::stod(rows[i][4]);
                EXPECT_GT(efficiency, 0.0) << r.out;
                EXPECT_LE(efficiency, 1.0 + 1e-12) << r.out;
                EXPECT_GT(std::stoull(rows[i][7]), 0u) << "messages";
                ++i;
            }
}

TEST_F(SimulateCliTest, TableNamesThePaperAndSaysWhyACombinationIsMissing) {
    const RunResult r = run("simulate " + kScene + " --nodes 3,4 --topology hypercube,ring --schedule dynamic -q");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("Fractal Volumes"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("work costs"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("unavailable: hypercube needs a power-of-two node count"), std::string::npos) << r.out;
    // the same grid as CSV leaves the missing one out
    const RunResult csv = run("simulate " + kScene + " --nodes 3,4 --topology hypercube,ring --schedule dynamic --csv");
    ASSERT_EQ(csv.code, 0) << csv.err;
    EXPECT_EQ(parseCsv(csv.out).size(), 1u + 3) << csv.out;
    EXPECT_NE(csv.err.find("skipped hypercube dynamic with 3 nodes"), std::string::npos) << csv.err;
}

TEST_F(SimulateCliTest, SameInvocationGivesIdenticalCsv) {
    const RunResult a = run("simulate " + kGrid + " --csv -q");
    const RunResult b = run("simulate " + kGrid + " --csv -q");
    ASSERT_EQ(a.code, 0) << a.err;
    ASSERT_EQ(b.code, 0) << b.err;
    EXPECT_EQ(a.out, b.out);
}

// simulateOnNodes replays the recorded frame exactly as renderOnNodes runs it: a row of the table
// is what a render with that configuration reports.
TEST_F(SimulateCliTest, RowsAgreeWithRenderStatsJson) {
    const RunResult sim = run("simulate " + kGrid + " --csv -q");
    ASSERT_EQ(sim.code, 0) << sim.err;
    const auto rows = parseCsv(sim.out);
    ASSERT_EQ(rows.size(), 9u) << sim.out;
    const auto near = [](double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(std::abs(a), std::abs(b)); };
    for (const std::size_t i : {std::size_t(1), std::size_t(4), std::size_t(8)}) {  // 2 amp static, 2 ring dynamic, 4 ring dynamic
        const auto& row = rows[i];
        const std::string json = path("stats_" + std::to_string(i) + ".json");
        const RunResult render = run("render " + kScene + " --nodes " + row[0] + " --topology " + row[1] +
                                     " --schedule " + row[2] + " -q -o " + path("r.png") + " --stats-json " + json);
        ASSERT_EQ(render.code, 0) << render.err;
        const auto j = nlohmann::json::parse(readFile(json));
        const std::string what = row[0] + " " + row[1] + " " + row[2];
        EXPECT_EQ(std::stoull(row[7]), j["messages"].get<std::uint64_t>()) << what;
        EXPECT_EQ(std::stoull(row[8]), j["message_bytes"].get<std::uint64_t>()) << what;
        EXPECT_EQ(std::stoull(row[9]), j["hop_bytes"].get<std::uint64_t>()) << what;
        std::uint64_t hits = 0, misses = 0;
        for (const auto& n : j["per_node"]) {
            hits += n["hits"].get<std::uint64_t>();
            misses += n["misses"].get<std::uint64_t>();
        }
        EXPECT_EQ(std::stoull(row[10]), hits) << what;
        EXPECT_EQ(std::stoull(row[11]), misses) << what;
        const auto& s = j["simulated"];
        EXPECT_TRUE(near(std::stod(row[3]), s["makespan_s"].get<double>())) << what << ": " << row[3] << " vs " << s;
        EXPECT_TRUE(near(std::stod(row[4]), s["efficiency"].get<double>())) << what << ": " << row[4] << " vs " << s;
        EXPECT_TRUE(near(std::stod(row[5]), s["imbalance"].get<double>())) << what << ": " << row[5] << " vs " << s;
        EXPECT_TRUE(near(std::stod(row[6]), s["communication_share"].get<double>())) << what << ": " << row[6];
    }
}

TEST_F(SimulateCliTest, BadListsAndNumbersAreRefusedNamingOptionAndElement) {
    expectRefused("--nodes 4,x", "--nodes 'x'");
    expectRefused("--nodes 0", "--nodes '0'");
    expectRefused("--nodes 4,,8", "--nodes '4,,8'");
    expectRefused("--topology amp,foo", "--topology 'foo'");
    expectRefused("--schedule bar", "--schedule 'bar'");
    expectRefused("--tile 0", "--tile '0'");
    expectRefused("--network modem", "--network 'modem'");
    expectRefused("--cache-mb -1", "--cache-mb '-1'");
}

}  // namespace
