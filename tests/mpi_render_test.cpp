// `mpirun -np P fracvol render --mpi` end to end (docs/mpi.md): the image byte-identical to the
// single-process render for every rank count, topology and schedule; the real messages equal to
// what the in-process nodes count for static schedules; the per-rank figures; refusals reported
// once with exit code 2; a rank killed or stopped mid-frame ends the job within a bounded time,
// naming the rank, with no process left.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/test_support.h"

namespace fs = std::filesystem;
using fracvol::test::CommandResult;
using fracvol::test::readFile;
using fracvol::test::runCommand;

namespace {

// As root (CI) OpenMPI wants --allow-run-as-root; more ranks than cores need --oversubscribe.
const std::string kMpirun = std::string(FRACVOL_MPIEXEC) + " --allow-run-as-root --oversubscribe";
// Small: a rank's whole render takes well under a second.
const std::string kScene = "--set lattice.dims=[48,48,48] --width 64 --height 64 -q";

class MpiRenderTest : public ::testing::Test {
protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("fracvol_mpi_" + std::to_string(getpid()) + "_" +
                                            ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }
    std::string path(const std::string& name) const { return (dir_ / name).string(); }

    CommandResult fracvol(const std::string& args) const {
        return runCommand("'" + std::string(FRACVOL_BINARY) + "' " + args, path("stderr.txt"));
    }
    CommandResult ranks(int p, const std::string& args, const std::string& mpirun_flags = {}) const {
        return runCommand(kMpirun + " " + mpirun_flags + " -np " + std::to_string(p) + " '" +
                              std::string(FRACVOL_BINARY) + "' render --mpi " + args,
                          path("stderr.txt"));
    }
    nlohmann::json stats(const std::string& name) const { return nlohmann::json::parse(readFile(path(name))); }

    fs::path dir_;
};

std::size_t occurrences(const std::string& text, const std::string& what) {
    std::size_t n = 0;
    for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
    return n;
}

TEST_F(MpiRenderTest, ImageIsByteIdenticalToOneProcessForEveryRankCountTopologyAndSchedule) {
    // every rank count, topology and schedule on the fractal in tiles of 16; a scanner volume (the
    // shared CT tooth, its bricks made from the file on every rank) on 3 ranks in tiles of 24
    const std::string tooth = " --volume '" + std::string(FRACVOL_SHARED_DATA) + "/ct_tooth_nrrd/tooth.nhdr'";
    for (const auto& [scene, counts] : {std::pair{kScene + " --tile 16", std::vector<int>{1, 2, 3, 4}},
                                        std::pair{kScene + tooth + " --tile 24", std::vector<int>{3}}}) {
        ASSERT_EQ(fracvol("render " + scene + " -o '" + path("one.exr") + "'").code, 0);
        const std::string one = readFile(path("one.exr"));
        ASSERT_FALSE(one.empty());
        for (int p : counts)
            for (const std::string topology : {"amp", "ring"})
                for (const std::string schedule : {"static", "dynamic"}) {
                    const std::string what = "P=" + std::to_string(p) + " " + topology + " " + schedule + ": " + scene;
                    const CommandResult r = ranks(p, scene + " --topology " + topology + " --schedule " + schedule +
                                                         " -o '" + path("ranks.exr") + "'");
                    ASSERT_EQ(r.code, 0) << what << "\n" << r.err;
                    EXPECT_TRUE(readFile(path("ranks.exr")) == one) << what << ": the image differs";
                    fs::remove(path("ranks.exr"));
                }
    }
}

TEST_F(MpiRenderTest, RoutedHopByHopOverTheTopologyTheImageIsTheSameAndRanksForward) {
    ASSERT_EQ(fracvol("render " + kScene + " -o '" + path("one.exr") + "'").code, 0);
    // 4 ranks on a ring: 0 and 2 are two hops apart, so some message passes through 1 or 3
    const CommandResult r = ranks(4, kScene + " --topology ring --route-over-topology --schedule static -o '" +
                                         path("ranks.exr") + "' --stats-json '" + path("s.json") + "'");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(readFile(path("ranks.exr")) == readFile(path("one.exr")));
    const nlohmann::json s = stats("s.json");
    EXPECT_TRUE(s["mpi"]["route_over_topology"].get<bool>());
    std::uint64_t forwarded = 0, counted = 0;
    for (const auto& rank : s["per_rank"]) forwarded += rank["messages_forwarded"].get<std::uint64_t>();
    for (const auto& node : s["per_node"]) counted += node["messages_forwarded"].get<std::uint64_t>();
    EXPECT_GT(forwarded, 0u);
    // what the ranks passed on is what the topology's routes say passes through them
    EXPECT_EQ(forwarded, counted);
}

TEST_F(MpiRenderTest, MessagesPerFrameEqualTheInProcessNodesForStaticSchedules) {
    for (int p = 2; p <= 4; ++p)
        for (const std::string schedule : {"static", "interleaved"}) {
            const std::string what = "P=" + std::to_string(p) + " " + schedule;
            const std::string config = kScene + " --tile 16 --schedule " + schedule + " --topology amp";
            ASSERT_EQ(fracvol("render " + config + " --nodes " + std::to_string(p) + " -o '" + path("a.png") +
                              "' --stats-json '" + path("nodes.json") + "'")
                          .code,
                      0);
            const CommandResult r = ranks(p, config + " -o '" + path("b.png") + "' --stats-json '" +
                                                 path("ranks.json") + "'");
            ASSERT_EQ(r.code, 0) << what << "\n" << r.err;
            const nlohmann::json nodes = stats("nodes.json"), real = stats("ranks.json");
            EXPECT_EQ(real["messages"], nodes["messages"]) << what;
            EXPECT_EQ(real["message_bytes"], nodes["message_bytes"]) << what;
            EXPECT_EQ(real["hop_bytes"], nodes["hop_bytes"]) << what;
            for (const auto& [kind, counts] : nodes["message_kinds"].items()) {
                EXPECT_EQ(real["message_kinds"][kind]["messages"], counts["messages"]) << what << " " << kind;
                EXPECT_EQ(real["message_kinds"][kind]["bytes"], counts["bytes"]) << what << " " << kind;
                // and the prediction the run makes of itself agrees
                EXPECT_EQ(real["mpi"]["predicted_message_kinds"][kind]["messages"], counts["messages"]) << what;
            }
            EXPECT_GT(real["message_kinds"]["brick-reply"]["messages"].get<int>(), 0) << what;
            for (std::size_t n = 0; n < nodes["per_node"].size(); ++n) {
                EXPECT_EQ(real["per_node"][n]["tiles"], nodes["per_node"][n]["tiles"]) << what;
                EXPECT_EQ(real["per_node"][n]["misses"], nodes["per_node"][n]["misses"]) << what;
                EXPECT_EQ(real["per_node"][n]["bytes_sent"], nodes["per_node"][n]["bytes_sent"]) << what;
            }
        }
}

TEST_F(MpiRenderTest, StatsHavePerRankFiguresThatAddUp) {
    const CommandResult r =
        ranks(3, kScene + " --tile 16 -o '" + path("a.png") + "' --stats-json '" + path("s.json") + "'");
    ASSERT_EQ(r.code, 0) << r.err;
    const nlohmann::json s = stats("s.json");
    ASSERT_EQ(s["per_rank"].size(), 3u);
    EXPECT_EQ(s["nodes"], 3);
    int tiles = 0;
    std::uint64_t fetched = 0, served = 0, samples = 0, produced = 0, sent = 0;
    for (const auto& k : s["per_rank"]) {
        tiles += k["tiles"].get<int>();
        fetched += k["bricks_fetched"].get<std::uint64_t>();
        served += k["bricks_served"].get<std::uint64_t>();
        samples += k["samples"].get<std::uint64_t>();
        produced += k["bricks_produced"].get<std::uint64_t>();
        sent += k["bytes_sent"].get<std::uint64_t>();
        EXPECT_GE(k["busy_s"].get<double>(), 0.0);
        EXPECT_GE(k["wait_s"].get<double>(), 0.0);
        EXPECT_GT(k["real_s"].get<double>(), 0.0);
        EXPECT_EQ(k["cores"].get<int>(), 1) << "3 ranks share this host's cores";
    }
    EXPECT_EQ(tiles, s["tiles"].get<int>());
    EXPECT_EQ(fetched, served);
    EXPECT_EQ(fetched, s["message_kinds"]["brick-reply"]["messages"].get<std::uint64_t>());
    EXPECT_EQ(samples, s["samples"].get<std::uint64_t>());
    EXPECT_EQ(produced, s["bricks"].get<std::uint64_t>()) << "each brick produced once at start";
    EXPECT_EQ(sent, s["message_bytes"].get<std::uint64_t>());
    // the summary's parts add up to the wall time
    EXPECT_NEAR(s["setup_seconds"].get<double>() + s["produce_seconds"].get<double>() +
                    s["frame_seconds"].get<double>() + s["output_seconds"].get<double>(),
                s["seconds_total"].get<double>(), 1e-6);
}

TEST_F(MpiRenderTest, BadInputIsReportedOnceByRankZeroWithExitCode2) {
    struct Case {
        std::string args, culprit;
    };
    const std::vector<Case> cases = {
        {"--set render.width=-5", "render.width"},
        {"--nodes 3", "--nodes"},
        {"--mpi-timeout 0", "--mpi-timeout"},
        {"--cores-per-rank x", "--cores-per-rank"},
        {"--topology hypercube", "hypercube"},  // 3 ranks make no hypercube
        {"--cache-mb 0.001", "--cache-mb"},
        {"--set lattice.dims=[1000000,1000000,1000000]", "lattice"},
    };
    for (const Case& c : cases) {
        const CommandResult r =
            ranks(3, "--set lattice.dims=[48,48,48] --width 64 --height 64 " + c.args + " -o '" + path("x.png") + "'");
        EXPECT_EQ(r.code, 2) << c.args << "\n" << r.err;
        EXPECT_EQ(occurrences(r.err, "fracvol: error"), 1u) << c.args << ": reported once\n" << r.err;
        EXPECT_NE(r.err.find(c.culprit), std::string::npos) << c.args << "\n" << r.err;
        EXPECT_FALSE(fs::exists(path("x.png"))) << c.args;
    }
}

TEST_F(MpiRenderTest, MpiOptionsWithoutMpiAreRefused) {
    for (const std::string flag : {"--route-over-topology", "--mpi-timeout 5", "--cores-per-rank 1"}) {
        const CommandResult r = fracvol("render " + kScene + " " + flag + " -o '" + path("x.png") + "'");
        EXPECT_EQ(r.code, 2) << flag;
        EXPECT_NE(r.err.find("only with --mpi"), std::string::npos) << r.err;
    }
}

// The pids of the job's ranks, found by the tag each carries in its environment.
std::vector<std::pair<int, pid_t>> ranksTagged(const std::string& tag) {
    std::vector<std::pair<int, pid_t>> found;
    for (const auto& entry : fs::directory_iterator("/proc")) {
        const std::string name = entry.path().filename().string();
        if (name.find_first_not_of("0123456789") != std::string::npos) continue;
        std::ifstream in(entry.path() / "environ", std::ios::binary);
        std::string env((std::istreambuf_iterator<char>(in)), {});
        if (env.find("FRACVOL_TEST_TAG=" + tag + '\0') == std::string::npos) continue;
        const std::string key = "OMPI_COMM_WORLD_RANK=";
        const std::size_t at = env.find(key);
        if (at == std::string::npos) continue;
        found.push_back({std::stoi(env.substr(at + key.size())), static_cast<pid_t>(std::stoi(name))});
    }
    return found;
}

struct FaultRun {
    int code = -1;
    double seconds = 0;
    std::string err;
    std::vector<pid_t> pids;  // the ranks that were running
};

// Starts 3 ranks on a frame of a few seconds, sends rank 1 `signal` once it has begun, and waits
// for mpirun (at most 60 s, then kills it: the test fails on the time anyway).
FaultRun runWithFault(const MpiRenderTest& t, const std::string& dir, int signal, const std::string& mpirun_flags) {
    const std::string tag = "mpi_fault_" + std::to_string(getpid()) + "_" + std::to_string(signal);
    const std::string err = dir + "/fault_err.txt";
    const std::string cmd = kMpirun + " " + mpirun_flags + " -np 3 -x FRACVOL_TEST_TAG=" + tag + " '" +
                            std::string(FRACVOL_BINARY) +
                            "' render --mpi --set lattice.dims=[256,256,256] --width 384 --height 384 -q "
                            // 8 s: a rank's set-up (its device, the kernels' build) under the sanitizers
                            // beside another test has taken over 3 s, and a slow rank 0 was then
                            // named instead of the stopped rank 1
                            "--mpi-timeout 8 -o '" + dir + "/fault.png' 2>'" + err + "'";
    const auto t0 = std::chrono::steady_clock::now();
    const pid_t child = fork();
    if (child == 0) {
        setpgid(0, 0);
        execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
        _exit(127);
    }
    FaultRun run;
    // wait until all three ranks run and rank 1 has loaded PoCL (its device is being made: MPI is
    // up, the options agreed), then a little more: into the bricks or the tiles. A stop inside
    // MPI_Init is caught too (a watchdog), but cannot name the rank; under the sanitizers MPI_Init
    // alone takes more than a second.
    std::vector<std::pair<int, pid_t>> found;
    for (int i = 0; i < 400 && found.size() < 3; ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        found = ranksTagged(tag);
    }
    for (const auto& [rank, pid] : found) {
        if (rank != 1) continue;
        for (int i = 0; i < 400; ++i) {
            if (readFile("/proc/" + std::to_string(pid) + "/maps").find("libpocl") != std::string::npos) break;
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
        }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    for (const auto& [rank, pid] : found) {
        run.pids.push_back(pid);
        if (rank == 1) kill(pid, signal);
    }
    int status = 0;
    for (;;) {
        const pid_t done = waitpid(child, &status, WNOHANG);
        if (done == child) break;
        if (std::chrono::steady_clock::now() - t0 > std::chrono::seconds(60)) {
            kill(-child, SIGKILL);
            waitpid(child, &status, 0);
            break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    run.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    run.err = readFile(err);
    return run;
}

bool anyAlive(const std::vector<pid_t>& pids) {
    for (pid_t pid : pids)
        if (kill(pid, 0) == 0) {
            // a zombie is gone for our purposes
            const std::string stat = readFile("/proc/" + std::to_string(pid) + "/stat");
            if (stat.find(") Z") == std::string::npos) return true;
        }
    return false;
}

TEST_F(MpiRenderTest, RankKilledMidFrameEndsTheJobNamingTheRankWithNoneLeft) {
    const FaultRun run = runWithFault(*this, dir_.string(), SIGKILL, "");
    ASSERT_EQ(run.pids.size(), 3u) << "the ranks were not found running\n" << run.err;
    EXPECT_NE(run.code, 0) << run.err;
    EXPECT_LT(run.seconds, 30.0);
    // mpirun itself notices first: "process rank 1 ... exited on signal 9"
    EXPECT_NE(run.err.find("rank 1"), std::string::npos) << run.err;
    EXPECT_FALSE(fs::exists(path("fault.png")));
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    EXPECT_FALSE(anyAlive(run.pids));
}

TEST_F(MpiRenderTest, RankThatStopsAnsweringIsNamedAndTheJobEndsWithExit1) {
    const FaultRun run = runWithFault(*this, dir_.string(), SIGSTOP, "");
    ASSERT_EQ(run.pids.size(), 3u) << run.err;
    EXPECT_EQ(run.code, 1) << run.err;
    EXPECT_LT(run.seconds, 30.0);
    EXPECT_NE(run.err.find("rank 1 stopped answering"), std::string::npos) << run.err;
    EXPECT_FALSE(fs::exists(path("fault.png")));
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    for (pid_t pid : run.pids) kill(pid, SIGKILL);  // a stopped rank MPI_Abort did not reach
    EXPECT_FALSE(anyAlive(run.pids)) << "left running";
}

}  // namespace
