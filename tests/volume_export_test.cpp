// `fracvol export` and its parts: the fractal a slab at a time (host/volume/fractal_slabs.h)
// against the flat path bit for bit, every format written and read back by the repo's own readers
// (host/volume/readers.h) with the same dims, type, geometry and voxels, the quantisation, a file's
// volume (the shared data sets, read from ../shared/data) and its rescale, the refusals (exit code
// 2, one message, nothing left behind), failures while writing, and the streaming's peak memory.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "host/common/error.h"
#include "host/render/frame_params.h"
#include "host/scene/scene.h"
#include "host/volume/fractal_slabs.h"
#include "host/volume/readers.h"
#include "host/volume/volume_writers.h"
#include "tests/test_support.h"

namespace fs = std::filesystem;

namespace fracvol {
namespace {

using volume::ExportFormat;
using volume::Volume;
using volume::VoxelType;
using Dims = std::array<int, 3>;

const std::string kData = FRACVOL_SHARED_DATA;
const char* const kExtensions[] = {"nrrd", "nhdr", "mha", "mhd", "nii", "nii.gz"};

// The small lattice of the round trips: no axis a multiple of B, so every last brick is partial.
constexpr Dims kDims{20, 17, 23};
constexpr int kBrick = 8;
const std::string kSmallScene = "--set 'lattice.dims=[20,17,23]' --set lattice.brick_size=8";

Scene sceneOf(const Dims& dims, int brick) {
    Scene s = defaultScene();
    s.lattice.dims = dims;
    s.lattice.brick_size = brick;
    return s;
}

// The flat path: the whole lattice generated at once and read back.
HostLattice flatLattice(RenderBackend& backend, const Scene& s) {
    backend.configureBricks(s.lattice.brick_size);
    backend.generateFractal(makeFractalParams(s.fractal, s.lattice));
    return backend.readLattice();
}

std::uint64_t voxelCount(const Dims& d) { return std::uint64_t(d[0]) * std::uint64_t(d[1]) * std::uint64_t(d[2]); }

// The voxels whose bits differ between `want` and `got` (count bytes each), naming the first.
std::string bitDifferences(const std::uint8_t* want, const std::uint8_t* got, std::size_t count, std::size_t bytes) {
    std::size_t differing = 0, first = 0;
    for (std::size_t i = 0; i < count; ++i)
        if (std::memcmp(want + i * bytes, got + i * bytes, bytes) != 0 && differing++ == 0) first = i;
    if (differing == 0) return {};
    return std::to_string(differing) + " of " + std::to_string(count) + " voxels differ, the first at index " +
           std::to_string(first);
}

const std::uint8_t* bytesOf(const std::vector<float>& v) { return reinterpret_cast<const std::uint8_t*>(v.data()); }

std::set<std::string> filesIn(const fs::path& dir) {
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
    return names;
}

std::string readText(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

// A spacing or origin as NIfTI-1 stores it: in float.
double asFloat(double v) { return double(float(v)); }
bool isNifti(const std::string& ext) { return ext == "nii" || ext == "nii.gz"; }

class ExportTest : public ::testing::Test {
protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("fracvol_export_" + std::to_string(getpid()) + "_" +
                                            ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(dir_);
        out_ = dir_ / "out";
        fs::create_directories(out_);
    }
    void TearDown() override { fs::remove_all(dir_); }
    test::CommandResult fracvol(const std::string& args) {
        return test::runCommand(std::string(FRACVOL_BINARY) + " " + args, (dir_ / "stderr.txt").string());
    }
    fs::path dir_;
    fs::path out_;  // what the commands write, and nothing else
};

// ---- peak memory (first: the test process is smallest before any backend is made in it) ----

// Peak resident memory (KiB) of a command: through /usr/bin/time -f %M where it exists, which
// measures the command alone; else wait4's ru_maxrss of a fork of this process, which also counts
// this process's own resident memory at the fork (an over-estimate: the check stays sound).
long peakKiB(const std::vector<std::string>& argv, const fs::path& err, int& exit_code) {
    std::vector<std::string> args = argv;
    const bool timed = ::access("/usr/bin/time", X_OK) == 0;
    if (timed) args.insert(args.begin(), {"/usr/bin/time", "-f", "%M"});
    const pid_t pid = fork();
    if (pid == 0) {
        std::vector<char*> c;
        for (auto& a : args) c.push_back(a.data());
        c.push_back(nullptr);
        const int fd = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);  // no stdio after fork
        if (fd < 0 || ::dup2(fd, 2) < 0) _exit(127);
        execv(c[0], c.data());
        _exit(127);
    }
    int status = 0;
    rusage ru{};
    wait4(pid, &status, 0, &ru);
    exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    if (!timed) return ru.ru_maxrss;
    const std::string text = readText(err);
    const std::size_t last = text.find_last_not_of("\n");
    const std::size_t line = text.rfind('\n', last);
    return std::atol(text.substr(line == std::string::npos ? 0 : line + 1).c_str());
}

TEST_F(ExportTest, A256CubedFractalStreamsInLessMemoryThanItsVolume) {
#if defined(__SANITIZE_ADDRESS__)
    // the sanitizer build's resident memory is its shadow and quarantine more than the export's
    GTEST_SKIP() << "peak memory is measured in the build without AddressSanitizer";
#endif
    // the twin, whose memory is all ours (PoCL alone takes about 100 MB resident)
    const fs::path out = out_ / "big.nrrd";
    int code = -1;
    const long kib = peakKiB({FRACVOL_BINARY, "export", "-q", "--backend", "reference", "--set",
                              "lattice.dims=[256,256,256]", "-o", out.string()},
                             dir_ / "time.txt", code);
    ASSERT_EQ(code, 0) << readText(dir_ / "time.txt");
    const std::uint64_t voxels = 256ull * 256 * 256;
    const std::uint64_t volume_bytes = voxels * sizeof(float);   // the exported volume: 64 MiB
    const std::uint64_t flat_bytes = voxels * kBytesPerVoxel;    // what the flat path would hold: 21 B/voxel
    std::printf("peak resident memory of a 256^3 export (reference backend): %ld KiB; the volume is %llu KiB, the "
                "flat path's lattice %llu KiB\n",
                kib, static_cast<unsigned long long>(volume_bytes >> 10),
                static_cast<unsigned long long>(flat_bytes >> 10));
    EXPECT_GT(kib, 0);
    EXPECT_LT(std::uint64_t(kib) << 10, volume_bytes);
    // and it wrote the whole volume, periods too
    EXPECT_GT(fs::file_size(out), volume_bytes);
    EXPECT_GT(fs::file_size(out_ / "big_periods.nrrd"), voxels);
}

// ---- the fractal's slabs against the flat path ----

struct SlabCase {
    Dims dims;
    int brick;
};
// Partial last bricks on every axis; (n - 1) a multiple of B (the last brick then owns B + 1
// voxels); the smallest lattice (2 voxels: one brick, one cell); more bricks than a batch of 32.
const SlabCase kSlabCases[] = {{{20, 17, 23}, 8}, {{17, 9, 33}, 8}, {{3, 5, 2}, 4}, {{37, 29, 41}, 4}, {{40, 33, 65}, 32}};

void expectSlabsEqualFlatPath(RenderBackend& backend, const char* name) {
    for (const SlabCase& c : kSlabCases) {
        SCOPED_TRACE(std::string(name) + " " + std::to_string(c.dims[0]) + "x" + std::to_string(c.dims[1]) + "x" +
                     std::to_string(c.dims[2]) + " B = " + std::to_string(c.brick));
        Scene s = sceneOf(c.dims, c.brick);
        s.fractal.max_iterations = 24;
        const HostLattice flat = flatLattice(backend, s);
        volume::FractalSlabs slabs(backend, makeFractalParams(s.fractal, s.lattice), c.brick);
        std::vector<float> values;
        std::vector<std::uint8_t> periods;
        volume::FractalSlab slab;
        int rows = 0;
        for (int k = 0; k < slabs.count(); ++k) {
            slabs.produce(k, true, slab, [&](int done) { rows = done; });
            EXPECT_EQ(slab.z0, int(values.size() / (std::size_t(c.dims[0]) * c.dims[1]))) << "slabs in z order";
            EXPECT_LE(slab.planes, c.brick + 1) << "a slab is at most B + 1 planes";
            EXPECT_EQ(rows, slabs.rowsPerSlab());
            values.insert(values.end(), slab.values.begin(), slab.values.end());
            periods.insert(periods.end(), slab.periods.begin(), slab.periods.end());
        }
        ASSERT_EQ(values.size(), voxelCount(c.dims));
        ASSERT_EQ(periods.size(), voxelCount(c.dims));
        EXPECT_EQ(bitDifferences(bytesOf(flat.values), bytesOf(values), values.size(), 4), "") << "values";
        EXPECT_EQ(bitDifferences(flat.periods.data(), periods.data(), periods.size(), 1), "") << "periods";
        // without periods: the same values, no period bytes
        slabs.produce(0, false, slab);
        EXPECT_TRUE(slab.periods.empty());
        EXPECT_EQ(bitDifferences(bytesOf(flat.values), bytesOf(slab.values), slab.values.size(), 4), "");
    }
}

TEST(FractalSlabsTest, EqualTheFlatPathBitForBitOnTheTwin) {
    auto b = test::referenceBackend();
    expectSlabsEqualFlatPath(*b, "reference");
}

TEST(FractalSlabsTest, EqualTheFlatPathBitForBitOnOpenCl) {
    auto b = test::openclBackend();
    expectSlabsEqualFlatPath(*b, "opencl");
}

TEST(FractalSlabsTest, TheDefaultSceneHasPeriodsToCompare) {
    // the comparisons above mean something for periods only if some voxel has one
    auto b = test::referenceBackend();
    const HostLattice flat = flatLattice(*b, sceneOf(kDims, kBrick));
    EXPECT_GT(std::count_if(flat.periods.begin(), flat.periods.end(), [](std::uint8_t p) { return p > 0; }), 0);
}

// ---- every format, written by the command and read back ----

void expectFractalGeometry(const volume::VolumeHeader& h, const std::string& ext) {
    EXPECT_EQ(h.dims, (std::array<std::int64_t, 3>{kDims[0], kDims[1], kDims[2]}));
    const Scene s = sceneOf(kDims, kBrick);
    for (int a = 0; a < 3; ++a) {
        const double spacing = (s.lattice.box_max[a] - s.lattice.box_min[a]) / (kDims[a] - 1);
        EXPECT_EQ(h.spacing[a], isNifti(ext) ? asFloat(spacing) : spacing) << "axis " << a;
        EXPECT_EQ(h.origin[a], isNifti(ext) ? asFloat(s.lattice.box_min[a]) : s.lattice.box_min[a]) << "axis " << a;
        for (int r = 0; r < 3; ++r) EXPECT_EQ(h.direction[a][r], a == r ? 1.0 : 0.0) << "direction " << a << ", " << r;
    }
    EXPECT_TRUE(h.spacing_known);
}

TEST_F(ExportTest, EveryFormatReadsBackAsTheFlatPathsLatticeBitForBit) {
    auto backend = test::openclBackend();  // the command's default backend, so bit-identical to it
    const HostLattice flat = flatLattice(*backend, sceneOf(kDims, kBrick));
    for (const std::string ext : kExtensions) {
        SCOPED_TRACE(ext);
        const fs::path out = out_ / ("fractal." + ext), periods = out_ / ("fractal_periods." + ext);
        const auto r = fracvol("export -q " + kSmallScene + " -o " + out.string());
        ASSERT_EQ(r.code, 0) << r.err;
        EXPECT_EQ(r.err, "") << "-q: nothing on stderr";
        std::set<std::string> want{out.filename().string(), periods.filename().string()};
        if (ext == "nhdr" || ext == "mhd") want.insert({"fractal.raw", "fractal_periods.raw"});
        EXPECT_EQ(filesIn(out_), want) << "the volume, its periods, their data files, and no temporary";

        const Volume v = volume::readVolume(out, std::nullopt, {});
        EXPECT_EQ(v.header.type, VoxelType::Float32);
        expectFractalGeometry(v.header, ext);
        ASSERT_EQ(v.voxels.size(), flat.values.size() * sizeof(float));
        EXPECT_EQ(bitDifferences(bytesOf(flat.values), v.voxels.data(), flat.values.size(), 4), "");

        const Volume p = volume::readVolume(periods, std::nullopt, {});
        EXPECT_EQ(p.header.type, VoxelType::UInt8);
        expectFractalGeometry(p.header, ext);
        ASSERT_EQ(p.voxels.size(), flat.periods.size());
        EXPECT_EQ(bitDifferences(flat.periods.data(), p.voxels.data(), flat.periods.size(), 1), "");
        for (const auto& f : want) fs::remove(out_ / f);
    }
}

TEST_F(ExportTest, TheTwinExportsItsOwnFlatPathBitForBit) {
    auto backend = test::referenceBackend();
    const HostLattice flat = flatLattice(*backend, sceneOf(kDims, kBrick));
    const fs::path out = out_ / "twin.nrrd";
    const auto r = fracvol("export -q --backend reference --no-periods " + kSmallScene + " -o " + out.string());
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(filesIn(out_), std::set<std::string>{"twin.nrrd"}) << "--no-periods: no periods file";
    const Volume v = volume::readVolume(out, std::nullopt, {});
    ASSERT_EQ(v.voxels.size(), flat.values.size() * sizeof(float));
    EXPECT_EQ(bitDifferences(bytesOf(flat.values), v.voxels.data(), flat.values.size(), 4), "");
}

TEST_F(ExportTest, InfoAndRenderReadTheExportBack) {
    const fs::path out = out_ / "fractal.nii.gz";
    ASSERT_EQ(fracvol("export -q " + kSmallScene + " -o " + out.string()).code, 0);
    const auto info = fracvol("info --json " + out.string());
    ASSERT_EQ(info.code, 0) << info.err;
    const auto j = nlohmann::json::parse(info.out);
    EXPECT_EQ(j["dims"].get<std::vector<int>>(), (std::vector<int>{kDims[0], kDims[1], kDims[2]}));
    EXPECT_EQ(j["voxel_type"], "float32");
    EXPECT_EQ(j["orientation"], "LPS");
    EXPECT_EQ(j["values"]["max"].get<double>(), 1.0) << "the escape field is 1 inside the set";
    const fs::path image = dir_ / "render.png";
    const auto render = fracvol("render -q --width 32 --height 32 --volume " + out.string() + " -o " + image.string());
    EXPECT_EQ(render.code, 0) << render.err;
    EXPECT_TRUE(fs::exists(image));
}

// ---- --type ----

TEST_F(ExportTest, TypeQuantisesTheFieldsUnitRangeRoundingToNearest) {
    auto backend = test::openclBackend();
    const HostLattice flat = flatLattice(*backend, sceneOf(kDims, kBrick));
    for (const auto& [name, type, max] : {std::tuple{"uint8", VoxelType::UInt8, 255.0},
                                          std::tuple{"uint16", VoxelType::UInt16, 65535.0}}) {
        SCOPED_TRACE(name);
        const fs::path out = out_ / (std::string(name) + ".mha");
        const auto r = fracvol("export -q --no-periods --type " + std::string(name) + " " + kSmallScene + " -o " +
                               out.string());
        ASSERT_EQ(r.code, 0) << r.err;
        const Volume v = volume::readVolume(out, std::nullopt, {});
        ASSERT_EQ(v.header.type, type);
        ASSERT_EQ(std::size_t(v.voxelCount()), flat.values.size());
        std::size_t wrong = 0;
        double top = 0;
        for (std::size_t i = 0; i < flat.values.size(); ++i) {
            const double want = std::round(std::clamp(double(flat.values[i]), 0.0, 1.0) * max);
            wrong += v.value(std::int64_t(i)) != want;
            top = std::max(top, v.value(std::int64_t(i)));
        }
        EXPECT_EQ(wrong, 0u) << "voxels not round(clamp(v, 0, 1) x " << max << ")";
        EXPECT_EQ(top, max) << "the set's inside (1) is the type's maximum";
    }
}

TEST(QuantiseTest, ClampsRoundsHalfUpAndTakesNanAsZero) {
    const std::vector<float> in{-0.5f, 0.0f, 0.5f, 0.25f, 1.0f, 2.0f, NAN};
    std::vector<std::uint8_t> u8(in.size());
    volume::quantiseField(in.data(), in.size(), VoxelType::UInt8, u8.data());
    EXPECT_EQ(u8, (std::vector<std::uint8_t>{0, 0, 128, 64, 255, 255, 0}));  // 127.5 -> 128, 63.75 -> 64
    std::vector<std::uint8_t> u16(in.size() * 2);
    volume::quantiseField(in.data(), in.size(), VoxelType::UInt16, u16.data());
    std::vector<std::uint16_t> got(in.size());
    std::memcpy(got.data(), u16.data(), u16.size());
    EXPECT_EQ(got, (std::vector<std::uint16_t>{0, 0, 32768, 16384, 65535, 65535, 0}));
    EXPECT_THROW(volume::quantiseField(in.data(), in.size(), VoxelType::Int16, u16.data()), RuntimeError);
}

// ---- a file's volume ----

struct SharedSet {
    const char* path;  // under ../shared/data
    VoxelType type;
};
// axis-aligned (LPS), flipped axes (LAS, a negative z) and a detached big-endian NRRD
const SharedSet kSharedSets[] = {
    {"mri_head_metaimage/HeadMRVolume.mhd", VoxelType::UInt8},
    {"ct_tooth_nrrd/tooth.nhdr", VoxelType::UInt16},
    {"mri_brain_nifti_bigendian/anatomical.nii", VoxelType::Int16},
    {"ct_head_headsq_nrrd/quarter.nhdr", VoxelType::Int16},
};

// Geometry equal, in NIfTI's float where the export is NIfTI.
void expectSameGeometry(const volume::VolumeHeader& want, const volume::VolumeHeader& got, const std::string& ext) {
    EXPECT_EQ(got.dims, want.dims);
    const auto stored = [&](double v) { return isNifti(ext) ? asFloat(v) : v; };
    for (int a = 0; a < 3; ++a) {
        EXPECT_EQ(got.spacing[a], stored(want.spacing[a])) << "spacing " << a;
        EXPECT_EQ(got.origin[a], stored(want.origin[a])) << "origin " << a;
        for (int r = 0; r < 3; ++r) EXPECT_EQ(got.direction[a][r], want.direction[a][r]) << "direction " << a << ", " << r;
    }
}

TEST_F(ExportTest, SharedDataSetsReadBackAsTheyWereRead) {
    for (const SharedSet& set : kSharedSets) {
        const fs::path src = fs::path(kData) / set.path;
        const Volume want = volume::readVolume(src, std::nullopt, {});
        ASSERT_EQ(want.header.type, set.type) << set.path;
        for (const std::string ext : kExtensions) {
            SCOPED_TRACE(std::string(set.path) + " as ." + ext);
            const fs::path out = out_ / ("file." + ext);
            const auto r = fracvol("export -q --volume " + src.string() + " -o " + out.string());
            ASSERT_EQ(r.code, 0) << r.err;
            std::set<std::string> files{out.filename().string()};
            if (ext == "nhdr" || ext == "mhd") files.insert("file.raw");
            EXPECT_EQ(filesIn(out_), files) << "a file's volume has no periods file";
            const Volume got = volume::readVolume(out, std::nullopt, {});
            EXPECT_EQ(got.header.type, set.type) << "the stored type";
            expectSameGeometry(want.header, got.header, ext);
            ASSERT_EQ(got.voxels.size(), want.voxels.size());
            EXPECT_EQ(bitDifferences(want.voxels.data(), got.voxels.data(), want.voxels.size(), 1), "");
            for (const auto& f : files) fs::remove(out_ / f);
        }
    }
}

TEST_F(ExportTest, TypeConvertsAFilesValuesRoundedAndClamped) {
    const fs::path src = fs::path(kData) / "ct_tooth_nrrd/tooth.nhdr";
    const Volume want = volume::readVolume(src, std::nullopt, {});
    const fs::path out = out_ / "tooth8.nrrd";
    const auto r = fracvol("export -q --type uint8 --volume " + src.string() + " -o " + out.string());
    ASSERT_EQ(r.code, 0) << r.err;
    const Volume got = volume::readVolume(out, std::nullopt, {});
    ASSERT_EQ(got.header.type, VoxelType::UInt8);
    ASSERT_EQ(got.voxelCount(), want.voxelCount());
    std::size_t wrong = 0, clamped = 0;
    for (std::int64_t i = 0; i < want.voxelCount(); ++i) {
        wrong += got.value(i) != std::min(want.value(i), 255.0);
        clamped += want.value(i) > 255.0;
    }
    EXPECT_EQ(wrong, 0u);
    EXPECT_GT(clamped, 0u) << "the tooth's values reach 1300: some are clamped";
}

// A volume as DICOM gives one: int16 stored, a rescale to physical values, an oblique frame.
Volume rescaledVolume() {
    volume::VolumeHeader h;
    h.dims = {5, 4, 3};
    h.type = VoxelType::Int16;
    h.spacing = {0.5, 0.75, 2.0};
    h.origin = {10.0, -20.0, 30.0};
    const double c = std::cos(0.5), s = std::sin(0.5);
    h.direction = {{{c, s, 0}, {-s, c, 0}, {0, 0, 1}}};
    h.rescale_slope = 2.0;
    h.rescale_intercept = -1024.0;
    Volume v = volume::allocateVolume(h, "rescaled", {});
    for (std::int64_t i = 0; i < v.voxelCount(); ++i) {
        const auto stored = static_cast<std::int16_t>(i * 37 - 500);
        std::memcpy(v.voxels.data() + 2 * i, &stored, 2);
    }
    return v;
}

void writeFile(const Volume& v, const fs::path& out, std::optional<VoxelType> type = std::nullopt) {
    const volume::ExportHeader h = volume::fileExportHeader(v.header, volume::exportFormatFor(out), type);
    volume::writeVolumes({{out, h}}, [&](const std::vector<volume::VolumeWriter*>& w) { volume::writeFileVolume(v, *w[0]); });
}

TEST_F(ExportTest, ARescaleIsAppliedIntoFloatOrKeptAsNiftisScl) {
    const Volume v = rescaledVolume();
    for (const std::string ext : kExtensions) {
        SCOPED_TRACE(ext);
        const fs::path out = out_ / ("rescaled." + ext);
        writeFile(v, out);
        const Volume got = volume::readVolume(out, std::nullopt, {});
        if (isNifti(ext) && got.header.type != VoxelType::Float32) {
            // a reader that keeps scl_slope / scl_inter as the rescale (ITK would apply it into float32)
            EXPECT_EQ(got.header.type, VoxelType::Int16);
            EXPECT_EQ(got.header.rescale_slope, 2.0);
            EXPECT_EQ(got.header.rescale_intercept, -1024.0);
        } else {
            EXPECT_EQ(got.header.type, VoxelType::Float32) << "the rescale applied";
        }
        EXPECT_EQ(got.header.dims, v.header.dims);
        const double tolerance = isNifti(ext) ? 1e-6 : 1e-15;
        for (int a = 0; a < 3; ++a) {
            EXPECT_NEAR(got.header.spacing[a], v.header.spacing[a], tolerance) << "spacing " << a;
            EXPECT_NEAR(got.header.origin[a], v.header.origin[a], tolerance * 30) << "origin " << a;
            for (int r = 0; r < 3; ++r)
                EXPECT_NEAR(got.header.direction[a][r], v.header.direction[a][r], tolerance) << "direction " << a << r;
        }
        std::size_t wrong = 0;
        for (std::int64_t i = 0; i < v.voxelCount(); ++i) wrong += got.value(i) != v.value(i);
        EXPECT_EQ(wrong, 0u) << "physical values";
        if (ext == "nii") {
            const std::string bytes = readText(out);
            std::int16_t datatype = 0;
            std::memcpy(&datatype, bytes.data() + 70, 2);
            EXPECT_EQ(datatype, 4) << "NIfTI keeps the stored int16 (DT_SIGNED_SHORT) and writes the rescale";
        }
        for (const auto& f : filesIn(out_)) fs::remove(out_ / f);
    }
}

// ---- refusals: exit code 2, one message, nothing left behind ----

void expectRefused(const test::CommandResult& r, const std::string& names) {
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(r.err.rfind("fracvol: error: ", 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one message: " << r.err;
    EXPECT_NE(r.err.find(names), std::string::npos) << "names " << names << ": " << r.err;
    EXPECT_EQ(r.out, "");
}

TEST_F(ExportTest, BadInputIsRefusedWithExitCode2AndLeavesNothing) {
    const std::string o = out_.string();
    fs::create_directories(out_ / "taken_periods.nrrd");  // where the periods file would go
    std::ofstream(out_ / "plain") << "a file, not a directory";
    const std::set<std::string> before = filesIn(out_);
    const struct {
        std::string args;
        std::string names;
    } cases[] = {
        {"-o " + o + "/x.png", "x.png"},
        {"-o " + o + "/x.png", ".nii.gz"},  // the extensions understood
        {"-o " + o + "/noextension", "noextension"},
        {"-o " + o + "/missing/x.nrrd", "missing"},
        {"-o " + o + "/plain/x.nrrd", "plain"},
        {"-o " + o + "/taken.nrrd", "taken_periods.nrrd"},
        {"--set 'lattice.dims=[1,2,3]' -o " + o + "/x.nrrd", "lattice.dims"},
        {o + "/no_such_scene.json -o " + o + "/x.nrrd", "no_such_scene.json"},
        {"--type int7 -o " + o + "/x.nrrd", "--type"},
        {"--volume " + o + "/no_such_volume.nrrd -o " + o + "/x.nrrd", "no_such_volume.nrrd"},
        {"--backend vulkan -o " + o + "/x.nrrd", "--backend"},
    };
    for (const auto& c : cases) {
        SCOPED_TRACE(c.args);
        expectRefused(fracvol("export " + kSmallScene + " " + c.args), c.names);
        EXPECT_EQ(filesIn(out_), before) << "no output and no temporary left";
    }
    if (geteuid() != 0) {  // root writes anywhere
        const fs::path locked = dir_ / "locked";
        fs::create_directories(locked);
        fs::permissions(locked, fs::perms::owner_read | fs::perms::owner_exec);
        expectRefused(fracvol("export " + kSmallScene + " -o " + (locked / "x.nrrd").string()), "locked");
        EXPECT_TRUE(fs::is_empty(locked));
        fs::permissions(locked, fs::perms::owner_all);
    }
}

// ---- failures while writing ----

TEST_F(ExportTest, AFailureWhileWritingLeavesNoFileAndKeepsWhatWasThere) {
    const Volume v = rescaledVolume();
    for (const std::string ext : kExtensions) {
        SCOPED_TRACE(ext);
        const fs::path out = out_ / ("x." + ext);
        std::ofstream(out) << "what was there";
        volume::ExportHeader h = volume::fileExportHeader(v.header, volume::exportFormatFor(out), std::nullopt);
        const std::vector<volume::VolumeOutput> outputs{{out, h}, {volume::periodsPathFor(out, volume::exportFormatFor(out)), h}};
        // planes in the type the header writes (float32 for a rescaled volume in most formats)
        const std::vector<std::uint8_t> planes(std::size_t(v.voxelCount()) * volume::voxelBytes(h.type) + 64, 0);
        // the producer fails after some planes
        EXPECT_THROW(volume::writeVolumes(outputs,
                                          [&](const std::vector<volume::VolumeWriter*>& w) {
                                              w[0]->writePlanes(planes.data(), 1);
                                              w[1]->writePlanes(planes.data(), 2);
                                              throw RuntimeError("the device went away");
                                          }),
                     RuntimeError);
        EXPECT_EQ(filesIn(out_), std::set<std::string>{out.filename().string()}) << "no temporary, no periods file";
        EXPECT_EQ(readText(out), "what was there");
        // too few planes: refused at the end, before anything is renamed into place
        EXPECT_THROW(volume::writeVolumes(outputs, [&](const std::vector<volume::VolumeWriter*>& w) {
                         w[0]->writePlanes(planes.data(), 3);
                         w[1]->writePlanes(planes.data(), 2);
                     }),
                     RuntimeError);
        EXPECT_EQ(filesIn(out_), std::set<std::string>{out.filename().string()});
        EXPECT_EQ(readText(out), "what was there");
        // too many: refused at once
        EXPECT_THROW(volume::writeVolumes(outputs, [&](const std::vector<volume::VolumeWriter*>& w) {
                         w[0]->writePlanes(planes.data(), 4);
                     }),
                     RuntimeError);
        EXPECT_EQ(readText(out), "what was there");
        fs::remove(out);
    }
}

TEST(ExportNamesTest, FormatsByExtensionAndTheirCompanionFiles) {
    EXPECT_EQ(volume::exportFormatFor("a/b.NRRD"), ExportFormat::Nrrd);
    EXPECT_EQ(volume::exportFormatFor("b.nii.gz"), ExportFormat::NiftiGzip);
    EXPECT_EQ(volume::exportFormatFor("b.Mhd"), ExportFormat::MetaImageDetached);
    EXPECT_THROW(volume::exportFormatFor("b.gz"), InputError);
    EXPECT_EQ(volume::exportFiles("d/v.nhdr", ExportFormat::NrrdDetached),
              (std::vector<fs::path>{"d/v.nhdr", "d/v.raw"}));
    EXPECT_EQ(volume::exportFiles("d/v.mha", ExportFormat::MetaImage), (std::vector<fs::path>{"d/v.mha"}));
    EXPECT_EQ(volume::periodsPathFor("d/v.nii.gz", ExportFormat::NiftiGzip), fs::path("d/v_periods.nii.gz"));
    EXPECT_EQ(volume::periodsPathFor("v.MHD", ExportFormat::MetaImageDetached), fs::path("v_periods.MHD"));
}

TEST(ExportHeaderTest, NiftiMapsLpsToRasAsItkDoes) {
    volume::ExportHeader h;
    h.dims = {4, 5, 6};
    h.spacing = {0.5, 2.0, 3.0};
    h.origin = {1.0, 2.0, 3.0};
    const std::vector<std::uint8_t> b = volume::niftiHeader(h, "x.nii");
    ASSERT_EQ(b.size(), 352u);
    const auto f = [&](std::size_t at) {
        float v;
        std::memcpy(&v, b.data() + at, 4);
        return v;
    };
    // srow_x = (-0.5, 0, 0, -1), srow_y = (0, -2, 0, -2), srow_z = (0, 0, 3, 3)
    EXPECT_EQ((std::array<float, 12>{f(280), f(284), f(288), f(292), f(296), f(300), f(304), f(308), f(312), f(316),
                                     f(320), f(324)}),
              (std::array<float, 12>{-0.5f, 0, 0, -1, 0, -2, 0, -2, 0, 0, 3, 3}));
    // the qform: 180 degrees about z (b, c, d) = (0, 0, 1), qfac 1
    EXPECT_EQ((std::array<float, 4>{f(256), f(260), f(264), f(76)}), (std::array<float, 4>{0, 0, 1, 1}));
    h.dims = {40000, 2, 2};
    EXPECT_THROW(volume::niftiHeader(h, "x.nii"), InputError);
}

}  // namespace
}  // namespace fracvol
