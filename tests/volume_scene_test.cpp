// A file's volume made into a scene: presets, colormaps (ParaView's files too), the window, the
// placement of the visible part, and the refusals of volumes that cannot be rendered.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "host/common/error.h"
#include "host/scene/scene_enums.h"
#include "host/volume/presets.h"
#include "host/volume/volume_scene.h"
#include "host/volume/volume_stats.h"

namespace fracvol::volume {
namespace {

namespace fs = std::filesystem;

// uint8 voxels f(x, y, z)
Volume makeVolume(std::array<std::int64_t, 3> dims, const std::function<std::uint8_t(int, int, int)>& f) {
    VolumeHeader h;
    h.format = "test";
    h.dims = dims;
    Volume v = allocateVolume(h, "test", {});
    std::uint8_t* out = v.voxels.data();
    for (int z = 0; z < dims[2]; ++z)
        for (int y = 0; y < dims[1]; ++y)
            for (int x = 0; x < dims[0]; ++x) *out++ = f(x, y, z);
    return v;
}

Scene fileScene() {
    Scene s = defaultScene();
    s.volume.source = VolumeSource::File;
    s.volume.path = "test";
    return s;
}

TEST(VolumePresets, EveryPresetNameTheSceneAcceptsIsDefined) {
    const Volume v = makeVolume({8, 8, 8}, [](int x, int, int) { return std::uint8_t(x * 30); });
    const VolumeStats s = volumeStats(v);
    for (const char* name : scene_io::kPresetNames) {
        if (std::string(name) == "none") continue;
        const ResolvedPreset p = resolvePreset(name, v.header, s, std::nullopt, "");
        EXPECT_LT(p.window[0], p.window[1]) << name;
        ASSERT_GE(p.points.size(), 2u) << name;
        for (std::size_t i = 1; i < p.points.size(); ++i) EXPECT_GT(p.points[i].value, p.points[i - 1].value) << name;
        EXPECT_EQ(p.points.front().value, 0.0) << name;
        EXPECT_EQ(p.points.back().value, 1.0) << name;
    }
    for (const char* name : scene_io::kColormapNames) EXPECT_GE(colormapNamed(name).points.size(), 2u) << name;
}

TEST(VolumePresets, AutoFollowsTheModalityAndAWindowReplacesThePresets) {
    Volume v = makeVolume({8, 8, 8}, [](int x, int, int) { return std::uint8_t(x * 30); });
    const VolumeStats s = volumeStats(v);
    v.header.modality = "CT";
    EXPECT_EQ(resolvePreset("auto", v.header, s, std::nullopt, "").name, "ct-bone");
    v.header.modality = "MR";
    EXPECT_EQ(resolvePreset("auto", v.header, s, std::nullopt, "").name, "mri-t1-head");
    v.header.modality = "";
    const ResolvedPreset p = resolvePreset("auto", v.header, s, std::array<double, 2>{40, 400}, "");
    EXPECT_EQ(p.name, "grayscale-ramp");
    EXPECT_EQ(p.window, (std::array<double, 2>{-160, 240}));
    // the data-driven window spans the minimum to the 99.9th percentile
    const ResolvedPreset d = resolvePreset("grayscale-ramp", v.header, s, std::nullopt, "");
    EXPECT_EQ(d.window[0], 0.0);
    EXPECT_GT(d.window[1], 200.0);
    EXPECT_LE(d.window[1], 210.0);
}

TEST(VolumePresets, AColormapReplacesThePresetsColours) {
    const Volume v = makeVolume({8, 8, 8}, [](int x, int, int) { return std::uint8_t(x * 30); });
    const ResolvedPreset p = resolvePreset("ct-bone", v.header, volumeStats(v), std::nullopt, "viridis");
    // viridis starts at #440154 and ends at #fde725
    EXPECT_NEAR(p.points.front().rgba[0], 0x44 / 255.0, 1e-9);
    EXPECT_NEAR(p.points.back().rgba[2], 0x25 / 255.0, 1e-9);
    // the opacity stays the preset's: transparent below 150 HU
    EXPECT_EQ(p.points.front().rgba[3], 0.0);
    EXPECT_GT(p.points.back().rgba[3], 0.5);
}

class ParaViewColormap : public ::testing::Test {
protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("fracvol_colormap_" + std::to_string(getpid()));
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }
    std::string write(const std::string& name, const std::string& text) {
        const fs::path p = dir_ / name;
        std::ofstream(p) << text;
        return p.string();
    }
    fs::path dir_;
};

TEST_F(ParaViewColormap, RGBPointsAreRescaledOntoTheWindow) {
    // as ParaView exports one: a list of maps, x in the data's units
    const std::string path = write("map.json", R"([{"ColorSpace": "RGB", "Name": "Test map",
        "RGBPoints": [-100, 0, 0, 1,  0, 0, 1, 0,  300, 1, 0, 0]}])");
    const Colormap c = colormapNamed(path);
    EXPECT_EQ(c.name, "Test map");
    ASSERT_EQ(c.points.size(), 3u);
    EXPECT_DOUBLE_EQ(c.points[1].first, 0.25);
    EXPECT_EQ(c.at(0.25), (Vec3{0, 1, 0}));
    const Vec3 mid = c.at(0.125);
    EXPECT_NEAR(mid[1], 0.5, 1e-12);
    EXPECT_NEAR(mid[2], 0.5, 1e-12);
}

TEST_F(ParaViewColormap, BadFilesAreRefusedNamingTheFile) {
    for (const auto& [name, text, words] : {
             std::tuple{"broken.json", std::string("[{\"RGBPoints\": [0, 0, 0"), "malformed JSON"},
             std::tuple{"none.json", std::string("[{\"Name\": \"x\"}]"), "RGBPoints"},
             std::tuple{"short.json", std::string("{\"RGBPoints\": [0, 1, 1, 1]}"), "at least two points"},
             std::tuple{"range.json", std::string("{\"RGBPoints\": [0, 1, 1, 1, 1, 2, 0, 0]}"), "[0, 1]"},
             std::tuple{"order.json", std::string("{\"RGBPoints\": [1, 1, 1, 1, 0, 0, 0, 0]}"), "sorted"},
         }) {
        const std::string path = write(name, text);
        try {
            colormapNamed(path);
            ADD_FAILURE() << name << " was accepted";
        } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
            EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
        }
    }
    EXPECT_THROW(colormapNamed((dir_ / "missing.json").string()), InputError);
    EXPECT_THROW(colormapNamed("rainbow"), InputError);
}

TEST(VolumeScene, TheVisiblePartIsCentredAndFramed) {
    // a bright cube in one corner of a dark 40^3 volume, spacing 1: the scene centres the cube
    const Volume v = makeVolume({40, 40, 40}, [](int x, int y, int z) {
        return std::uint8_t(x >= 25 && x < 35 && y >= 5 && y < 15 && z >= 20 && z < 30 ? 200 : 0);
    });
    const VolumeScene vs = sceneForVolume(fileScene(), v, volumeStats(v));
    const auto& l = vs.scene.lattice;
    EXPECT_EQ(l.dims, (std::array<int, 3>{40, 40, 40}));
    // the cube's voxels 24..35 (a voxel of margin), centre 29.5, half-diagonal sqrt(3) * 5.5 -> 1.2
    const double k = 1.2 / (std::sqrt(3.0) * 5.5);
    const std::array<double, 3> centre{29.5, 9.5, 24.5};
    for (int a = 0; a < 3; ++a) {
        EXPECT_NEAR(l.box_min[a], -centre[a] * k, 1e-9) << a;
        EXPECT_NEAR(l.box_max[a], (39 - centre[a]) * k, 1e-9) << a;
    }
    EXPECT_NEAR(vs.world_per_scene_unit, 1 / k, 1e-9);
    EXPECT_FALSE(vs.scene.transfer.color_by_period);
}

TEST(VolumeScene, TheOrientationIsMadeOrthonormal) {
    Volume v = makeVolume({4, 4, 4}, [](int x, int, int) { return std::uint8_t(x); });
    // a sheared k axis (gantry tilt): drawn unsheared
    v.header.direction = {{{1, 0, 0}, {0, 1, 0}, {0, 0.2, 0.98}}};
    const VolumeScene vs = sceneForVolume(fileScene(), v, volumeStats(v));
    const auto& ax = vs.scene.lattice.axes;
    for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) {
            const double d = ax[a][0] * ax[b][0] + ax[a][1] * ax[b][1] + ax[a][2] * ax[b][2];
            EXPECT_NEAR(d, a == b ? 1.0 : 0.0, 1e-12) << a << "," << b;
        }
    v.header.direction = {{{1, 0, 0}, {1, 0, 0}, {0, 0, 1}}};
    EXPECT_THROW(sceneForVolume(fileScene(), v, volumeStats(v)), InputError);
}

TEST(VolumeScene, VolumesThatCannotBeRenderedAreRefused) {
    const auto refused = [](const Volume& v, const char* words) {
        try {
            sceneForVolume(fileScene(), v, volumeStats(v));
            ADD_FAILURE() << words << ": accepted";
        } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
            EXPECT_EQ(std::string(e.what()).rfind("test: ", 0), 0u) << "names the file: " << e.what();
        }
    };
    refused(makeVolume({16, 16, 1}, [](int, int, int) { return std::uint8_t(1); }), "at least 2 voxels");
    VolumeHeader h;
    h.dims = {4, 4, 4};
    h.type = VoxelType::Float32;
    Volume f = allocateVolume(h, "test", {});
    float* d = reinterpret_cast<float*>(f.voxels.data());
    for (int i = 0; i < 64; ++i) d[i] = float(i);
    d[21] = std::nanf("");
    refused(f, "NaN or infinite (the first at x, y, z = 1, 1, 1)");
}

}  // namespace
}  // namespace fracvol::volume
