// Scene file reading, writing and validation. Truth: every bad input is an
// InputError whose message names the source, the key path, the bad value and
// what was expected; good input round-trips exactly (doubles are written in
// shortest round-trip form, so equality is exact, no tolerance).
#include "host/scene/scene_json.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "host/common/error.h"

namespace fracvol {
namespace {

using nlohmann::json;

// The message of the InputError that f throws; a test failure if it throws
// nothing or something else.
std::string inputErrorOf(const std::function<void()>& f) {
    try {
        f();
    } catch (const InputError& e) {
        return e.what();
    } catch (const std::exception& e) {
        ADD_FAILURE() << "expected InputError, got another exception: " << e.what();
        return {};
    }
    ADD_FAILURE() << "expected InputError, nothing was thrown";
    return {};
}

std::string errorOfJson(const std::string& text) {
    return inputErrorOf([&] { sceneFromJson(json::parse(text), defaultScene(), "test.json"); });
}

std::string errorOfSets(const std::vector<std::string>& sets) {
    return inputErrorOf([&] { applySceneOverrides(defaultScene(), sets); });
}

Scene fromJson(const std::string& text) {
    return sceneFromJson(json::parse(text), defaultScene(), "test.json");
}

std::filesystem::path writeTemp(const std::string& name, const std::string& text) {
    std::filesystem::path path = std::filesystem::path(testing::TempDir()) / name;
    std::ofstream(path, std::ios::binary) << text;
    return path;
}

// The substring the message must contain, printed with the message on failure.
#define EXPECT_MESSAGE_HAS(message, part)              \
    EXPECT_NE((message).find(part), std::string::npos) \
        << "message: " << (message) << "\nwanted: " << (part)

// ---------------------------------------------------------------------------
// Round trip and overlay

TEST(SceneJson, DefaultRoundTripsExactly) {
    const Scene d = defaultScene();
    const nlohmann::ordered_json first = sceneToJson(d);
    const Scene back = sceneFromJson(json(first), Scene{}, "round trip");
    EXPECT_EQ(sceneToJson(back), first) << first.dump(2);
    // The text form too: what `fracvol scene --print-default` prints reads back.
    const Scene reparsed = sceneFromJson(json::parse(first.dump(2)), Scene{}, "round trip text");
    EXPECT_EQ(sceneToJson(reparsed), first);
}

TEST(SceneJson, VolumeKeysAreCheckedAndARelativePathIsTheFilesNeighbour) {
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"volume": {"source": "file"}})"),
                       "volume.path");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"volume": {"preset": "bone"}})"),
                       "expected one of \"auto\"");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"volume": {"colormap": "jet"}})"),
                       "ParaView colormap file");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"volume": {"window": [40, 0]}})"),
                       "volume.window[1]");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"volume": {"raw": {"type": "uint12"}}})"),
                       "volume.raw.type");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"volume": {"raw": {"header_bytes": 1.5}}})"),
                       "whole number");
    const auto path = writeTemp("volume_scene.json", R"({"volume": {"source": "file", "path": "data/head.nrrd"}})");
    const Scene s = loadSceneFile(path, defaultScene());
    EXPECT_EQ(s.volume.path, (path.parent_path() / "data/head.nrrd").string());
    const auto absolute = writeTemp("volume_abs.json", R"({"volume": {"source": "file", "path": "/abs/head.nrrd"}})");
    EXPECT_EQ(loadSceneFile(absolute, defaultScene()).volume.path, "/abs/head.nrrd");
}

TEST(SceneJson, TextFormReadsBackAndKeepsShortArraysOnOneLine) {
    const Scene d = defaultScene();
    const std::string text = sceneJsonText(d);
    const auto path = writeTemp("printed_default.json", text);
    EXPECT_EQ(sceneToJson(loadSceneFile(path, Scene{})), sceneToJson(d)) << text;
    EXPECT_MESSAGE_HAS(text, "\"eye\": [0.9, -2.2, 3.2]");
    EXPECT_MESSAGE_HAS(text, "{\"value\": 0.5235, \"rgba\": [1.0, 0.6, 0.2, 0.12]}");
    EXPECT_EQ(text.back(), '\n');
}

TEST(SceneJson, NonDefaultRoundTripsExactly) {
    Scene s = defaultScene();
    s.fractal.formula = Formula::Mandelbrot;
    s.fractal.field = FieldKind::Distance;
    s.fractal.slice.axes = SliceAxes{{0, 0, 0, 1}, {0, 1, 0, 0}, {0, 0, 1, 0}};
    s.fractal.slice.origin = Vec4{0.1, 0.2, 0.3, 0.4};
    s.camera.projection = Projection::Orthographic;
    s.shading.model = ShadingModel::Phong;
    s.shading.headlight = false;
    s.shading.lights = {Light{{1, 0, 0}, {1, 0.5, 0.25}, 2.0},
                        Light{{0, 0.6, 0.8}, {1, 1, 1}, 0.5}};
    s.render.mode = RenderMode::Isosurface;
    s.render.order = CompositeOrder::BackToFront;
    s.render.step = 0.1;
    s.lattice.brick_size = 16;
    s.volume.source = VolumeSource::File;
    s.volume.path = "/data/head_64x64x93_int16.raw";
    s.volume.raw = RawVolumeSettings{{64, 64, 93}, "int16", "big", {3.2, 3.2, 1.5}, 12};
    s.volume.window = std::array<double, 2>{40, 400};
    s.volume.preset = "ct-soft-tissue";
    s.volume.colormap = "magma";
    const auto first = sceneToJson(s);
    EXPECT_EQ(sceneToJson(sceneFromJson(json(first), defaultScene(), "rt")), first)
        << first.dump(2);
}

TEST(SceneJson, WritesEveryKeyInReadableOrderWithEnumsAsStrings) {
    const auto j = sceneToJson(defaultScene());
    std::vector<std::string> sections;
    for (const auto& [key, value] : j.items()) sections.push_back(key);
    EXPECT_EQ(sections, (std::vector<std::string>{"volume", "fractal", "lattice", "camera", "transfer",
                                                  "shading", "render"}));
    EXPECT_EQ(j["volume"]["source"], "fractal");
    EXPECT_EQ(j["fractal"]["formula"], "julia");
    EXPECT_EQ(j["fractal"]["field"], "escape");
    EXPECT_EQ(j["camera"]["projection"], "perspective");
    EXPECT_EQ(j["render"]["mode"], "composite");
    EXPECT_EQ(j["render"]["order"], "front-to-back");
    EXPECT_EQ(j["shading"]["model"], "blinn-phong");
    // Unset optionals are shown as null, so the printed default lists every key.
    EXPECT_TRUE(j["fractal"]["slice"]["axes"].is_null());
    EXPECT_TRUE(j["fractal"]["slice"]["origin"].is_null());
    EXPECT_EQ(j["transfer"]["points"].size(), defaultScene().transfer.points.size());
    EXPECT_EQ(j["transfer"]["period_palette"].size(), defaultScene().transfer.period_palette.size());
}

TEST(SceneJson, OverlayKeepsUnspecifiedDefaults) {
    const Scene s = fromJson(R"({"render": {"width": 100}, "fractal": {"slice": {"k": 0.25}}})");
    EXPECT_EQ(s.render.width, 100);
    auto expected = sceneToJson(defaultScene());
    expected["render"]["width"] = 100;
    expected["fractal"]["slice"]["k"] = 0.25;
    EXPECT_EQ(sceneToJson(s), expected);
}

TEST(SceneJson, ArraysReplaceWholesaleAndElementsStartFromDefaults) {
    const Scene s = fromJson(R"({"shading": {"lights": [{"intensity": 2}]},
                                 "transfer": {"points": [{"value": 0, "rgba": [0,0,0,0]},
                                                         {"value": 1, "rgba": [1,1,1,1]}]}})");
    ASSERT_EQ(s.shading.lights.size(), 1u);
    EXPECT_EQ(s.shading.lights[0].intensity, 2.0);
    EXPECT_EQ(s.shading.lights[0].direction, (Vec3{0, 0, 1}));
    EXPECT_EQ(s.transfer.points.size(), 2u);
}

TEST(SceneJson, LightDirectionIsNormalised) {
    const Scene s = fromJson(R"({"shading": {"lights": [{"direction": [0, 3, 4]}]}})");
    EXPECT_NEAR(s.shading.lights[0].direction[1], 0.6, 1e-15);
    EXPECT_NEAR(s.shading.lights[0].direction[2], 0.8, 1e-15);
}

TEST(SceneJson, NullClearsSliceAxes) {
    Scene base = defaultScene();
    base.fractal.slice.axes = SliceAxes{};
    base.fractal.slice.origin = Vec4{0, 0, 0, 0.5};
    const Scene s = sceneFromJson(
        json::parse(R"({"fractal": {"slice": {"axes": null, "origin": null}}})"), base, "t");
    EXPECT_FALSE(s.fractal.slice.axes.has_value());
    EXPECT_FALSE(s.fractal.slice.origin.has_value());
}

TEST(SceneJson, IntegralFloatsAreIntegers) {
    EXPECT_EQ(fromJson(R"({"render": {"width": 640.0}})").render.width, 640);
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"render": {"width": 640.5}})"),
                       "render.width: expected an integer in 1..16384, got number 640.5");
}

// ---------------------------------------------------------------------------
// Bad input: each names the culprit

TEST(SceneJsonBadInput, MalformedJsonGivesLineAndColumn) {
    // Trailing comma: nlohmann stops at the '}' on line 4, column 3.
    const auto path =
        writeTemp("malformed.json", "{\n  \"render\": {\n    \"width\": 10,\n  }\n}\n");
    const std::string m = inputErrorOf([&] { loadSceneFile(path, defaultScene()); });
    EXPECT_MESSAGE_HAS(m, path.string() + ":4:3: malformed JSON: ");
    EXPECT_MESSAGE_HAS(m, "unexpected '}'");
    EXPECT_EQ(m.find("[json.exception"), std::string::npos) << m;
}

TEST(SceneJsonBadInput, MalformedJsonOnFirstLineAndEmptyFile) {
    const auto bad = writeTemp("first_line.json", "{\"render\" 1}");
    EXPECT_MESSAGE_HAS(inputErrorOf([&] { loadSceneFile(bad, defaultScene()); }),
                       bad.string() + ":1:11: malformed JSON");
    const auto empty = writeTemp("empty.json", "");
    EXPECT_MESSAGE_HAS(inputErrorOf([&] { loadSceneFile(empty, defaultScene()); }),
                       empty.string() + ":1:1: malformed JSON");
}

TEST(SceneJsonBadInput, NumberOverflowInFileIsMalformedJsonAtTheNumber) {
    // nlohmann refuses 1e999 while parsing (it never becomes inf); we point at the number.
    const auto path = writeTemp("overflow.json", "{\n  \"render\": {\"step\": 1e999}\n}");
    const std::string m = inputErrorOf([&] { loadSceneFile(path, defaultScene()); });
    EXPECT_MESSAGE_HAS(m, path.string() + ":2:22: malformed JSON: number overflow parsing '1e999'");
}

TEST(SceneJsonBadInput, MissingFileAndDirectoryNameThePath) {
    const auto missing = std::filesystem::path(testing::TempDir()) / "no_such_scene.json";
    const std::string m = inputErrorOf([&] { loadSceneFile(missing, defaultScene()); });
    EXPECT_MESSAGE_HAS(m, missing.string());
    EXPECT_MESSAGE_HAS(m, "No such file or directory");
    const std::string d = inputErrorOf([&] { loadSceneFile(testing::TempDir(), defaultScene()); });
    EXPECT_MESSAGE_HAS(d, "directory");
}

TEST(SceneJsonBadInput, TopLevelMustBeAnObject) {
    const auto path = writeTemp("array.json", "[1, 2]");
    EXPECT_MESSAGE_HAS(inputErrorOf([&] { loadSceneFile(path, defaultScene()); }),
                       "top level must be a JSON object, got an array of 2 elements");
}

TEST(SceneJsonBadInput, DuplicateKeyIsNamed) {
    const auto path = writeTemp("duplicate.json",
                                R"({"shading": {"lights": [{"intensity": 1, "intensity": 2}]}})");
    EXPECT_MESSAGE_HAS(inputErrorOf([&] { loadSceneFile(path, defaultScene()); }),
                       "duplicate key 'shading.lights[0].intensity'");
}

TEST(SceneJsonBadInput, UnknownKeyWithFullPath) {
    const std::string m = errorOfJson(R"({"render": {"stepp": 0.5}})");
    EXPECT_MESSAGE_HAS(m, "test.json: unknown key 'render.stepp'");
    EXPECT_MESSAGE_HAS(m, "did you mean 'render.step'?");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"shading": {"lights": [{"colour": [1,1,1]}]}})"),
                       "unknown key 'shading.lights[0].colour'");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"renderer": {}})"), "unknown key 'renderer'");
}

TEST(SceneJsonBadInput, WrongType) {
    EXPECT_EQ(errorOfJson(R"({"render": {"step": "x"}})"),
              "test.json: render.step: expected a number, got string \"x\"");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"render": []})"),
                       "render: expected an object, got an array of 0 elements");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"render": {"jitter": 1}})"),
                       "render.jitter: expected true or false, got number 1");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"camera": {"eye": [1, 2]}})"),
                       "camera.eye: expected an array of 3 numbers, got an array of 2 elements");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"render": {"mode": "volume"}})"),
                       "render.mode: expected one of \"composite\", \"mip\", \"isosurface\", got "
                       "string \"volume\"");
}

TEST(SceneJsonBadInput, ImageSize) {
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"render": {"width": 0}})"),
                       "render.width: expected an integer in 1..16384, got 0");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"render": {"height": -5}})"),
                       "render.height: expected an integer in 1..16384, got -5");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"render": {"width": 1000000, "height": 1000000}})"),
                       "expected an integer in 1..16384, got 1000000");
    EXPECT_MESSAGE_HAS(
        errorOfSets({"render.width=1000000", "render.height=1000000"}),
        "--set render.width=1000000: render.width: expected an integer in 1..16384, got 1000000");
}

TEST(SceneJsonBadInput, LatticeTooLarge) {
    EXPECT_MESSAGE_HAS(
        errorOfJson(R"({"lattice": {"dims": [2048, 2048, 2048]}})"),
        "lattice.dims: 2048 x 2048 x 2048 = 8589934592 voxels, more than the 2147483647 allowed");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"lattice": {"dims": [100000, 2, 2]}})"),
                       "lattice.dims[0]: 100000 voxels, more than the 2048 a lattice made whole allows");
    // in levels the lattice is virtual: up to 2^30 per axis (docs/lod.md)
    EXPECT_NO_THROW(sceneFromJson(nlohmann::json::parse(R"({"render": {"lod": true}, "lattice": {"dims": [1073741824, 1073741824, 3]}})"),
                                  defaultScene(), "test"));
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"render": {"lod": true}, "lattice": {"dims": [1073741825, 2, 2]}})"),
                       "lattice.dims[0]: expected an integer in 2..1073741824, got 1073741825");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"lattice": {"dims": [1, 2, 2]}})"), "lattice.dims[0]");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"lattice": {"box_min": [0, 0, 0], "box_max": [1, 0, 1]}})"),
                       "lattice.box_max[1]: must be greater than lattice.box_min[1] (0), got 0");
}

TEST(SceneJsonBadInput, NanAndInfinity) {
    // From the command line "nan" is not JSON, so it arrives as a string.
    EXPECT_EQ(errorOfSets({"transfer.points.0.value=nan"}),
              "--set transfer.points.0.value=nan: transfer.points[0].value: expected a number, got "
              "string \"nan\"");
    EXPECT_MESSAGE_HAS(errorOfSets({"render.step=1e999"}),
                       "render.step: expected a number, got string \"1e999\"");
    // A document built in code can hold real NaN and infinity.
    json j = {{"render", {{"step", std::nan("")}}}};
    EXPECT_MESSAGE_HAS(inputErrorOf([&] { sceneFromJson(j, defaultScene(), "code"); }),
                       "code: render.step: expected a finite number, got nan");
    j = {{"fractal", {{"c", {0, std::numeric_limits<double>::infinity(), 0, 0}}}}};
    EXPECT_MESSAGE_HAS(inputErrorOf([&] { sceneFromJson(j, defaultScene(), "code"); }),
                       "fractal.c[1]: expected a finite number, got inf");
}

TEST(SceneJsonBadInput, TransferPoints) {
    EXPECT_MESSAGE_HAS(
        errorOfJson(R"({"transfer": {"points": [
        {"value": 0.0, "rgba": [0,0,0,0]}, {"value": 0.2, "rgba": [0,0,0,0]},
        {"value": 0.6, "rgba": [0,0,0,0]}, {"value": 0.4, "rgba": [0,0,0,0]}]}})"),
        "test.json: transfer.points[3].value: points must be sorted by value: 0.4 after 0.6");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"transfer": {"points": [{"value": 0.5, "rgba": [0,0,0,0]},
                                                {"value": 0.5, "rgba": [0,0,0,0]}]}})"),
                       "points must be sorted by value: 0.5 after 0.5");
    EXPECT_MESSAGE_HAS(
        errorOfJson(R"({"transfer": {"points": [{"value": 0, "rgba": [0,0,0,0]}]}})"),
        "transfer.points: expected 2 to 65536 points, got 1");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"transfer": {"points": [{"value": 0, "rgba": [0,0,0,0]},
                                                {"value": 1, "rgba": [0,1.5,0,0]}]}})"),
                       "transfer.points[1].rgba[1]: expected a number in [0, 1], got 1.5");
    EXPECT_MESSAGE_HAS(
        errorOfJson(R"({"transfer": {"points": [{"value": 0, "rgba": [0,0,0,0]}, {"value": 1}]}})"),
        "transfer.points[1]: missing key 'rgba'");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"transfer": {"domain": [1, 0]}})"),
                       "transfer.domain: expected [lo, hi] with lo < hi");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"transfer": {"period_palette": []}})"),
                       "transfer.period_palette: needs at least one colour while "
                       "transfer.color_by_period is true");
    EXPECT_NO_THROW(fromJson(R"({"transfer": {"period_palette": [], "color_by_period": false}})"));
}

TEST(SceneJsonBadInput, MaxIterations) {
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"fractal": {"max_iterations": 0}})"),
                       "fractal.max_iterations: expected an integer in 1..100000, got 0");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"fractal": {"max_iterations": 1000000000}})"),
                       "fractal.max_iterations: expected an integer in 1..100000, got 1000000000");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"fractal": {"max_iterations": 1e9}})"),
                       "fractal.max_iterations: expected an integer in 1..100000, got 1000000000");
    EXPECT_MESSAGE_HAS(errorOfSets({"fractal.max_iterations=0"}),
                       "--set fractal.max_iterations=0: fractal.max_iterations");
}

TEST(SceneJsonBadInput, OtherRanges) {
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"fractal": {"bailout": 1}})"),
                       "fractal.bailout: expected a number in (1, 1000000], got 1");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"fractal": {"max_period": 256}})"),
                       "fractal.max_period: expected an integer in 0..255");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"fractal": {"period_tolerance": 0}})"),
                       "fractal.period_tolerance: expected a number > 0, got 0");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"camera": {"fov_deg": 170}})"),
                       "camera.fov_deg: expected a number in (0, 170), got 170");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"camera": {"ortho_height": -1}})"), "camera.ortho_height");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"transfer": {"lut_size": 1}})"),
                       "transfer.lut_size: expected an integer in 2..65536, got 1");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"shading": {"ambient": -0.1}})"),
                       "shading.ambient: expected a number >= 0, got -0.1");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"shading": {"shininess": 0.5}})"),
                       "shading.shininess: expected a number in [1, 10000], got 0.5");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"shading": {"gradient_reference": 0}})"),
                       "shading.gradient_reference");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"render": {"step": 0.001}})"),
                       "render.step: expected a number in [0.01, 16], got 0.001");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"render": {"early_termination": 0}})"),
                       "render.early_termination: expected a number in (0, 1], got 0");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"render": {"background": [0, 0, 2]}})"),
                       "render.background[2]");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"lattice": {"brick_size": 12}})"),
                       "lattice.brick_size: expected a power of two (2, 4, 8, 16, 32 or 64), got 12");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"lattice": {"brick_size": 128}})"), "lattice.brick_size");
    EXPECT_EQ(fromJson(R"({"lattice": {"brick_size": 8}})").lattice.brick_size, 8);
}

TEST(SceneJsonBadInput, Camera) {
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"camera": {"eye": [1, 2, 3], "target": [1, 2, 3]}})"),
                       "camera.eye: must differ from camera.target");
    EXPECT_MESSAGE_HAS(
        errorOfJson(R"({"camera": {"eye": [0, 0, 5], "target": [0, 0, 0], "up": [0, 0, 2]}})"),
        "camera.up: must not be parallel to the view direction");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"camera": {"up": [0, 0, 0]}})"),
                       "camera.up: must not be the zero vector");
    // 10^7 world units at 63.7 voxels per unit and step 0.5: 1.3e9 samples, beyond 2^20
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"camera": {"eye": [0, 0, 1e7], "target": [0, 0, 0], "up": [0, 1, 0]}})"),
                       "camera.eye: the far side of the volume is");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"camera": {"eye": [0, 0, 1e5], "target": [0, 0, 0], "up": [0, 1, 0]},
                                       "render": {"step": 0.25}})"),
                       "move the camera closer or raise render.step");
    // orthographic: the half diagonal of the image counts too (2^20 - 4096 samples at step 0.5 are
    // 8203 units at 63.7 voxels per unit; the eye 8e3 units away and a 3e3-unit image reach beyond).
    // The eye alone is near enough, so the message names the image's height.
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"camera": {"projection": "orthographic", "eye": [0, 0, 8e3],
                                                  "target": [0, 0, 0], "up": [0, 1, 0], "ortho_height": 3000}})"),
                       "camera.ortho_height: an orthographic image of height 3000 puts its corner rays up to");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"camera": {"projection": "orthographic", "eye": [0, 0, 1e7],
                                                  "target": [0, 0, 0], "up": [0, 1, 0], "ortho_height": 3000}})"),
                       "camera.eye: the far side of the volume is up to");
    EXPECT_EQ(fromJson(R"({"camera": {"projection": "orthographic", "eye": [0, 0, 8e3],
                                      "target": [0, 0, 0], "up": [0, 1, 0]}})").camera.eye[2], 8e3);
    // 5 10^3 units away (6.4e5 samples) is accepted
    EXPECT_EQ(fromJson(R"({"camera": {"eye": [0, 0, 5e3], "target": [0, 0, 0], "up": [0, 1, 0]}})").camera.eye[2],
              5e3);
}

TEST(SceneJsonBadInput, Lights) {
    const std::string light = R"({"direction": [1, 0, 0]})";
    const std::string four = "[" + light + "," + light + "," + light + "," + light + "]";
    EXPECT_MESSAGE_HAS(
        errorOfJson(R"({"shading": {"lights": )" + four + "}}"),
        "shading.lights: at most 3 lights with shading.headlight true (4 in all), got 4");
    EXPECT_NO_THROW(fromJson(R"({"shading": {"headlight": false, "lights": )" + four + "}}"));
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"shading": {"headlight": false, "lights": [)" + light + "," +
                                   four.substr(1) + "}}"),
                       "shading.lights: expected 0 to 4 lights, got 5");
    EXPECT_MESSAGE_HAS(
        errorOfJson(R"({"shading": {"lights": [{"direction": [0, 0, 0]}]}})"),
        "shading.lights[0].direction: expected a non-zero finite vector, got [0, 0, 0]");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"shading": {"lights": [{"intensity": -1}]}})"),
                       "shading.lights[0].intensity");
    // Checks across keys run after all --set assignments, so their order does not matter.
    EXPECT_NO_THROW(
        applySceneOverrides(defaultScene(), {"shading.lights=" + four, "shading.headlight=false"}));
}

TEST(SceneJsonBadInput, SliceAxes) {
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"fractal": {"slice": {"axes": {
                           "u": [1,0,0,0], "v": [0.6,0.8,0,0], "w": [0,0,1,0]}}}})"),
                       "fractal.slice.axes: axes must be orthonormal: u . v = 0.6, expected 0");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"fractal": {"slice": {"axes": {"w": [0,0,2,0]}}}})"),
                       "fractal.slice.axes.w: axes must be orthonormal: |w|^2 = 4, expected 1");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"fractal": {"slice": {"origin": [0,0,0,1]}}})"),
                       "fractal.slice.origin: only allowed together with fractal.slice.axes");
    // Within 1e-6 is accepted.
    EXPECT_NO_THROW(fromJson(
        R"({"fractal": {"slice": {"axes": {"u": [1,0,0,1e-7]}, "origin": [0,0,0,0.1]}}})"));
}

// ---------------------------------------------------------------------------
// --set

TEST(SceneSet, PlainStringsNumbersArraysAndQuotedStrings) {
    const Scene s = applySceneOverrides(
        defaultScene(), {"render.mode=mip", "render.order=\"back-to-front\"", "render.step=0.25",
                         "camera.eye=[1,2,3]", "render.jitter=true"});
    EXPECT_EQ(s.render.mode, RenderMode::Mip);
    EXPECT_EQ(s.render.order, CompositeOrder::BackToFront);
    EXPECT_EQ(s.render.step, 0.25);
    EXPECT_EQ(s.camera.eye, (Vec3{1, 2, 3}));
    EXPECT_TRUE(s.render.jitter);
}

TEST(SceneSet, ArrayIndices) {
    const Scene s =
        applySceneOverrides(defaultScene(), {"camera.eye.0=5", "transfer.points.3.value=0.3",
                                             "shading.lights.0.intensity=2",
                                             "transfer.period_palette.8=[0.1,0.2,0.3]"});
    EXPECT_EQ(s.camera.eye, (Vec3{5, defaultScene().camera.eye[1], defaultScene().camera.eye[2]}));
    EXPECT_EQ(s.transfer.points[3].value, 0.3);
    EXPECT_EQ(s.transfer.points[3].rgba, defaultScene().transfer.points[3].rgba);
    // Index == size appends an element that starts from the element defaults.
    ASSERT_EQ(s.shading.lights.size(), 1u);
    EXPECT_EQ(s.shading.lights[0].intensity, 2.0);
    EXPECT_EQ(s.shading.lights[0].direction, (Vec3{0, 0, 1}));
    EXPECT_EQ(s.transfer.period_palette.size(), 9u);
}

TEST(SceneSet, SliceAxesMergeOntoTheUnrotatedAxes) {
    const Scene s = applySceneOverrides(defaultScene(), {"fractal.slice.axes.u=[0,0,0,1]"});
    ASSERT_TRUE(s.fractal.slice.axes.has_value());
    EXPECT_EQ(s.fractal.slice.axes->u, (Vec4{0, 0, 0, 1}));
    EXPECT_EQ(s.fractal.slice.axes->v, (Vec4{0, 1, 0, 0}));
}

TEST(SceneSet, OnAPatchObject) {
    json patch = json::object();
    applySceneOverride(patch, "render.width=320");
    applySceneOverride(patch, "shading.lights.0.intensity=2");
    EXPECT_EQ(
        patch,
        json::parse(R"({"render": {"width": 320}, "shading": {"lights": [{"intensity": 2}]}})"));
}

TEST(SceneSet, SyntaxErrorsNameTheAssignment) {
    EXPECT_EQ(errorOfSets({"render.width"}),
              "--set render.width: expected key.path=value (no '=' found)");
    EXPECT_MESSAGE_HAS(errorOfSets({"=5"}),
                       "--set =5: expected key.path=value (the key path is empty)");
    EXPECT_MESSAGE_HAS(errorOfSets({"render..width=5"}),
                       "--set render..width=5: empty component in key path 'render..width'");
    EXPECT_MESSAGE_HAS(errorOfSets({"render.width.=5"}), "empty component");
    EXPECT_MESSAGE_HAS(
        errorOfSets({"camera.eye.5=1"}),
        "--set camera.eye.5=1: index 5 is out of range: camera.eye has 3 element(s)");
    EXPECT_MESSAGE_HAS(errorOfSets({"camera.eye.x=1"}),
                       "'x' is not an index: camera.eye is an array");
    EXPECT_MESSAGE_HAS(errorOfSets({"camera.fov_deg.x=1"}),
                       "camera.fov_deg is a number, it has no key 'x'");
    EXPECT_MESSAGE_HAS(errorOfSets({"camera.eye.3=1"}),
                       "camera.eye: expected an array of 3 numbers, got an array of 4 elements");
    EXPECT_EQ(errorOfSets({"render.stepp=1"}),
              "--set render.stepp=1: unknown key 'render.stepp' (did you mean 'render.step'?)");
    EXPECT_MESSAGE_HAS(errorOfSets({"render.width=640", "render.height=0"}),
                       "--set render.height=0: render.height");
    EXPECT_MESSAGE_HAS(
        errorOfSets({"camera.target=[0.9,-2.2,3.2]"}),
        "--set camera.target=[0.9,-2.2,3.2]: camera.eye: must differ from camera.target");
}

TEST(SceneSet, NoAssignmentsReturnsBase) {
    EXPECT_EQ(sceneToJson(applySceneOverrides(defaultScene(), {})), sceneToJson(defaultScene()));
}

// ---------------------------------------------------------------------------
// The shipped examples

// ---------------------------------------------------------------------------
// Numbers that do not survive single precision (issue 17: a transfer domain of
// [-1e200, 1] became -inf in float and crashed both backends).

TEST(SceneJsonFloat, NumbersBeyondSinglePrecisionAreRefusedNamingTheKey) {
    for (const char* domain : {"[-1e200,1]", "[-1e300,-1e299]", "[1e39,1e300]", "[-1e308,1]"}) {
        EXPECT_MESSAGE_HAS(errorOfSets({std::string("transfer.domain=") + domain}),
                           "transfer.domain[0]: expected a number within +-3.4e38 (the renderer computes in single "
                           "precision)");
    }
    EXPECT_MESSAGE_HAS(errorOfSets({"transfer.points.1.value=1e39"}), "transfer.points[1].value: expected a number within");
    EXPECT_MESSAGE_HAS(errorOfSets({"render.iso_value=-4e38"}), "render.iso_value: expected a number within");
    // the largest float itself is a number like any other
    EXPECT_NO_THROW(applySceneOverrides(defaultScene(), {"render.iso_value=3.4e38"}));
}

TEST(SceneJsonFloat, CoordinatesBeyondTheWorldLimitAreRefused) {
    // box or c of 1e39 became infinity and rendered blank; squares of 1e19 overflow float
    for (const char* set : {"lattice.box_min=[-1e39,-1,-1]", "fractal.c=[0,1e19,0,0]", "camera.eye=[0,0,1e19]",
                            "camera.target=[1e308,0,0]", "camera.up=[0,2e18,0]", "fractal.slice.k=1e20",
                            "shading.lights.0.direction=[1e30,0,0]", "camera.ortho_height=1e308"}) {
        const std::string key = std::string(set).substr(0, std::string(set).find('='));
        const std::string m = errorOfSets({set});
        EXPECT_MESSAGE_HAS(m, key.substr(0, key.rfind('.') + 1));
        EXPECT_TRUE(m.find("expected a number in [-1e+18, 1e+18]") != std::string::npos ||
                    m.find("expected a number in (0, 1e+18]") != std::string::npos ||
                    m.find("expected a number within +-3.4e38") != std::string::npos)
            << set << ": " << m;
    }
    // the message names the key that is wrong, not another one checked after it
    EXPECT_MESSAGE_HAS(errorOfSets({"camera.target=[1e308,0,0]"}), "camera.target[0]");
    EXPECT_MESSAGE_HAS(errorOfSets({"camera.ortho_height=1e308"}), "camera.ortho_height");
    EXPECT_NO_THROW(applySceneOverrides(defaultScene(), {"camera.target=[1e17,0,0]"}));
}

TEST(SceneJsonFloat, DomainsThatCollapseOrOverflowInFloatAreRefused) {
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"transfer": {"domain": [-3e38, 3e38]}})"),
                       "transfer.domain: [-3e+38, 3e+38] cannot be classified in single precision");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"transfer": {"domain": [1, 1.00000000001]}})"),
                       "transfer.domain: [1, 1.00000000001] cannot be classified in single precision");
    // wide but finite, and narrow but distinct in float, are fine
    EXPECT_NO_THROW(fromJson(R"({"transfer": {"domain": [-1e30, 1e30]}})"));
    EXPECT_NO_THROW(fromJson(R"({"transfer": {"domain": [1, 1.001]}})"));
}

TEST(SceneJsonFloat, BoxesTooNarrowForFloatAreRefused) {
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"lattice": {"box_min": [1e15, -1, -1], "box_max": [1.0000001e15, 1, 1]}})"),
                       "lattice.box_max[0]: the box is too narrow for where it lies");
    EXPECT_MESSAGE_HAS(errorOfJson(R"({"lattice": {"box_min": [0, -1, -1], "box_max": [1e-35, 1, 1]}})"),
                       "lattice.box_max[0]: the box is too narrow");
    EXPECT_NO_THROW(fromJson(R"({"lattice": {"box_min": [1e6, -1, -1], "box_max": [1.001e6, 1, 1]},
                                 "camera": {"eye": [1.0005e6, 0, 4], "target": [1.0005e6, 0, 0], "up": [0, 1, 0]}})"));
}

// ---------------------------------------------------------------------------
// What a message may quote of the input: bounded, control characters escaped.

TEST(SceneJsonEcho, LongKeysAndValuesAreQuotedShortly) {
    const std::string key(50000, 'k');
    std::string m = errorOfJson("{\"render\": {\"" + key + "\": 1}}");
    EXPECT_LT(m.size(), 600u) << m.substr(0, 600);
    EXPECT_MESSAGE_HAS(m, "(50000 bytes in all)");
    const std::string number(100000, '7');
    m = errorOfSets({"render.width=" + number});
    EXPECT_LT(m.size(), 800u) << m.substr(0, 800);
    m = errorOfSets({"render." + key + "=1"});
    EXPECT_LT(m.size(), 800u) << m.substr(0, 800);
}

TEST(SceneJsonEcho, AHugeNumberInAFileIsQuotedShortly) {
    const auto path = writeTemp("bignum.json", "{\"render\": {\"width\": " + std::string(1000000, '7') + "}}");
    const std::string m = inputErrorOf([&] { loadSceneFile(path, defaultScene()); });
    EXPECT_MESSAGE_HAS(m, "bignum.json:1:22: malformed JSON: number overflow");
    EXPECT_LT(m.size(), 600u) << m.substr(0, 600);
}

TEST(SceneJsonEcho, ControlCharactersInKeysAreEscaped) {
    const std::string m = errorOfJson("{\"render\": {\"a\\u001b[31mred\": 1}}");
    EXPECT_EQ(m.find('\x1b'), std::string::npos) << "an ESC reached the message";
    EXPECT_MESSAGE_HAS(m, "render.a\\x1b[31mred");
    const std::string s = errorOfSets({std::string("render.mode=\x1b[2J")});
    EXPECT_EQ(s.find('\x1b'), std::string::npos) << s;
}

// ---------------------------------------------------------------------------
// Input that must be refused, not silently read as something else.

// Found by tests/fuzz/scene_set_fuzz: a --set value that is not UTF-8 became a JSON string that
// threw json::type_error (exit 1, "runtime error") when the message described it.
TEST(SceneJsonStrict, ASetValueThatIsNotUtf8IsAnInputError) {
    EXPECT_MESSAGE_HAS(errorOfSets({"fractal.slice.axes=\xe7\xe7"}), "fractal.slice.axes: expected an object, got string");
    EXPECT_MESSAGE_HAS(errorOfSets({"render.mode=\xff"}), "render.mode: expected one of");
}

// Found by tests/fuzz/scene_file_fuzz: normalising an already normalised light direction moved
// its last digits, so `scene --check` output did not read back as written.
TEST(SceneJson, ANormalisedLightDirectionReadsBackUnchanged) {
    const Scene once = fromJson(R"({"shading": {"lights": [{"direction": [-1.0, -0.2, 1.2]}]}})");
    const std::string written = sceneJsonText(once);
    const Scene twice = sceneFromJson(json::parse(written), defaultScene(), "written");
    EXPECT_EQ(sceneJsonText(twice), written);
    const auto& d = once.shading.lights[0].direction;
    EXPECT_NEAR(d[0] * d[0] + d[1] * d[1] + d[2] * d[2], 1.0, 1e-15);
}

TEST(SceneJsonStrict, NulByteAndWhatFollowsIsMalformed) {
    const auto path = writeTemp("nul.json", std::string("{}\0garbage", 10));
    EXPECT_MESSAGE_HAS(inputErrorOf([&] { loadSceneFile(path, defaultScene()); }),
                       "nul.json:1:3: malformed JSON: a NUL byte");
}

TEST(SceneJsonStrict, DuplicateKeysInASetValueAreRefused) {
    EXPECT_MESSAGE_HAS(errorOfSets({R"(render={"width": 8, "width": 9})"}), "duplicate key 'width'");
}

TEST(SceneJsonStrict, AFileLongerThanAnySceneIsRefusedWithoutReadingItAll) {
    EXPECT_MESSAGE_HAS(inputErrorOf([&] { loadSceneFile("/dev/zero", defaultScene()); }),
                       "/dev/zero: not a scene file: longer than 64 MiB");
}

TEST(SceneExamples, EveryExampleLoads) {
    const std::filesystem::path dir = std::filesystem::path(FRACVOL_SOURCE_DIR) / "examples";
    int count = 0;
    for (const auto& entry : std::filesystem::directory_iterator(dir)) {
        if (entry.path().extension() != ".json") continue;
        ++count;
        Scene s;
        try {
            s = loadSceneFile(entry.path(), defaultScene());
        } catch (const std::exception& e) {
            ADD_FAILURE() << e.what();
            continue;
        }
        // a multi-resolution scene's lattice is virtual: it makes only the bricks a view needs
        for (int d : s.lattice.dims)
            if (!s.render.lod) {
                EXPECT_LE(d, 192) << entry.path() << ": keep examples quick to render";
            }
    }
    EXPECT_GE(count, 5) << "in " << dir;
}

}  // namespace
}  // namespace fracvol
