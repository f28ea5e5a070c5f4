// Camera paths, zoom sequences and the files of a frame sequence (host/lod/camera_path.h,
// host/lod/frame_files.h): the interpolation's values at and between keys, every refusal of a
// path file naming its field, the zoom keeping its point still in the image, frame names, resuming
// and the sequence manifest.
#include "host/lod/camera_path.h"

#include <gtest/gtest.h>
#include <stdlib.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "host/common/error.h"
#include "host/lod/frame_files.h"

namespace fracvol::lod {
namespace {

namespace fs = std::filesystem;

// A fresh directory (mkdtemp), removed with everything in it.
class TempDir {
public:
    TempDir() {
        std::string t = (fs::temp_directory_path() / "fracvol_seq_XXXXXX").string();
        if (!mkdtemp(t.data())) throw std::runtime_error("mkdtemp failed");
        path_ = t;
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(path_, ec);
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    fs::path operator/(const std::string& name) const { return path_ / name; }
    const fs::path& path() const { return path_; }

private:
    fs::path path_;
};

void writeFile(const fs::path& p, const std::string& text) {
    std::ofstream out(p, std::ios::binary);
    out << text;
}

// The InputError's message; a failure when f throws nothing or something else.
std::string inputError(const std::function<void()>& f) {
    try {
        f();
    } catch (const InputError& e) {
        return e.what();
    } catch (const std::exception& e) {
        ADD_FAILURE() << "not an InputError: " << e.what();
        return {};
    }
    ADD_FAILURE() << "no InputError";
    return {};
}

double dist(const Vec3& a, const Vec3& b) { return std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]); }
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3 cross(const Vec3& a, const Vec3& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
Vec3 unit(const Vec3& a) {
    const double l = std::hypot(a[0], a[1], a[2]);
    return {a[0] / l, a[1] / l, a[2] / l};
}
void expectSameCamera(const CameraSettings& a, const CameraSettings& b, const std::string& where) {
    EXPECT_EQ(a.projection, b.projection) << where;
    EXPECT_EQ(a.eye, b.eye) << where;  // std::array ==: bit for bit but for -0 == 0
    EXPECT_EQ(a.target, b.target) << where;
    EXPECT_EQ(a.up, b.up) << where;
    EXPECT_EQ(a.fov_deg, b.fov_deg) << where;
    EXPECT_EQ(a.ortho_height, b.ortho_height) << where;
}

// A plain pinhole: where p lands in the image, in units of the half height (tan(fov/2) at 1).
std::array<double, 2> project(const CameraSettings& c, const Vec3& p) {
    const Vec3 f = unit(sub(c.target, c.eye));
    const Vec3 right = unit(cross(f, c.up));
    const Vec3 up = cross(right, f);
    const Vec3 d = sub(p, c.eye);
    const double t = std::tan(c.fov_deg * std::numbers::pi / 360);
    return {dot(d, right) / dot(d, f) / t, dot(d, up) / dot(d, f) / t};
}

CameraPath pathFrom(const TempDir& dir, const std::string& json, const CameraSettings& scene = {}) {
    const fs::path p = dir / "path.json";
    writeFile(p, json);
    return readCameraPath(p, scene);
}

// ---- camera paths ----------------------------------------------------------------------------

TEST(CameraPath, ExactAtKeysAndHoldsOutside) {
    TempDir dir;
    const CameraPath path = pathFrom(dir, R"({"keys": [
        {"frame": 5, "eye": [0.1, -2.3, 3.7], "target": [0.01, 0.02, 0.03], "up": [0, 0.1, 1], "fov_deg": 33.3},
        {"frame": 17, "eye": [1.7, 0.3, 0.9], "target": [0.2, 0.1, 0], "up": [0.3, 0, 1], "fov_deg": 12.1},
        {"frame": 40, "eye": [0.01, 0.002, 0.05], "fov_deg": 71}]})");
    ASSERT_EQ(path.keys.size(), 3u);
    for (const auto& k : path.keys)
        expectSameCamera(cameraAt(path, k.frame, 50), k.camera, "frame " + std::to_string(k.frame));
    expectSameCamera(cameraAt(path, 0, 50), path.keys[0].camera, "before the first key");
    expectSameCamera(cameraAt(path, 49, 50), path.keys[2].camera, "after the last key");
    // the third key's target and up are the second's
    EXPECT_EQ(path.keys[2].camera.target, path.keys[1].camera.target);
    EXPECT_EQ(path.keys[2].camera.up, path.keys[1].camera.up);
}

TEST(CameraPath, FirstKeyDefaultsToTheSceneCamera) {
    TempDir dir;
    CameraSettings scene;
    scene.projection = Projection::Orthographic;
    scene.fov_deg = 50;
    scene.ortho_height = 2.5;
    const CameraPath path = pathFrom(dir, R"({"keys": [{"eye": [0, -4, 1]}, {"ortho_height": 1}]})", scene);
    EXPECT_EQ(path.keys[0].camera.projection, Projection::Orthographic);
    EXPECT_EQ(path.keys[0].camera.target, scene.target);
    EXPECT_EQ(path.keys[0].camera.up, scene.up);
    EXPECT_EQ(path.keys[0].camera.fov_deg, 50);
    EXPECT_EQ(path.keys[1].camera.eye, (Vec3{0, -4, 1}));
    // ortho_height geometric: the midpoint of 2.5 and 1 is sqrt(2.5)
    EXPECT_NEAR(cameraAt(path, 1, 3).ortho_height, std::sqrt(2.5), 1e-14);
}

TEST(CameraPath, PureDollyMovesTheDistanceGeometrically) {
    TempDir dir;
    const CameraPath path =
        pathFrom(dir, R"({"keys": [{"frame": 0, "eye": [0, 0, 8], "target": [0, 0, 0], "up": [0, 1, 0]},
                                                        {"frame": 4, "eye": [0, 0, 0.5]}]})");
    for (int f = 0; f <= 4; ++f) {
        const CameraSettings c = cameraAt(path, f, 5);
        // truth: 8 * (1/16)^(f/4) = 8 / 2^f, straight down the z axis
        EXPECT_NEAR(c.eye[2], 8 / std::pow(2.0, f), 1e-14 * 8) << "frame " << f;
        EXPECT_EQ(c.eye[0], 0) << "frame " << f;
        EXPECT_EQ(c.eye[1], 0) << "frame " << f;
        EXPECT_EQ(c.target, (Vec3{0, 0, 0})) << "frame " << f;
    }
    EXPECT_NEAR(cameraAt(path, 2, 5).eye[2], std::sqrt(8 * 0.5), 1e-14);  // the geometric mean
}

TEST(CameraPath, SlerpKeepsTheDirectionUnitAndBetween) {
    TempDir dir;
    const CameraPath path =
        pathFrom(dir, R"({"keys": [{"frame": 0, "eye": [5, 0, 1], "target": [0, 0, 1], "up": [0, 0, 1]},
                                                        {"frame": 6, "eye": [0, 3, 1]}]})");
    const Vec3 a{1, 0, 0}, b{0, 1, 0};
    for (int f = 0; f <= 6; ++f) {
        const CameraSettings c = cameraAt(path, f, 7);
        const double s = f / 6.0;
        const Vec3 off = sub(c.eye, c.target);
        const double d = std::hypot(off[0], off[1], off[2]);
        const Vec3 dir{off[0] / d, off[1] / d, off[2] / d};
        // truth: the direction turns by s * 90 degrees in the plane of a and b, unit length
        EXPECT_NEAR(std::acos(std::clamp(dot(dir, a), -1.0, 1.0)), s * std::numbers::pi / 2, 1e-12) << "frame " << f;
        EXPECT_NEAR(std::acos(std::clamp(dot(dir, b), -1.0, 1.0)), (1 - s) * std::numbers::pi / 2, 1e-12)
            << "frame " << f;
        EXPECT_NEAR(dir[2], 0, 1e-15) << "frame " << f;
        EXPECT_NEAR(d, 5 * std::pow(0.6, s), 1e-13) << "frame " << f;
        // up unit and orthogonal to the view
        EXPECT_NEAR(dot(c.up, c.up), 1, 1e-15) << "frame " << f;
        EXPECT_NEAR(dot(c.up, dir), 0, 1e-15) << "frame " << f;
    }
}

TEST(CameraPath, UpIsReorthogonalisedAndFovInterpolatesLogTan) {
    TempDir dir;
    const CameraPath path =
        pathFrom(dir, R"({"keys": [{"frame": 0, "eye": [0, -5, 0], "target": [0, 0, 0], "up": [0, 1, 1], "fov_deg": 20},
                                                        {"frame": 2, "up": [1, 0, 1], "fov_deg": 60}]})");
    const CameraSettings mid = cameraAt(path, 1, 3);
    const Vec3 view = unit(sub(mid.target, mid.eye));
    EXPECT_NEAR(dot(mid.up, view), 0, 1e-15);
    EXPECT_NEAR(dot(mid.up, mid.up), 1, 1e-15);
    EXPECT_GT(mid.up[0], 0);  // turned towards the second key's up
    EXPECT_GT(mid.up[2], 0);
    const double k = std::numbers::pi / 360;
    EXPECT_NEAR(std::tan(mid.fov_deg * k), std::sqrt(std::tan(20 * k) * std::tan(60 * k)), 1e-14);
}

TEST(CameraPath, UpRunningIntoTheViewFallsBackToTheTurnedUp) {
    // In the orthonormal basis e1 = (1,2,2)/3, e2 = (2,1,-2)/3: the view offset turns from e1 to e2
    // while up turns from e2 to e1, so halfway the slerped up is the view direction (up to rounding,
    // which would point it anywhere around the view).
    TempDir dir;
    const CameraPath path =
        pathFrom(dir, R"({"keys": [{"frame": 0, "eye": [3, 6, 6], "target": [0, 0, 0], "up": [2, 1, -2]},
                                                        {"frame": 2, "eye": [6, 3, -6], "up": [1, 2, 2]}]})");
    const CameraSettings mid = cameraAt(path, 1, 3);
    // truth: the first key's up turned with the view by 45 degrees: (e2 - e1) / sqrt(2)
    const double h = std::sqrt(0.5) / 3;
    EXPECT_NEAR(mid.up[0], h, 1e-15);
    EXPECT_NEAR(mid.up[1], -h, 1e-15);
    EXPECT_NEAR(mid.up[2], -4 * h, 1e-15);
    EXPECT_NEAR(dot(mid.up, unit(sub(mid.eye, mid.target))), 0, 1e-15);
}

TEST(CameraPath, KeysWithoutFramesAreSpreadEvenly) {
    TempDir dir;
    const CameraPath path =
        pathFrom(dir, R"({"keys": [{"eye": [0, -8, 0]}, {"eye": [0, -4, 0]}, {"eye": [0, -1, 0]}]})");
    for (const auto& k : path.keys) EXPECT_EQ(k.frame, -1);
    // 11 frames: keys at 0, 5, 10
    expectSameCamera(cameraAt(path, 0, 11), path.keys[0].camera, "11 frames, frame 0");
    expectSameCamera(cameraAt(path, 5, 11), path.keys[1].camera, "11 frames, frame 5");
    expectSameCamera(cameraAt(path, 10, 11), path.keys[2].camera, "11 frames, frame 10");
    EXPECT_NEAR(cameraAt(path, 3, 11).eye[1], -8 * std::pow(0.5, 3 / 5.0), 1e-13);
    // 4 frames: key 1 at round(1.5) = 2
    expectSameCamera(cameraAt(path, 2, 4), path.keys[1].camera, "4 frames, frame 2");
    EXPECT_NEAR(cameraAt(path, 1, 4).eye[1], -8 * std::pow(0.5, 0.5), 1e-13);
    expectSameCamera(cameraAt(path, 3, 4), path.keys[2].camera, "4 frames, frame 3");
    // one key: every frame
    const CameraPath one = pathFrom(dir, R"({"keys": [{"eye": [0, -8, 0]}]})");
    expectSameCamera(cameraAt(one, 7, 9), one.keys[0].camera, "one key");
}

TEST(CameraPath, RefusalsNameTheFileAndTheField) {
    TempDir dir;
    const fs::path file = dir / "path.json";
    const std::string k0 = R"({"frame": 0, "eye": [0, -4, 0], "target": [0, 0, 0], "up": [0, 0, 1]})";
    struct Case {
        std::string json;
        std::vector<std::string> expected;
    };
    const std::vector<Case> cases = {
        {R"({"keys": []})", {": keys: expected 1 to"}},
        {R"({})", {"missing key 'keys'"}},
        {R"([1])", {"expected an object"}},
        {R"({"keys": [{"eye": [0, -4, 0]}], "extra": 1})", {"unknown key 'extra'"}},
        {R"({"keys": [{"eyes": [0, -4, 0]}]})", {"unknown key 'keys[0].eyes'", "did you mean 'keys[0].eye'"}},
        {R"({"keys": [{"eye": [0, -4]}]})", {"keys[0].eye: expected an array of 3"}},
        {R"({"keys": [{"eye": [0, -4, "x"]}]})", {"keys[0].eye[2]: expected a number"}},
        {R"({"keys": [{"eye": [0, -4, 1e999]}]})",
         {"path.json:1:", "malformed JSON: number overflow"}},  // no infinity in JSON
        {R"({"keys": [{"eye": [0, -4, 1e19]}]})", {"keys[0].eye[2]: expected a number in"}},
        {R"({"keys": [{"fov_deg": 0}]})", {"keys[0].fov_deg: expected a number in (0, 170)"}},
        {R"({"keys": [{"fov_deg": 180}]})", {"keys[0].fov_deg"}},
        {R"({"keys": [{"ortho_height": -1}]})", {"keys[0].ortho_height"}},
        {"{\"keys\": [" + k0 + R"(, {"frame": 1}, {"frame": 2, "eye": [0, 0, 0]}]})",
         {": keys[2].eye: must differ from target"}},
        {"{\"keys\": [" + k0 + R"(, {"frame": 1, "eye": [1e-15, 1, 0], "target": [0, 1, 0]}]})",
         {"keys[1].eye: is", "too close"}},
        {R"({"keys": [{"eye": [0, 0, 5], "target": [0, 0, 0], "up": [0, 0, 2]}]})",
         {"keys[0].up: must not be parallel"}},
        {R"({"keys": [{"up": [0, 0, 0]}]})", {"keys[0].up: must not be the zero vector"}},
        {"{\"keys\": [" + k0 + R"(, {"frame": 0}]})", {"keys[1].frame: frames must increase strictly"}},
        {"{\"keys\": [" + k0 + R"(, {"frame": 3}, {"frame": 2}]})", {"keys[2].frame", "keys[1].frame 3, got 2"}},
        {"{\"keys\": [" + k0 + R"(, {"eye": [0, -3, 0]}]})", {"keys[1]: missing key 'frame'"}},
        {R"({"keys": [{"eye": [0, -4, 0]}, {"frame": 3}]})", {"keys[1]: has a 'frame'"}},
        {R"({"keys": [{"frame": -1}]})", {"keys[0].frame: expected an integer"}},
        {R"({"keys": [{"frame": 1.5}]})", {"keys[0].frame: expected an integer"}},
        {"{\"keys\": [" + k0 + R"(, {"frame": 9, "eye": [0, 4, 0]}]})", {"keys[1].eye: the view turns by 180 degrees"}},
        {"{\"keys\": [" + k0 + R"(, {"frame": 9, "up": [0, 0, -1]}]})", {"keys[1].up: turns by 180 degrees"}},
        {R"({"keys": [{"frame": 0, "frame": 1}]})", {"duplicate key"}},
        {R"({"keys": [)", {"path.json:1:", "malformed JSON"}},
    };
    for (const auto& c : cases) {
        writeFile(file, c.json);
        const std::string message = inputError([&] { readCameraPath(file, CameraSettings{}); });
        EXPECT_EQ(message.rfind(file.string() + ":", 0), 0u) << "the message names the file: " << message;
        for (const auto& e : c.expected) EXPECT_NE(message.find(e), std::string::npos) << c.json << "\n -> " << message;
    }
    EXPECT_NE(inputError([&] { readCameraPath(dir / "none.json", CameraSettings{}); }).find("none.json: cannot open"),
              std::string::npos);
    EXPECT_NE(inputError([&] { readCameraPath(dir.path(), CameraSettings{}); }).find("it is a directory"),
              std::string::npos);
}

// ---- zoom ------------------------------------------------------------------------------------

TEST(ZoomPath, StartsAtTheStartAndEndsAtTheFactor) {
    const CameraSettings start;  // the default camera
    const Vec3 point{0.3, -0.2, 0.1};
    for (double factor : {1e3, 0.01, 7.5}) {
        const CameraPath path = zoomPath(start, point, factor, 25);
        ASSERT_EQ(path.keys.size(), 25u);
        expectSameCamera(path.keys[0].camera, start, "frame 0");
        const CameraSettings last = path.keys.back().camera;
        // truth: the distance to the point shrinks by the factor; up and fov do not change
        EXPECT_NEAR(dist(last.eye, point) / (dist(start.eye, point) / factor), 1, 1e-12) << factor;
        EXPECT_NEAR(dist(last.target, point) / (dist(start.target, point) / factor), 1, 1e-12) << factor;
        EXPECT_EQ(last.up, start.up);
        EXPECT_EQ(last.fov_deg, start.fov_deg);
        for (int i = 0; i < 25; ++i) {
            expectSameCamera(cameraAt(path, i, 25), path.keys[static_cast<std::size_t>(i)].camera, "cameraAt");
            expectSameCamera(zoomCamera(start, point, factor, i, 25), path.keys[static_cast<std::size_t>(i)].camera,
                             "zoomCamera");
        }
    }
    expectSameCamera(zoomCamera(start, point, 1e6, 0, 1), start, "one frame");
}

TEST(ZoomPath, ThePointStaysPutInTheImage) {
    CameraSettings start;
    start.eye = {0.9, -2.2, 3.2};
    start.target = {0.05, 0.1, -0.02};
    const Vec3 point{0.3, -0.2, 0.1};
    const auto p0 = project(start, point);
    for (double factor : {1e3, 1e10}) {
        const int frames = 30;
        const CameraPath path = zoomPath(start, point, factor, frames);
        for (int i = 0; i < frames; ++i) {
            const double m = std::pow(factor, i / double(frames - 1));
            // truth: the same image coordinates; the tolerance is double's rounding of the eye's
            // coordinates (2e-16 of 1) relative to its distance to the point (1/m of 3.9), with margin
            const double tol = 1e-12 + 4e-15 * m;
            const auto p = project(path.keys[static_cast<std::size_t>(i)].camera, point);
            EXPECT_NEAR(p[0], p0[0], tol) << "factor " << factor << " frame " << i;
            EXPECT_NEAR(p[1], p0[1], tol) << "factor " << factor << " frame " << i;
        }
    }
}

TEST(ZoomPath, DeepFactorsStayFiniteAndExact) {
    // Binary-exact values and a factor of 2^32: every product and sum of the last frame is exact.
    CameraSettings start;
    start.eye = {0.5 + 2, 0.25 - 1, -0.125 + 4};
    start.target = {0.5 - 0.5, 0.25 + 0.25, -0.125};
    start.up = {0, 0, 1};
    const Vec3 point{0.5, 0.25, -0.125};
    const double factor = std::ldexp(1.0, 32);
    const CameraSettings last = zoomCamera(start, point, factor, 99, 100);
    EXPECT_NEAR(dist(last.eye, point) / (dist(start.eye, point) / factor), 1, 1e-12);
    for (double f : {1e10, 1e12}) {
        const CameraPath path = zoomPath(CameraSettings{}, Vec3{0, 0, 0}, f, 200);
        for (const auto& k : path.keys) {
            for (double v : k.camera.eye) ASSERT_TRUE(std::isfinite(v)) << f;
            for (double v : k.camera.target) ASSERT_TRUE(std::isfinite(v)) << f;
            ASSERT_GT(dist(k.camera.eye, k.camera.target), 0) << f;
        }
        EXPECT_NEAR(dist(path.keys.back().camera.eye, Vec3{0, 0, 0}) / (dist(CameraSettings{}.eye, Vec3{0, 0, 0}) / f),
                    1, 1e-12);
    }
}

TEST(ZoomPath, Refusals) {
    const CameraSettings start;
    const Vec3 p{0.3, -0.2, 0.1};
    for (double f : {0.0, -2.0, std::numeric_limits<double>::infinity(), std::nan("")})
        EXPECT_NE(inputError([&] { zoomPath(start, p, f, 10); }).find("--zoom: expected a finite number > 0"),
                  std::string::npos);
    EXPECT_NE(inputError([&] { zoomPath(start, p, 2, 0); }).find("--frames"), std::string::npos);
    EXPECT_NE(inputError([&] {
                  zoomCamera(start, {std::nan(""), 0, 0}, 2, 1, 10);
              }).find("--zoom-to"),
              std::string::npos);
    EXPECT_NE(inputError([&] { zoomPath(start, p, 1e20, 10); }).find("double precision cannot resolve"),
              std::string::npos);
    EXPECT_NE(inputError([&] { zoomPath(start, p, 1e-30, 10); }).find("beyond the scene's limit"), std::string::npos);
}

TEST(ZoomPath, ParsesTheOptions) {
    EXPECT_EQ(parseVec3("1,2,3"), (Vec3{1, 2, 3}));
    EXPECT_EQ(parseVec3(" 0.5 , -2.5e-3 ,3e2 "), (Vec3{0.5, -2.5e-3, 300}));
    for (const char* bad : {"1,2", "1,2,3,4", "a,b,c", "1,,3", "inf,0,0", "", "1 2 3"}) {
        const std::string m = inputError([&] { parseVec3(bad); });
        EXPECT_EQ(m.rfind("--zoom-to: expected X,Y,Z", 0), 0u) << bad << " -> " << m;
    }
    EXPECT_EQ(parseZoomFactor("1e10"), 1e10);
    for (const char* bad : {"0", "-2", "nan", "x", "1e999"})
        EXPECT_NE(inputError([&] { parseZoomFactor(bad); }).find("--zoom:"), std::string::npos) << bad;
    EXPECT_EQ(parseFrameCount("12"), 12);
    for (const char* bad : {"0", "-1", "1.5", "x", "1000001", ""})
        EXPECT_NE(inputError([&] { parseFrameCount(bad); }).find("--frames: expected a whole number"),
                  std::string::npos)
            << bad;
}

// ---- frame files -----------------------------------------------------------------------------

TEST(FramePattern, NamesEveryForm) {
    struct Case {
        std::string output;
        int frames, frame;
        std::string path, pattern, manifest;
    };
    const std::vector<Case> cases = {
        {"out.png", 10, 3, "out_0003.png", "out_%04d.png", "out.sequence.json"},
        {"dir/a.b.exr", 10, 7, "dir/a.b_0007.exr", "dir/a.b_%04d.exr", "dir/a.b.sequence.json"},
        {"out", 10, 0, "out_0000", "out_%04d", "out.sequence.json"},
        {"out.png", 1, 0, "out.png", "out.png", "out.sequence.json"},
        {"out.png", 12000, 12, "out_00012.png", "out_%05d.png", "out.sequence.json"},
        {"f%d.png", 20, 12, "f12.png", "f%d.png", "f.sequence.json"},
        {"f%04d.png", 20, 12, "f0012.png", "f%04d.png", "f.sequence.json"},
        {"f%5d.png", 20, 12, "f   12.png", "f%5d.png", "f.sequence.json"},
        {"f%i.png", 20, 3, "f3.png", "f%i.png", "f.sequence.json"},
        {"f%-4d.png", 20, 12, "f12  .png", "f%-4d.png", "f.sequence.json"},
        {"f%+d.png", 20, 3, "f+3.png", "f%+d.png", "f.sequence.json"},
        {"f%.3d.png", 20, 3, "f003.png", "f%.3d.png", "f.sequence.json"},
        {"f%05d.png", 2, 1, "f00001.png", "f%05d.png", "f.sequence.json"},
        {"100%%_%03d.png", 20, 12, "100%_012.png", "100%%_%03d.png", "100%.sequence.json"},
        {"%04d.png", 20, 5, "0005.png", "%04d.png", "sequence.json"},
        {"frame_%04d", 20, 5, "frame_0005", "frame_%04d", "frame.sequence.json"},
        {"dir%d/out.png", 3, 1, "dir%d/out_0001.png", "dir%d/out_%04d.png", "dir%d/out.sequence.json"},
        {"one_%d.png", 1, 0, "one_0.png", "one_%d.png", "one.sequence.json"},
    };
    for (const auto& c : cases) {
        const FramePattern p(c.output, c.frames);
        EXPECT_EQ(p.pathOf(c.frame), fs::path(c.path)) << c.output;
        EXPECT_EQ(p.pattern(), fs::path(c.pattern)) << c.output;
        EXPECT_EQ(p.manifestPath(), fs::path(c.manifest)) << c.output;
        EXPECT_EQ(p.frames(), c.frames);
    }
    // as printf writes them, for every flag combination the parser takes
    for (const char* conv : {"%d", "%3d", "%-3d", "%03d", "%+04d", "% 4d", "%.2d", "%6.3d", "%-+5i", "%.0d", "%0.2d"}) {
        const FramePattern p(std::string("x") + conv, 200);
        for (int f : {0, 7, 42, 199}) {
            char expected[64];
            std::snprintf(expected, sizeof expected, ("x" + std::string(conv)).c_str(), f);
            EXPECT_EQ(p.pathOf(f).string(), expected) << conv << " frame " << f;
        }
    }
}

TEST(FramePattern, Refusals) {
    const std::string longName(260, 'a');
    const std::vector<std::string> bads = {"a%s.png",  "a%d_%d.png", "a%.png",           "100%.png",
                                           "a%ld.png", "a%#d.png",   "a%99d.png",        "",
                                           "dir/",     "a%",         longName + "%d.png"};
    for (const std::string& bad : bads) {
        const std::string m = inputError([&] { FramePattern(bad, 10); });
        EXPECT_EQ(m.rfind("-o: ", 0), 0u) << bad << " -> " << m;
    }
    EXPECT_NE(inputError([] { FramePattern("a%d_%d.png", 10); }).find("more than one"), std::string::npos);
    EXPECT_NE(inputError([] { FramePattern("a.png", 0); }).find("--frames"), std::string::npos);
}

TEST(FramePattern, FirstMissingFrame) {
    TempDir dir;
    const FramePattern p(dir / "out.png", 6);
    EXPECT_EQ(firstMissingFrame(p, 6), 0);
    writeFile(p.pathOf(0), "x");
    writeFile(p.pathOf(1), "x");
    writeFile(p.pathOf(2), "");  // empty: not a frame
    writeFile(p.pathOf(3), "x");
    EXPECT_EQ(firstMissingFrame(p, 6), 2);
    writeFile(p.pathOf(2), "x");
    EXPECT_EQ(firstMissingFrame(p, 6), 4);
    fs::create_directory(p.pathOf(4));  // a directory: not a frame
    EXPECT_EQ(firstMissingFrame(p, 6), 4);
    fs::remove(p.pathOf(4));
    fs::create_symlink(p.pathOf(0), p.pathOf(4));  // a link to a frame: a frame
    writeFile(p.pathOf(5), "x");
    EXPECT_EQ(firstMissingFrame(p, 6), 6);
    EXPECT_EQ(firstMissingFrame(p, 3), 3);
}

TEST(SequenceManifest, RoundTripAndRefusals) {
    TempDir dir;
    const FramePattern p(dir / "out.png", 10);
    const fs::path manifest = dir / "out.sequence.json";
    const std::string fingerprint = "{\"scene\": 1}\n--zoom 1e6 \xff\xfe";  // invalid UTF-8 survives too

    std::string m = inputError([&] { checkResumable(p, fingerprint, 10); });
    EXPECT_NE(m.find(manifest.string()), std::string::npos) << m;
    EXPECT_NE(m.find("rerun without --resume to start over"), std::string::npos) << m;

    writeSequenceManifest(p, fingerprint, 10);
    ASSERT_TRUE(fs::is_regular_file(manifest));
    EXPECT_NO_THROW(checkResumable(p, fingerprint, 10));
    EXPECT_NO_THROW(checkResumable(FramePattern(dir / "out_%04d.png", 10), fingerprint, 10));

    m = inputError([&] { checkResumable(p, "{\"scene\": 2}", 10); });
    EXPECT_EQ(m.rfind(manifest.string() + ": ", 0), 0u) << m;
    EXPECT_NE(m.find("was made from a different scene"), std::string::npos) << m;
    // invalid bytes that differ: the hash tells them apart
    m = inputError([&] { checkResumable(p, "{\"scene\": 1}\n--zoom 1e6 \xfe\xff", 10); });
    EXPECT_NE(m.find("different scene"), std::string::npos) << m;
    m = inputError([&] { checkResumable(FramePattern(dir / "out.png", 12), fingerprint, 12); });
    EXPECT_NE(m.find("--frames 10, not 12"), std::string::npos) << m;
    m = inputError([&] { checkResumable(FramePattern(dir / "out_%d.png", 10), fingerprint, 10); });
    EXPECT_NE(m.find("frames are named 'out_%04d.png', not 'out_%d.png'"), std::string::npos) << m;

    writeFile(manifest, "{\"fracvol_sequence\": 1,");
    m = inputError([&] { checkResumable(p, fingerprint, 10); });
    EXPECT_NE(m.find("malformed JSON"), std::string::npos) << m;
    writeFile(manifest, R"({"fracvol_sequence": 1, "frames": "10"})");
    m = inputError([&] { checkResumable(p, fingerprint, 10); });
    EXPECT_NE(m.find("not a fracvol sequence manifest"), std::string::npos) << m;
    EXPECT_NE(m.find("'frames'"), std::string::npos) << m;
}

}  // namespace
}  // namespace fracvol::lod
