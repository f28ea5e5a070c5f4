// The fracvol command line, end to end: exit codes, messages that name the
// culprit, and no output file after a refusal.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "host/image/image_io.h"
#include "tests/test_support.h"

namespace fs = std::filesystem;

namespace {

std::string readFile(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

struct RunResult {
    int code;
    std::string output;  // stdout and stderr
};

// `env`: assignments put before the command ("POCL_MEMORY_LIMIT=1").
RunResult run(const std::string& args, const std::string& env = "") {
    const std::string cmd = env + " " + std::string(FRACVOL_BINARY) + " " + args + " 2>&1";
    FILE* p = popen(cmd.c_str(), "r");
    std::string out;
    char buf[4096];
    while (std::size_t n = fread(buf, 1, sizeof buf, p)) out.append(buf, n);
    const int status = pclose(p);
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

std::string readText(const std::string& path) {
    std::ifstream s(path);
    return std::string((std::istreambuf_iterator<char>(s)), {});
}

// What a render shows: the fraction of pixels with alpha above kCovered, and their
// alpha-weighted centroid in image coordinates scaled to [0, 1] ((0.5, 0.5) = centre).
constexpr float kCovered = 0.02f;
struct Content {
    double coverage = 0, cx = 0, cy = 0;
};
Content content(const fracvol::Image& img) {
    Content c;
    double weight = 0;
    int covered = 0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const float a = img.rgba[4 * (std::size_t(y) * img.width + x) + 3];
            if (!(a > kCovered)) continue;
            ++covered;
            weight += a;
            c.cx += a * (x + 0.5) / img.width;
            c.cy += a * (y + 0.5) / img.height;
        }
    c.coverage = double(covered) / (double(img.width) * img.height);
    if (weight > 0) {
        c.cx /= weight;
        c.cy /= weight;
    }
    return c;
}
std::ostream& operator<<(std::ostream& os, const Content& c) {
    return os << "coverage " << c.coverage << ", centroid (" << c.cx << ", " << c.cy << ")";
}

class CliTest : public ::testing::Test {
protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("fracvol_cli_" + std::to_string(getpid()) + "_" +
                                            ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }
    std::set<std::string> entries() const {
        std::set<std::string> names;
        for (const auto& e : fs::directory_iterator(dir_)) names.insert(e.path().filename());
        return names;
    }
    std::string path(const std::string& name) const { return (dir_ / name).string(); }
    std::string writeFile(const std::string& name, const std::string& text) const {
        std::ofstream(path(name)) << text;
        return path(name);
    }
    // A render that must be refused with exit code 2, naming `culprit`, writing nothing.
    void expectRefused(const std::string& args, const std::string& culprit, const std::string& env = "") {
        const std::string out = path("out.png");
        const auto r = run("render " + args + " -o " + out + " --quiet", env);
        EXPECT_EQ(r.code, 2) << args << "\n" << r.output;
        EXPECT_NE(r.output.find(culprit), std::string::npos) << "message should name '" << culprit << "': " << r.output;
        EXPECT_FALSE(fs::exists(out)) << args;
        EXPECT_EQ(r.output.find("terminate called"), std::string::npos) << r.output;
    }
    fs::path dir_;
};

const char* kSmall = "--set lattice.dims=[24,24,24] --width 24 --height 24";

// The default scene (a Julia set, point-symmetric about the origin the camera looks at) shows
// as an object in the middle of the frame, neither empty nor filling it; the PNG is the EXR's
// colour over the scene's background; Z is finite exactly where alpha reached 0.5.
TEST_F(CliTest, RendersTheDefaultSceneToPngAndExrWithStats) {
    auto r = run(std::string("render ") + kSmall + " -o " + path("a.png") + " --stats-json " + path("s.json"));
    ASSERT_EQ(r.code, 0) << r.output;
    int w = 0, h = 0;
    const auto px = fracvol::readPngRgb8(path("a.png"), w, h);
    ASSERT_EQ(w, 24);
    ASSERT_EQ(h, 24);
    EXPECT_NE(r.output.find("samples/s"), std::string::npos) << r.output;
    const std::string text = readText(path("s.json"));
    EXPECT_NE(text.find("\"samples_per_second\""), std::string::npos) << text;
    const auto stats = nlohmann::json::parse(text);
    EXPECT_EQ(stats.at("lattice_voxels"), 24 * 24 * 24) << text;
    EXPECT_EQ(stats.at("rays"), 24 * 24) << text;
    EXPECT_GT(double(stats.at("samples")), 0.0) << text;
    // the kernel path that ran, as the device reported it
    const std::string kernel_path = stats.at("kernel_path");
    EXPECT_TRUE(kernel_path == "avx512" || kernel_path == "avx2" || kernel_path == "portable") << kernel_path;
    if (const char* expected = std::getenv("FRACVOL_EXPECT_KERNEL_PATH")) {
        EXPECT_EQ(kernel_path, expected);
    }
    EXPECT_NE(r.output.find("(kernel path " + kernel_path + ")"), std::string::npos) << r.output;
    // the summary's times are parts of the wall time the user waited, and add up to it
    const double total = stats.at("seconds_total");
    double parts = 0;
    for (const char* key : {"setup_seconds", "produce_seconds", "frame_seconds", "output_seconds"}) {
        const double v = stats.at(key);
        EXPECT_GE(v, 0.0) << key;
        parts += v;
    }
    EXPECT_NEAR(parts, total, 1e-6 + 1e-9 * total) << text;
    EXPECT_GT(double(stats.at("frame_seconds")), 0.0);
    EXPECT_LE(double(stats.at("kernel_build_seconds")), double(stats.at("setup_seconds")) + 1e-9) << text;
    r = run(std::string("render ") + kSmall + " -q -o " + path("a.exr"));
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_TRUE(r.output.empty()) << "--quiet: " << r.output;
    const auto img = fracvol::readExr(path("a.exr"));
    ASSERT_EQ(img.width, 24);
    ASSERT_EQ(img.height, 24);

    // content: an object, about centred (a black or a clipped render fails here)
    const Content c = content(img);
    EXPECT_GE(c.coverage, 0.15) << c;
    EXPECT_LE(c.coverage, 0.9) << c;
    EXPECT_NEAR(c.cx, 0.5, 0.08) << c;
    EXPECT_NEAR(c.cy, 0.5, 0.08) << c;
    int opaque = 0;
    for (std::size_t i = 0; i < img.depth.size(); ++i) {
        const float a = img.rgba[4 * i + 3];
        if (a > 0.5f) ++opaque;
        if (a > 0.51f) {
            EXPECT_TRUE(std::isfinite(img.depth[i])) << "pixel " << i << " alpha " << a;
        } else if (a < 0.49f) {
            EXPECT_TRUE(std::isinf(img.depth[i])) << "pixel " << i << " alpha " << a;
        }
    }
    EXPECT_GT(opaque, 0) << "no pixel reached alpha 0.5; " << c;

    // the PNG is the same frame over render.background, sRGB-encoded (1 LSB: the encoder rounds in float)
    const auto scene = nlohmann::json::parse(run("scene --print-default").output);
    const std::vector<float> bg = scene.at("render").at("background");
    ASSERT_EQ(bg.size(), 3u);
    int worst = 0;
    for (std::size_t i = 0; i < img.depth.size(); ++i)
        for (int ch = 0; ch < 3; ++ch) {
            const float linear = img.rgba[4 * i + ch] + (1.0f - img.rgba[4 * i + 3]) * bg[ch];
            const float clamped = std::min(std::max(linear, 0.0f), 1.0f);
            const int expected = int(std::lround(fracvol::srgbEncode(clamped) * 255.0f));
            const int diff = std::abs(int(px[3 * i + ch]) - expected);
            worst = fracvol::test::worseOf(worst, diff);
            EXPECT_LE(diff, 1) << "PNG pixel " << i << " channel " << ch << ": " << int(px[3 * i + ch]) << ", EXR over "
                               << "background gives " << expected;
        }
    RecordProperty("png_vs_exr_worst_lsb", worst);
}

// Each --set takes one value: a scene file after it is still the scene. Both apply: the lattice of
// the --set, and the file's MIP with its transfer function, whose colour encodes the field value v
// (red 1 - v, blue v) and whose opacity is 0.9 v. MIP classifies one value, the ray's maximum,
// with the opacity the function gives one voxel, so every pixel is (1 - v, 0, v) * a with
// a = 0.9 v: alpha and colour tell the same v. A composite of many samples accumulates more alpha
// than one sample of its mean colour gives, so the same scene in composite mode breaks that.
TEST_F(CliTest, SceneFileAfterSetIsTheScene) {
    const std::string scene = writeFile("s.json", R"({"render": {"mode": "mip"},
        "transfer": {"domain": [0, 1], "color_by_period": false, "points": [
            {"value": 0, "rgba": [1, 0, 0, 0]}, {"value": 1, "rgba": [0, 0, 1, 0.9]}]}})");
    const std::string dims = "--set lattice.dims=[16,16,16] ";
    const auto r = run("render " + dims + scene + " --width 16 --height 16 -q -o " + path("m.exr") +
                       " --stats-json " + path("m.json"));
    ASSERT_EQ(r.code, 0) << r.output;
    const auto stats = nlohmann::json::parse(readText(path("m.json")));
    EXPECT_EQ(stats.at("lattice_voxels"), 16 * 16 * 16) << "the --set before the file was lost";
    const auto rc = run("render " + dims + "--set render.mode=composite " + scene + " --width 16 --height 16 -q -o " +
                        path("c.exr"));
    ASSERT_EQ(rc.code, 0) << rc.output;
    const auto mip = fracvol::readExr(path("m.exr")), composite = fracvol::readExr(path("c.exr"));

    // pixels covered, and those whose alpha and colour disagree on v by more than 0.03
    auto offSignature = [](const fracvol::Image& img, int& covered, std::string& first) {
        int off = 0;
        covered = 0;
        for (std::size_t i = 0; i < img.depth.size(); ++i) {
            const float* p = &img.rgba[4 * i];
            if (!(p[3] > kCovered)) continue;
            ++covered;
            const double red = p[0] / p[3], green = p[1] / p[3], blue = p[2] / p[3];
            const bool ok = std::abs(green) < 1e-3 && std::abs(red + blue - 1) < 0.03 &&
                            std::abs(p[3] / 0.9 - blue) < 0.03;
            if (!ok && off++ == 0)
                first = "pixel " + std::to_string(i) + " rgba/a (" + std::to_string(red) + ", " +
                        std::to_string(green) + ", " + std::to_string(blue) + ") a " + std::to_string(p[3]);
        }
        return off;
    };
    int mip_covered = 0, composite_covered = 0;
    std::string mip_first, composite_first;
    const int mip_off = offSignature(mip, mip_covered, mip_first);
    const int composite_off = offSignature(composite, composite_covered, composite_first);
    EXPECT_GE(mip_covered, 16 * 16 / 4) << content(mip);
    EXPECT_EQ(mip_off, 0) << mip_off << " of " << mip_covered << " MIP pixels off the signature, first: " << mip_first;
    EXPECT_GE(composite_off, composite_covered / 4)
        << "the composite render has MIP's signature too (" << composite_off << " of " << composite_covered
        << " off), so the test cannot tell the modes apart";
    // the maximum along rays through the middle is the set itself (v = 1): the Julia set's
    // critical point 0 is in it (c is in the Mandelbrot set), and the camera looks at the origin
    const float* centre = &mip.rgba[4 * (8 * 16 + 8)];
    EXPECT_NEAR(centre[2] / centre[3], 1.0, 0.03) << "centre v; alpha " << centre[3];
    EXPECT_NEAR(centre[3], 0.9, 0.03);
}

TEST_F(CliTest, DevicesNamesEachDevicesKernelPath) {
    const auto r = run("devices");
    ASSERT_EQ(r.code, 0) << r.output;
    const std::string expected = std::getenv("FRACVOL_EXPECT_KERNEL_PATH") ? std::getenv("FRACVOL_EXPECT_KERNEL_PATH") : "";
    EXPECT_NE(r.output.find("kernel path: " + expected), std::string::npos) << r.output;
}

// The twin through the command line renders what the OpenCL backend renders, to the twin tests'
// tolerance (twin_test: every channel within 1e-4 on 99.5 % of pixels, mean error 1e-5; fractal
// boundaries are chaotic, so not all pixels), with the whole path (scene, backend choice, output)
// in the loop.
TEST_F(CliTest, ReferenceBackendRenders) {
    auto r = run(std::string("render ") + kSmall + " --backend reference -q -o " + path("r.exr") + " --stats-json " +
                 path("r.json"));
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_EQ(nlohmann::json::parse(readText(path("r.json"))).at("backend"), "reference");
    r = run(std::string("render ") + kSmall + " -q -o " + path("o.exr"));
    ASSERT_EQ(r.code, 0) << r.output;
    const auto twin = fracvol::readExr(path("r.exr")), opencl = fracvol::readExr(path("o.exr"));
    const Content c = content(twin);
    EXPECT_GE(c.coverage, 0.15) << "two empty images agree too; " << c;
    const auto d = fracvol::test::compareImages(twin, opencl, 1e-4);
    const bool ok = d.mean_abs <= 1e-5 && d.fraction_within >= 0.995;
    EXPECT_TRUE(ok) << "mean " << d.mean_abs << " max " << d.max_abs << " within " << d.fraction_within << "; "
                    << (ok ? "" : fracvol::test::writeFailureImages("cli_reference", twin, opencl));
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
// No lattice within the scene's own limit (2^31 - 1 voxels, and the pool's int indexing) outgrows a
// 128 GiB machine: it needs at most about 2^31 x (21 + 9) bytes = 60 GiB, and PoCL offers the host's
// memory less about 2 GiB. So the device is made small instead: PoCL's POCL_MEMORY_LIMIT=1 gives
// 1 GiB of global memory and 256 MiB buffers (checked first, so a device that ignores it fails
// loudly instead of rendering a large lattice). The arithmetic itself: memory_fit_test.
constexpr const char* kSmallDevice = "POCL_MEMORY_LIMIT=1";
void expectSmallDevice() {
    const auto r = run("devices", kSmallDevice);
    ASSERT_EQ(r.code, 0) << r.output;
    ASSERT_NE(r.output.find("1.0 GiB global memory"), std::string::npos)
        << "the device ignores POCL_MEMORY_LIMIT (not PoCL?): " << r.output;
}
// 384^3 in bricks of 32: 1728 bricks of 0.31 MiB, 0.53 GiB, more than the half of the 1 GiB
// device the default cache may take. The cache is then smaller than the volume, which is no longer
// refused: the node evicts and produces bricks again, and the image is the one a cache that holds
// everything renders.
TEST_F(CliTest, CacheSmallerThanTheVolumeRendersTheSameImage) {
    expectSmallDevice();
    const std::string args = "--set lattice.dims=[384,384,384] --width 48 --height 40 --stats-json ";
    auto r = run("render " + args + path("small.json") + " -q -o " + path("small.exr"), kSmallDevice);
    ASSERT_EQ(r.code, 0) << r.output;
    r = run("render " + args + path("big.json") + " -q -o " + path("big.exr"));
    ASSERT_EQ(r.code, 0) << r.output;
    const auto small = nlohmann::json::parse(readFile(path("small.json")));
    const auto big = nlohmann::json::parse(readFile(path("big.json")));
    EXPECT_LT(int(small.at("cache_slots_per_node")), 1728) << small.dump();
    EXPECT_EQ(int(big.at("cache_slots_per_node")), 1728) << big.dump();
    EXPECT_GT(std::uint64_t(small.at("per_node").at(0).at("evictions")), 0u) << small.dump();
    EXPECT_EQ(std::uint64_t(big.at("per_node").at(0).at("evictions")), 0u) << big.dump();
    EXPECT_EQ(readFile(path("small.exr")), readFile(path("big.exr"))) << "the image depends on the cache";
}
// With several nodes the summary gains a table per node and the simulated figures, and the real
// time is accounted for: the nodes' seconds are parts of the bricks and frame phases, and with
// set-up and output they add up to the wall time (the run waits for nothing else).
TEST_F(CliTest, NodesPrintTheirTableAndTheirTimesAddUp) {
    const std::string stats = path("nodes.json");
    const auto r = run(std::string("render ") + kSmall + " --nodes 4 --topology ring --tile 8 -o " + path("n.png") +
                       " --stats-json " + stats);
    ASSERT_EQ(r.code, 0) << r.output;
    for (const char* text : {"node  tiles", "simulated (cluster network, dynamic schedule, ring)", "efficiency",
                             "real: the nodes", "work costs: "})
        EXPECT_NE(r.output.find(text), std::string::npos) << text << " in " << r.output;
    const auto j = nlohmann::json::parse(readFile(stats));
    ASSERT_EQ(j.at("per_node").size(), 4u) << j.dump();
    int tiles = 0;
    double real = 0;
    for (const auto& n : j.at("per_node")) {
        tiles += int(n.at("tiles"));
        real += double(n.at("real_s"));
    }
    EXPECT_EQ(tiles, int(j.at("tiles")));
    EXPECT_EQ(int(j.at("tiles")), 9) << "24x24 in tiles of 8";
    const double phases = double(j.at("produce_seconds")) + double(j.at("frame_seconds"));
    EXPECT_LE(real, phases + 1e-6) << j.dump();
    EXPECT_GT(real, 0.0);
    const double total = double(j.at("setup_seconds")) + phases + double(j.at("output_seconds"));
    EXPECT_NEAR(total, double(j.at("seconds_total")), 1e-6) << j.dump();
    const auto& sim = j.at("simulated");
    EXPECT_GT(double(sim.at("efficiency")), 0.0);
    EXPECT_LE(double(sim.at("efficiency")), 1.0 + 1e-9);
    EXPECT_GE(double(sim.at("makespan_s")), double(sim.at("tiles_start_s")));
    EXPECT_GT(std::uint64_t(j.at("messages")), 0u);
}

// Caches the device cannot hold are refused before any work, naming the option.
TEST_F(CliTest, CacheLargerThanDeviceMemory) {
    expectSmallDevice();
    expectRefused("--set lattice.dims=[400,400,400] --nodes 2 --cache-mb 600", "has 1.00 GiB", kSmallDevice);
    expectRefused("--set lattice.dims=[400,400,400] --nodes 2 --cache-mb 600", "--cache-mb", kSmallDevice);
}
// 400^3: 2197 bricks, 677 MiB, fit the 1 GiB, but their values (301 MiB) not one 256 MiB buffer
TEST_F(CliTest, CacheLargerThanDeviceBuffers) {
    expectSmallDevice();
    expectRefused("--set lattice.dims=[400,400,400] --cache-mb 700", "largest buffer (0.25 GiB)", kSmallDevice);
}
// The pool's int indexing, a limit of the program on every machine (checked before memory):
// 1024^3 voxels, within the scene's limit, in bricks of 2 (27-voxel slots) is 3.6e9 pool voxels.
TEST_F(CliTest, LatticeWhosePoolOutgrowsIntIndexing) {
    const std::string args = "--set lattice.dims=[1024,1024,1024] --set lattice.brick_size=2";
    expectRefused(args, "lattice.dims 1024x1024x1024 in bricks of 2");
    expectRefused(args, "exceeds 2^31 - 1 voxels");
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
// scene --check on a bad file: exit code 2, the file and the culprit named, nothing on stdout
// (where a good file's merged scene goes) and no file written.
class SceneCheckTest : public CliTest {
protected:
    void expectCheckRefused(const std::string& file, const std::vector<std::string>& needles) {
        const std::set<std::string> before = entries();
        const std::string err = (fs::temp_directory_path() / (dir_.filename().string() + ".stderr")).string();
        const std::string cmd = "cd " + dir_.string() + " && " + FRACVOL_BINARY + " scene --check " + file + " 2>" + err;
        FILE* p = popen(cmd.c_str(), "r");
        std::string out;
        char buf[4096];
        while (std::size_t n = fread(buf, 1, sizeof buf, p)) out.append(buf, n);
        const int status = pclose(p);
        const std::string message = readText(err);
        fs::remove(err);
        EXPECT_EQ(WIFEXITED(status) ? WEXITSTATUS(status) : -1, 2) << file << ": " << message;
        EXPECT_EQ(out, "") << file;
        for (const auto& n : needles)
            EXPECT_NE(message.find(n), std::string::npos) << "message should name '" << n << "': " << message;
        EXPECT_EQ(message.find("terminate called"), std::string::npos) << message;
        EXPECT_EQ(entries(), before) << file;
    }
};
TEST_F(SceneCheckTest, GoodFilePrintsTheScene) {
    const std::string file = writeFile("ok.json", R"({"render": {"step": 0.25}})");
    const auto r = run("scene --check " + file);
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_EQ(nlohmann::json::parse(r.output).at("render").at("step"), 0.25);
}
TEST_F(SceneCheckTest, MalformedJson) {
    expectCheckRefused(writeFile("bad.json", "{\n  \"render\": {\n    \"step\": 0.5,,\n  }\n}\n"),
                       {path("bad.json") + ":3:", "malformed JSON"});
}
TEST_F(SceneCheckTest, UnknownKey) {
    expectCheckRefused(writeFile("u.json", R"({"render": {"stepp": 1}})"), {path("u.json"), "'render.stepp'"});
}
TEST_F(SceneCheckTest, WrongType) {
    expectCheckRefused(writeFile("t.json", R"({"render": {"step": "big"}})"),
                       {path("t.json"), "render.step", "expected a number"});
}
TEST_F(SceneCheckTest, MissingFile) {
    expectCheckRefused(path("missing.json"), {path("missing.json"), "No such file"});
}

// ---------------------------------------------------------------------------
// Hardening (issue 17): inputs a hostile but fair user tried.

// Crashed both backends (SIGSEGV): the domain's low end became -inf in float.
TEST_F(CliTest, TransferDomainBeyondFloatIsRefusedNotACrash) {
    for (const char* backend : {"opencl", "reference"}) {
        expectRefused(std::string("--backend ") + backend + " --set 'transfer.domain=[-1e200,1]'", "transfer.domain[0]");
        expectRefused(std::string("--backend ") + backend + " --set 'lattice.box_min=[-1e39,-1,-1]'", "lattice.box_min[0]");
    }
}

TEST_F(CliTest, PixelCountsAreDecimalDigitsOnly) {
    expectRefused("--width ''", "--width '': expected a whole number of pixels");
    expectRefused("--width 0x20", "--width '0x20'");
    expectRefused("--height 99999999999999999999", "--height 99999999999999999999: expected an integer in 1..16384");
    expectRefused("--width 12abc", "--width '12abc'");
}

TEST_F(CliTest, DeviceSelectorsThatSelectNothingAreRefused) {
    expectRefused("--device ''", "--device '': expected a device index or part of its name");
    expectRefused("--device ' '", "--device ' '");
    expectRefused("--device 0 --backend reference", "only --backend opencl has devices");
    expectRefused("--device 99999999999999999999", "no device with that index");
}

TEST_F(CliTest, StatsJsonAtTheOutputPathIsRefused) {
    expectRefused(std::string(kSmall) + " --stats-json " + path("out.png"), "the same file as --output");
}

// Was refused only after the whole render, with the image already written.
TEST_F(CliTest, StatsJsonThatIsADirectoryIsRefusedBeforeTheRender) {
    fs::create_directory(path("stats"));
    expectRefused(std::string(kSmall) + " --stats-json " + path("stats"), "--stats-json '" + path("stats") + "': is a directory");
    EXPECT_EQ(entries(), (std::set<std::string>{"stats"}));
}

// Documented (host/common/atomic_file.h): a link at the output path is followed and kept.
TEST_F(CliTest, OutputThroughASymbolicLinkKeepsTheLink) {
    fs::create_symlink("real.png", path("link.png"));
    const auto r = run(std::string("render ") + kSmall + " -q -o " + path("link.png"));
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_TRUE(fs::is_symlink(path("link.png")));
    int w = 0, h = 0;
    EXPECT_EQ(fracvol::readPngRgb8(path("real.png"), w, h).size(), 3u * 24 * 24);
    EXPECT_EQ(entries(), (std::set<std::string>{"link.png", "real.png"}));
}

// 243..255-byte names failed with "File name too long": the temporary's name was longer.
TEST_F(CliTest, AnOutputNameOf255BytesIsWritten) {
    const std::string name = std::string(251, 'x') + ".png";
    const auto r = run(std::string("render ") + kSmall + " -q -o " + path(name));
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_EQ(entries(), (std::set<std::string>{name}));
}

// SIGTERM while the image is being written left a hidden .NAME.tmp-PID-N (5 of 5 tries).
TEST_F(CliTest, ARenderTerminatedWhileWritingLeavesNoTemporary) {
    const std::string out = path("big.exr");
    bool caught_writing = false;
    for (int attempt = 0; attempt < 5 && !caught_writing; ++attempt) {
        const pid_t child = fork();
        if (child == 0) {
            for (int s : {SIGTERM, SIGINT, SIGHUP}) signal(s, SIG_DFL);
            execl(FRACVOL_BINARY, FRACVOL_BINARY, "render", "--backend", "reference", "--set", "lattice.dims=[8,8,8]",
                  "--set", "render.step=4", "--width", "3000", "--height", "3000", "-q", "-o", out.c_str(),
                  static_cast<char*>(nullptr));
            _exit(127);
        }
        ASSERT_GT(child, 0);
        // wait for the temporary to appear, then stop the writer
        int status = 0;
        bool exited = false;
        for (int polls = 0; polls < 600000 && !caught_writing; ++polls) {
            // a temporary holding bytes: the image being written, not the empty probe made up front
            std::error_code ec;
            for (const auto& n : entries())
                if (n.find(".tmp-") != std::string::npos && fs::file_size(path(n), ec) > 0 && !ec) caught_writing = true;
            if (caught_writing) break;
            if (waitpid(child, &status, WNOHANG) == child) {
                exited = true;
                break;
            }
            usleep(100);
        }
        if (!exited) {
            kill(child, SIGTERM);
            ASSERT_EQ(waitpid(child, &status, 0), child);
        }
        if (caught_writing) {
            EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGTERM) << "status " << status;
            // the temporary is gone; the image is absent, or complete if the rename won the race
            for (const auto& n : entries()) EXPECT_EQ(n.find(".tmp-"), std::string::npos) << "left behind: " << n;
            if (fs::exists(out)) {
                EXPECT_EQ(fracvol::readExr(out).width, 3000);
            }
        }
        fs::remove(out);
    }
    EXPECT_TRUE(caught_writing) << "never saw the render writing its image in 5 tries";
}

TEST_F(CliTest, BadUsageExitsTwo) {
    EXPECT_EQ(run("render --no-such-flag").code, 2);
    EXPECT_EQ(run("").code, 2);
}

}  // namespace
