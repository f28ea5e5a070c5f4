// `fracvol render --volume` and `fracvol info` end to end on every shared data set (../shared/data,
// read from there), and their refusals of bad input: exit code 2, one message naming the file.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "host/image/image_io.h"
#include "tests/test_support.h"

namespace fs = std::filesystem;

namespace {

using fracvol::test::runCommand;

const std::string kData = FRACVOL_SHARED_DATA;

struct DataSet {
    const char* path;  // under ../shared/data
    std::array<long long, 3> dims;
    const char* type;
};
// dims and voxel types as each folder's README.md states them
const DataSet kDataSets[] = {
    {"ct_tooth_nrrd/tooth.nhdr", {103, 94, 161}, "uint16"},
    {"ct_head_headsq_nrrd/quarter.nhdr", {64, 64, 93}, "int16"},
    {"mri_head_volpack_den/brainsmall.den", {128, 128, 84}, "uint8"},
    {"mri_head_metaimage/HeadMRVolume.mhd", {48, 62, 42}, "uint8"},
    {"mri_brain_nifti_bigendian/anatomical.nii", {33, 41, 25}, "int16"},
    {"dicom_mr_cptac_sar", {512, 512, 3}, "uint16"},
    {"sim_iron_protein_vtk/ironProt.vtk", {68, 68, 68}, "uint8"},
    {"sim_neghip_slc/neghip.slc", {66, 66, 66}, "uint8"},
    {"microscopy_arabidopsis_embryo_tiff/arabidopsis-embryo.tif", {109, 112, 106}, "uint8"},
    {"microscopy_beads_tiff/Bead_Image1_crop.tif", {150, 150, 41}, "uint8"},
};

class VolumeCliTest : public ::testing::Test {
protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("fracvol_volume_cli_" + std::to_string(getpid()) + "_" +
                                            ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(dir_);
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }
    fracvol::test::CommandResult fracvol(const std::string& args) {
        return runCommand(std::string(FRACVOL_BINARY) + " " + args, (dir_ / "stderr.txt").string());
    }
    fs::path dir_;
};

TEST_F(VolumeCliTest, InfoReportsEverySharedDataSetAsItsReadmeStates) {
    for (const DataSet& d : kDataSets) {
        const auto r = fracvol("info --json " + kData + "/" + d.path);
        ASSERT_EQ(r.code, 0) << d.path << ": " << r.err;
        const auto j = nlohmann::json::parse(r.out);
        const auto dims = j["dims"].get<std::array<long long, 3>>();
        EXPECT_EQ(dims, d.dims) << d.path;
        EXPECT_EQ(j["voxel_type"], d.type) << d.path;
        EXPECT_LT(j["values"]["min"].get<double>(), j["values"]["max"].get<double>()) << d.path;
        std::uint64_t count = 0;
        for (const auto& c : j["histogram"]["bins"]) count += c.get<std::uint64_t>();
        EXPECT_EQ(count, std::uint64_t(d.dims[0] * d.dims[1] * d.dims[2])) << d.path << ": every voxel in a bin";
        // and the text form names the dims as W x H x D
        const auto t = fracvol("info " + kData + "/" + d.path);
        ASSERT_EQ(t.code, 0) << t.err;
        EXPECT_NE(t.out.find(std::to_string(d.dims[0]) + " x " + std::to_string(d.dims[1]) + " x " +
                             std::to_string(d.dims[2])),
                  std::string::npos)
            << t.out;
    }
}

TEST_F(VolumeCliTest, EverySharedDataSetRendersSomethingWithoutAnyFlag) {
    for (const DataSet& d : kDataSets) {
        const fs::path out = dir_ / "out.exr";
        const auto r = fracvol("render --volume " + kData + "/" + d.path + " --width 64 --height 64 -o " +
                               out.string());
        ASSERT_EQ(r.code, 0) << d.path << ": " << r.err;
        EXPECT_NE(r.err.find("read "), std::string::npos) << "the line saying what was read: " << r.err;
        const fracvol::Image img = fracvol::readExr(out.string());
        double alpha = 0;
        for (std::size_t i = 3; i < img.rgba.size(); i += 4) alpha += img.rgba[i];
        const double pixels = 64.0 * 64.0;
        // something of the volume shows, and it does not fill the frame as an opaque block
        EXPECT_GT(alpha, 0.03 * pixels) << d.path;
        EXPECT_LT(alpha, 0.97 * pixels) << d.path;
    }
}

TEST_F(VolumeCliTest, BadVolumesAreRefusedWithExitCode2NamingTheFile) {
    const fs::path truncated = dir_ / "cut_16x16x16_uint8.raw";
    {
        std::ofstream f(truncated, std::ios::binary);
        f << std::string(100, 'x');
    }
    const fs::path unknown = dir_ / "volume.xyz";
    {
        std::ofstream f(unknown);
        f << "not a volume";
    }
    const fs::path missing = dir_ / "missing.nrrd";
    const fs::path flat = dir_ / "flat_16x16x1_uint8.raw";
    {
        std::ofstream f(flat, std::ios::binary);
        f << std::string(256, 'x');
    }
    for (const auto& [path, words] :
         {std::pair{truncated, "truncated"}, std::pair{unknown, "not a volume format"},
          std::pair{missing, "no such file"}, std::pair{flat, "at least 2 voxels"}}) {
        const fs::path out = dir_ / "out.png";
        const auto r = fracvol("render -q --volume " + path.string() + " -o " + out.string());
        EXPECT_EQ(r.code, 2) << path << ": " << r.err;
        EXPECT_NE(r.err.find(path.string()), std::string::npos) << r.err;
        EXPECT_NE(r.err.find(words), std::string::npos) << r.err;
        EXPECT_FALSE(fs::exists(out)) << "no output for " << path;
    }
    // a scene asking for a file without naming it
    const auto r = fracvol("render -q --set volume.source=file -o " + (dir_ / "x.png").string());
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("volume.path"), std::string::npos) << r.err;
}

TEST_F(VolumeCliTest, ASceneFilesRelativeVolumePathIsFoundBesideIt) {
    const fs::path scene = dir_ / "tooth.json";
    const fs::path rel = fs::relative(fs::path(kData) / "ct_tooth_nrrd/tooth.nhdr", dir_);
    {
        std::ofstream f(scene);
        f << R"({"volume": {"source": "file", "path": )" << nlohmann::json(rel.string()).dump()
          << R"(, "preset": "grayscale-ramp", "colormap": "viridis"}, "render": {"width": 32, "height": 32}})";
    }
    const auto r = runCommand("cd / && " + std::string(FRACVOL_BINARY) + " render -q " + scene.string() + " -o " +
                                  (dir_ / "t.png").string(),
                              (dir_ / "stderr.txt").string());
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(fs::exists(dir_ / "t.png"));
    const auto info = fracvol("info --json " + scene.string());
    ASSERT_EQ(info.code, 0) << info.err;
    EXPECT_EQ(nlohmann::json::parse(info.out)["dims"], nlohmann::json::array({103, 94, 161}));
}

}  // namespace
