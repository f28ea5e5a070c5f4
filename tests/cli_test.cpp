// The fracvol command line, end to end: exit codes, messages that name the
// culprit, and no output file after a refusal.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "host/image/image_io.h"

namespace fs = std::filesystem;

namespace {

struct RunResult {
    int code;
    std::string output;  // stdout and stderr
};

RunResult run(const std::string& args) {
    const std::string cmd = std::string(FRACVOL_BINARY) + " " + args + " 2>&1";
    FILE* p = popen(cmd.c_str(), "r");
    std::string out;
    char buf[4096];
    while (std::size_t n = fread(buf, 1, sizeof buf, p)) out.append(buf, n);
    const int status = pclose(p);
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

class CliTest : public ::testing::Test {
protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("fracvol_cli_" + std::to_string(getpid()) + "_" +
                                            ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }
    std::string path(const std::string& name) const { return (dir_ / name).string(); }
    std::string writeFile(const std::string& name, const std::string& text) const {
        std::ofstream(path(name)) << text;
        return path(name);
    }
    // A render that must be refused with exit code 2, naming `culprit`, writing nothing.
    void expectRefused(const std::string& args, const std::string& culprit) {
        const std::string out = path("out.png");
        const auto r = run("render " + args + " -o " + out + " --quiet");
        EXPECT_EQ(r.code, 2) << args << "\n" << r.output;
        EXPECT_NE(r.output.find(culprit), std::string::npos) << "message should name '" << culprit << "': " << r.output;
        EXPECT_FALSE(fs::exists(out)) << args;
        EXPECT_EQ(r.output.find("terminate called"), std::string::npos) << r.output;
    }
    fs::path dir_;
};

const char* kSmall = "--set lattice.dims=[24,24,24] --width 24 --height 24";

TEST_F(CliTest, RendersTheDefaultSceneToPngAndExrWithStats) {
    auto r = run(std::string("render ") + kSmall + " -o " + path("a.png") + " --stats-json " + path("s.json"));
    ASSERT_EQ(r.code, 0) << r.output;
    int w = 0, h = 0;
    const auto px = fracvol::readPngRgb8(path("a.png"), w, h);
    EXPECT_EQ(w, 24);
    EXPECT_EQ(h, 24);
    EXPECT_NE(r.output.find("samples/s"), std::string::npos) << r.output;
    std::ifstream s(path("s.json"));
    std::string text((std::istreambuf_iterator<char>(s)), {});
    EXPECT_NE(text.find("\"samples_per_second\""), std::string::npos) << text;
    // the kernel path that ran, as the device reported it
    const auto stats = nlohmann::json::parse(text);
    const std::string kernel_path = stats.at("kernel_path");
    EXPECT_TRUE(kernel_path == "avx512" || kernel_path == "avx2" || kernel_path == "portable") << kernel_path;
    if (const char* expected = std::getenv("FRACVOL_EXPECT_KERNEL_PATH")) {
        EXPECT_EQ(kernel_path, expected);
    }
    EXPECT_NE(r.output.find("(kernel path " + kernel_path + ")"), std::string::npos) << r.output;
    // the summary's times are parts of the wall time the user waited, and add up to it
    const double total = stats.at("seconds_total");
    double parts = 0;
    for (const char* key : {"setup_seconds", "lattice_seconds", "gradient_seconds", "brick_seconds", "frame_seconds",
                            "output_seconds"}) {
        const double v = stats.at(key);
        EXPECT_GE(v, 0.0) << key;
        parts += v;
    }
    EXPECT_NEAR(parts, total, 1e-6 + 1e-9 * total) << text;
    EXPECT_GT(double(stats.at("frame_seconds")), 0.0);
    EXPECT_LE(double(stats.at("kernel_build_seconds")), double(stats.at("setup_seconds")) + 1e-9) << text;
    r = run(std::string("render ") + kSmall + " -q -o " + path("a.exr"));
    ASSERT_EQ(r.code, 0) << r.output;
    const auto img = fracvol::readExr(path("a.exr"));
    EXPECT_EQ(img.width, 24);
    EXPECT_TRUE(r.output.empty()) << "--quiet: " << r.output;
}

// Each --set takes one value: a scene file after it is still the scene.
TEST_F(CliTest, SceneFileAfterSetIsTheScene) {
    const std::string scene = writeFile("s.json", R"({"render": {"mode": "mip"}})");
    const auto r = run("render --set lattice.dims=[16,16,16] " + scene + " --width 8 --height 8 -q -o " +
                       path("m.png") + " --stats-json " + path("m.json"));
    EXPECT_EQ(r.code, 0) << r.output;
    EXPECT_TRUE(fs::exists(path("m.png")));
}

TEST_F(CliTest, DevicesNamesEachDevicesKernelPath) {
    const auto r = run("devices");
    ASSERT_EQ(r.code, 0) << r.output;
    const std::string expected = std::getenv("FRACVOL_EXPECT_KERNEL_PATH") ? std::getenv("FRACVOL_EXPECT_KERNEL_PATH") : "";
    EXPECT_NE(r.output.find("kernel path: " + expected), std::string::npos) << r.output;
}

TEST_F(CliTest, ReferenceBackendRenders) {
    auto r = run(std::string("render ") + kSmall + " --backend reference -q -o " + path("r.png"));
    EXPECT_EQ(r.code, 0) << r.output;
    EXPECT_TRUE(fs::exists(path("r.png")));
}

TEST_F(CliTest, PrintDefaultSceneIsALoadableScene) {
    auto r = run("scene --print-default");
    ASSERT_EQ(r.code, 0) << r.output;
    const std::string file = writeFile("default.json", r.output);
    r = run("scene --check " + file);
    EXPECT_EQ(r.code, 0) << r.output;
}

TEST_F(CliTest, DevicesListsTheDevice) {
    auto r = run("devices");
    EXPECT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find("0: "), std::string::npos) << r.output;
}

TEST_F(CliTest, MalformedJsonNamesLineAndColumn) {
    expectRefused(writeFile("bad.json", "{\n  \"render\": {\n    \"step\": 0.5,,\n  }\n}\n"), "bad.json:3:");
}
TEST_F(CliTest, UnknownKeyNamesItsPath) { expectRefused(writeFile("u.json", R"({"render": {"stepp": 1}})"), "render.stepp"); }
TEST_F(CliTest, WrongTypeNamesTheKey) { expectRefused(writeFile("t.json", R"({"render": {"step": "big"}})"), "render.step"); }
TEST_F(CliTest, ZeroWidth) { expectRefused("--width 0", "width"); }
TEST_F(CliTest, NegativeHeight) { expectRefused("--height -5", "height"); }
TEST_F(CliTest, AbsurdImageIsRefusedBeforeAllocating) { expectRefused("--width 1000000 --height 1000000", "width"); }
// 1290^3 passes the scene's own limit (< 2^31 voxels) but needs 45 GB of device memory
TEST_F(CliTest, LatticeLargerThanDeviceMemory) {
    expectRefused("--set lattice.dims=[1290,1290,1290]", "of memory; device");
}
TEST_F(CliTest, LatticeBeyondTheSceneLimit) { expectRefused("--set lattice.dims=[2048,2048,2000]", "lattice.dims"); }
TEST_F(CliTest, NanTransferPoint) { expectRefused("--set transfer.points.1.value=nan", "transfer.points"); }
TEST_F(CliTest, UnsortedTransferPoints) {
    expectRefused(writeFile("tf.json", R"({"transfer": {"points": [{"value": 0.6, "rgba": [1,1,1,1]},
                                                               {"value": 0.4, "rgba": [1,1,1,1]}]}})"),
                  "transfer.points");
}
TEST_F(CliTest, MaxIterationsZero) { expectRefused("--set fractal.max_iterations=0", "max_iterations"); }
TEST_F(CliTest, MaxIterationsBillion) { expectRefused("--set fractal.max_iterations=1000000000", "max_iterations"); }
TEST_F(CliTest, UnwritableOutputDirectory) {
    const auto r = run(std::string("render ") + kSmall + " -q -o /nonexistent_dir/x.png");
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("/nonexistent_dir"), std::string::npos) << r.output;
}
TEST_F(CliTest, UnknownOutputExtension) {
    const auto r = run(std::string("render ") + kSmall + " -q -o " + path("x.jpg"));
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find(".jpg"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(path("x.jpg")));
}
TEST_F(CliTest, UnknownDevice) { expectRefused("--device no-such-device", "no-such-device"); }
TEST_F(CliTest, UnknownBackend) { expectRefused("--backend cuda", "cuda"); }
TEST_F(CliTest, MissingSceneFile) { expectRefused(path("missing.json"), "missing.json"); }
TEST_F(CliTest, BadUsageExitsTwo) {
    EXPECT_EQ(run("render --no-such-flag").code, 2);
    EXPECT_EQ(run("").code, 2);
}

}  // namespace
