// `fracvol render` in levels from the command line: zoom sequences, --resume after a crash, the
// store, the budgets (docs/lod.md).
#include <gtest/gtest.h>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <csignal>
#include <filesystem>
#include <thread>

#include "tests/test_support.h"

namespace fracvol {
namespace {

namespace fs = std::filesystem;

// A point on the boundary of the default Julia set, on the default camera's central ray.
const char* const kBoundary = "0.224165197297052,-0.547959371170573,0.797031812611742";

class LodCliTest : public ::testing::Test {
protected:
    void SetUp() override {
        char tmpl[] = "/tmp/fracvol_lod_cli_XXXXXX";
        dir_ = mkdtemp(tmpl);
    }
    void TearDown() override { fs::remove_all(dir_); }
    test::CommandResult run(const std::string& args) {
        return test::runCommand(std::string(FRACVOL_BINARY) + " render " + args, (dir_ / "stderr.txt").string());
    }
    std::string sequence(const fs::path& out, int frames = 6) {
        return "--lod --set 'lattice.dims=[2049,2049,2049]' --set lattice.brick_size=16 --width 48 --height 48 "
               "--frames " + std::to_string(frames) + " --zoom-to " + kBoundary + " --zoom 300 -o '" +
               out.string() + "'";
    }
    fs::path dir_;
};

TEST_F(LodCliTest, ZoomSequenceResumesAfterACrashWithTheSameFiles) {
    fs::create_directories(dir_ / "whole");
    fs::create_directories(dir_ / "resumed");
    const test::CommandResult whole = run(sequence(dir_ / "whole" / "z_%02d.png"));
    ASSERT_EQ(whole.code, 0) << whole.err;
    for (int i = 0; i < 6; ++i) ASSERT_TRUE(fs::exists(dir_ / "whole" / ("z_0" + std::to_string(i) + ".png")));
    EXPECT_TRUE(fs::exists(dir_ / "whole" / "z.sequence.json"));
    // a line per frame with its bricks
    EXPECT_NE(whole.err.find("frame 6/6"), std::string::npos) << whole.err;
    EXPECT_NE(whole.err.find("reused"), std::string::npos) << whole.err;

    // the same sequence, killed outright once its second frame is there
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
        const std::string cmd = std::string("exec ") + FRACVOL_BINARY + " render -q " +
                                sequence(dir_ / "resumed" / "z_%02d.png");
        execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
        _exit(127);
    }
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (!fs::exists(dir_ / "resumed" / "z_01.png") && std::chrono::steady_clock::now() < deadline)
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    ASSERT_TRUE(fs::exists(dir_ / "resumed" / "z_01.png"));
    ASSERT_FALSE(fs::exists(dir_ / "resumed" / "z_05.png")) << "the run ended before it was killed";
    const test::CommandResult resumed = run("--resume " + sequence(dir_ / "resumed" / "z_%02d.png"));
    ASSERT_EQ(resumed.code, 0) << resumed.err;
    EXPECT_NE(resumed.err.find("--resume: frames 0.."), std::string::npos) << resumed.err;
    for (int i = 0; i < 6; ++i) {
        const std::string name = "z_0" + std::to_string(i) + ".png";
        EXPECT_EQ(test::readFile((dir_ / "whole" / name).string()), test::readFile((dir_ / "resumed" / name).string()))
            << name;
    }
    for (const auto& e : fs::directory_iterator(dir_ / "resumed"))
        EXPECT_EQ(e.path().filename().string().find(".z_"), std::string::npos) << "a temporary left: " << e.path();

    // a different scene does not continue these files
    const test::CommandResult other =
        run("--resume --set fractal.max_iterations=17 " + sequence(dir_ / "resumed" / "z_%02d.png"));
    EXPECT_EQ(other.code, 2);
    EXPECT_NE(other.err.find("different scene"), std::string::npos) << other.err;
}

TEST_F(LodCliTest, StoreServesALaterRun) {
    const std::string args = "--lod --set 'lattice.dims=[1025,1025,1025]' --width 48 --height 48 --store '" +
                             (dir_ / "store").string() + "' -o '" + (dir_ / "a.png").string() + "'";
    const test::CommandResult cold = run(args);
    ASSERT_EQ(cold.code, 0) << cold.err;
    EXPECT_NE(cold.err.find(", 0 from store"), std::string::npos) << cold.err;
    const test::CommandResult warm = run(args);
    ASSERT_EQ(warm.code, 0) << warm.err;
    EXPECT_NE(warm.err.find("(0 made"), std::string::npos) << warm.err;
}

TEST_F(LodCliTest, AFileVolumeRendersInLevelsAndTheStoreServesALaterRun) {
    const std::string volume = std::string(FRACVOL_SHARED_DATA) + "/ct_head_headsq_nrrd/quarter.nhdr";
    ASSERT_TRUE(fs::exists(volume)) << volume;
    const std::string common = "--volume '" + volume + "' --lod --set render.lod_bias=2 --width 64 --height 64 --store '" +
                               (dir_ / "store").string() + "'";
    const test::CommandResult cold = run(common + " -o '" + (dir_ / "a.png").string() + "'");
    ASSERT_EQ(cold.code, 0) << cold.err;
    EXPECT_NE(cold.err.find("coarser levels filtered"), std::string::npos) << cold.err;
    EXPECT_NE(cold.err.find(", 0 from store"), std::string::npos) << cold.err;
    const test::CommandResult warm = run(common + " -o '" + (dir_ / "b.png").string() + "'");
    ASSERT_EQ(warm.code, 0) << warm.err;
    EXPECT_NE(warm.err.find("(0 made"), std::string::npos) << warm.err;
    EXPECT_EQ(test::readFile((dir_ / "a.png").string()), test::readFile((dir_ / "b.png").string()));
    // a zoom into the head: each frame at the levels its footprint needs
    const test::CommandResult zoom =
        run(common + " --frames 3 --zoom-to 0,0,0 --zoom 4 -o '" + (dir_ / "z_%02d.png").string() + "'");
    ASSERT_EQ(zoom.code, 0) << zoom.err;
    for (const char* f : {"z_00.png", "z_01.png", "z_02.png"}) EXPECT_TRUE(fs::exists(dir_ / f)) << f;
    // a file that is not there: exit 2, named
    const test::CommandResult missing = run("--volume '" + (dir_ / "none.nrrd").string() + "' --lod -o '" +
                                            (dir_ / "c.png").string() + "'");
    EXPECT_EQ(missing.code, 2) << missing.err;
    EXPECT_NE(missing.err.find("none.nrrd"), std::string::npos) << missing.err;
}

TEST_F(LodCliTest, BudgetsTooSmallAreRefused) {
    const test::CommandResult tiny =
        run("--lod --cache-mb 1 --width 64 --height 64 -o '" + (dir_ / "a.png").string() + "'");
    EXPECT_EQ(tiny.code, 2) << tiny.err;
    EXPECT_NE(tiny.err.find("raise --cache-mb to at least"), std::string::npos) << tiny.err;
    EXPECT_FALSE(fs::exists(dir_ / "a.png"));
    const test::CommandResult host = run("--lod --cache-mb 512 --host-cache-mb 256 -o '" + (dir_ / "b.png").string() + "'");
    EXPECT_EQ(host.code, 2) << host.err;
    EXPECT_NE(host.err.find("--host-cache-mb"), std::string::npos) << host.err;
    const test::CommandResult seq = run("--frames 3 -o '" + (dir_ / "c.png").string() + "'");
    EXPECT_EQ(seq.code, 2) << seq.err;
    EXPECT_NE(seq.err.find("needs --camera-path or --zoom-to"), std::string::npos) << seq.err;
}

TEST_F(LodCliTest, AVolumeFarBeyondTheBudgetsRendersWithinThem) {
#if defined(__SANITIZE_ADDRESS__)
    GTEST_SKIP() << "peak memory is measured in the build without AddressSanitizer";
#endif
    // 8192^3 voxels, 4.5 TB of bricks at 9 bytes a voxel, against 64 + 128 MiB of budgets; the
    // last frame of the zoom samples level 0. Run once before, so that PoCL's compiler (in the
    // process, about as large again as the budgets) has cached the kernels: the render's memory
    // is measured, not the compiler's.
    const std::string cmd = std::string("exec ") + FRACVOL_BINARY +
                            " render -q --lod --set 'lattice.dims=[8192,8192,8192]' --cache-mb 64 "
                            "--host-cache-mb 128 --width 192 --height 192 --frames 2 --zoom-to " +
                            kBoundary + " --zoom 1000 -o '" + (dir_ / "m.png").string() + "'";
    ASSERT_EQ(std::system(cmd.c_str()), 0);
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
        execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
        _exit(127);
    }
    int status = 0;
    struct rusage ru {};
    ASSERT_EQ(wait4(pid, &status, 0, &ru), pid);
    ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
    const double peak_mib = double(ru.ru_maxrss) / 1024.0;
    std::printf("peak RSS %.0f MiB for host budget 128 MiB (pool 64 MiB inside it)\n", peak_mib);
    EXPECT_LE(peak_mib, 128.0 + 256.0);
}

}  // namespace
}  // namespace fracvol
