// The NRRD and raw readers: the shared data sets (checked bit for bit against their raw bytes,
// read here independently) and small files every test crafts in a temporary directory.
#include <gtest/gtest.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>
#include <vector>

#include "host/common/error.h"
#include "host/volume/readers.h"

namespace {

namespace fs = std::filesystem;
using namespace fracvol::volume;
using fracvol::InputError;

const fs::path kShared = FRACVOL_SHARED_DATA;

using Bytes = std::vector<std::uint8_t>;

Bytes bytesOfFile(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    EXPECT_TRUE(in) << path;
    return Bytes(std::istreambuf_iterator<char>(in), {});
}

void writeFile(const fs::path& path, const std::string& text, const Bytes& bytes = {}) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(text.data(), std::streamsize(text.size()));
    out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    ASSERT_TRUE(out.good()) << path;
}

Bytes operator+(Bytes a, const Bytes& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
}

// FNV-1a 64 over bytes: the checksums below were computed by an independent Python script over the
// data sets' files (byte-swapped for the big-endian tooth), whose sha256 match their READMEs.
std::uint64_t fnv1a(const std::uint8_t* data, std::size_t size) {
    std::uint64_t h = 0xcbf29ce484222325ull;
    for (std::size_t i = 0; i < size; ++i) h = (h ^ data[i]) * 0x100000001b3ull;
    return h;
}

// The values in `order`, as a file stores them.
template <typename T>
Bytes stored(const std::vector<T>& values, ByteOrder order) {
    Bytes out(values.size() * sizeof(T));
    std::memcpy(out.data(), values.data(), out.size());
    if ((order == ByteOrder::Little) != hostIsLittleEndian()) swapBytes(out.data(), values.size(), sizeof(T));
    return out;
}

Bytes gzipped(const Bytes& raw) {
    z_stream z{};
    EXPECT_EQ(deflateInit2(&z, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY), Z_OK);  // 15 + 16: gzip
    Bytes out(deflateBound(&z, uLong(raw.size())) + 32);
    z.next_in = const_cast<Bytef*>(raw.data());
    z.avail_in = uInt(raw.size());
    z.next_out = out.data();
    z.avail_out = uInt(out.size());
    EXPECT_EQ(deflate(&z, Z_FINISH), Z_STREAM_END);
    out.resize(z.total_out);
    deflateEnd(&z);
    return out;
}

std::pair<double, double> valueRange(const Volume& v) {
    double lo = v.value(0), hi = lo;
    for (std::int64_t i = 1; i < v.voxelCount(); ++i) {
        lo = std::min(lo, v.value(i));
        hi = std::max(hi, v.value(i));
    }
    return {lo, hi};
}

Bytes voxelsOf(const Volume& v) { return Bytes(v.voxels.data(), v.voxels.data() + v.voxels.size()); }

// The message of the InputError `f` throws; fails the test when it throws none.
std::string inputErrorOf(const std::function<void()>& f) {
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

#define EXPECT_INPUT_ERROR(expr, path, problem)                                   \
    do {                                                                          \
        const std::string message_ = inputErrorOf([&] { (void)(expr); });         \
        EXPECT_NE(message_.find((path).string()), std::string::npos) << message_; \
        EXPECT_NE(message_.find(problem), std::string::npos) << message_;         \
    } while (0)

// ---- the shared data sets ----

TEST(NrrdSharedData, ToothIsItsBigEndianRawFileByteSwapped) {
    const fs::path header = kShared / "ct_tooth_nrrd/tooth.nhdr";
    const Volume v = readNrrd(header, {});
    EXPECT_EQ(v.header.dims, (std::array<std::int64_t, 3>{103, 94, 161}));
    EXPECT_EQ(v.header.type, VoxelType::UInt16);
    EXPECT_EQ(v.header.spacing, (Vec3{1, 1, 1}));
    EXPECT_TRUE(v.header.spacing_known);
    EXPECT_EQ(v.header.direction, kIdentity);
    EXPECT_EQ(v.header.origin, (Vec3{0, 0, 0}));
    ASSERT_EQ(v.header.files.size(), 1u);
    EXPECT_EQ(v.header.files[0], kShared / "ct_tooth_nrrd/tooth.raw");
    EXPECT_EQ(v.header.format, "NRRD (detached header, raw, big-endian)");
    EXPECT_EQ(valueRange(v), std::make_pair(0.0, 1300.0));  // the README's range

    Bytes raw = bytesOfFile(kShared / "ct_tooth_nrrd/tooth.raw");
    ASSERT_EQ(raw.size(), 103u * 94 * 161 * 2);
    for (std::size_t i = 0; i < raw.size(); i += 2) std::swap(raw[i], raw[i + 1]);  // big-endian to this host
    EXPECT_TRUE(voxelsOf(v) == raw);
    EXPECT_EQ(fnv1a(v.voxels.data(), v.voxels.size()), 0x3a5898dfe8b8602dull);
}

TEST(NrrdSharedData, HeadsqIs93SlicesByPrintfPattern) {
    const fs::path dir = kShared / "ct_head_headsq_nrrd";
    const Volume v = readNrrd(dir / "quarter.nhdr", {});
    EXPECT_EQ(v.header.dims, (std::array<std::int64_t, 3>{64, 64, 93}));
    EXPECT_EQ(v.header.type, VoxelType::Int16);
    EXPECT_EQ(v.header.spacing, (Vec3{3.2, 3.2, 1.5}));
    EXPECT_TRUE(v.header.spacing_known);
    // spacings in a left-handed space: made right-handed by mirroring z
    EXPECT_EQ(v.header.direction, (Mat3{{{1, 0, 0}, {0, 1, 0}, {0, 0, -1}}}));
    EXPECT_EQ(v.header.format, "NRRD (detached header, 93 data files, raw, little-endian)");
    ASSERT_EQ(v.header.files.size(), 93u);
    EXPECT_EQ(v.header.files.front(), dir / "quarter.1");
    EXPECT_EQ(v.header.files[9], dir / "quarter.10");
    EXPECT_EQ(v.header.files.back(), dir / "quarter.93");
    EXPECT_EQ(valueRange(v), std::make_pair(0.0, 3926.0));  // the README's observed range

    Bytes slices;
    for (int i = 1; i <= 93; ++i) {
        const Bytes slice = bytesOfFile(dir / ("quarter." + std::to_string(i)));
        ASSERT_EQ(slice.size(), 64u * 64 * 2);
        slices = slices + slice;
    }
    if (!hostIsLittleEndian()) swapBytes(slices.data(), slices.size() / 2, 2);
    EXPECT_TRUE(voxelsOf(v) == slices);
    EXPECT_EQ(fnv1a(v.voxels.data(), v.voxels.size()), 0x9b5cb9adefcd9f33ull);
}

TEST(NrrdSharedData, LimitsAreCheckedBeforeReading) {
    const fs::path header = kShared / "ct_head_headsq_nrrd/quarter.nhdr";
    EXPECT_INPUT_ERROR(readNrrd(header, ReadLimits{64 * 64 * 93 * 2 - 1}), header, "allowed");
    EXPECT_NO_THROW(readNrrd(header, ReadLimits{64 * 64 * 93 * 2}));
}

// ---- crafted files ----

class NrrdFiles : public ::testing::Test {
protected:
    void SetUp() override {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        dir_ = fs::temp_directory_path() /
               ("fracvol_nrrd_test_" + std::to_string(::getpid()) + "_" + info->test_suite_name() + "_" + info->name());
        fs::remove_all(dir_);
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }
    fs::path dir_;

    // 3 x 4 x 5 int16 with distinct values, negative ones among them
    static std::vector<std::int16_t> values() {
        std::vector<std::int16_t> v(60);
        for (std::size_t i = 0; i < v.size(); ++i) v[i] = std::int16_t(int(i) * 37 - 900);
        return v;
    }
    static void expectValues(const Volume& v) {
        ASSERT_EQ(v.header.dims, (std::array<std::int64_t, 3>{3, 4, 5}));
        ASSERT_EQ(v.header.type, VoxelType::Int16);
        const auto want = values();
        for (std::size_t i = 0; i < want.size(); ++i) ASSERT_EQ(v.value(std::int64_t(i)), want[i]) << i;
    }
    static std::string header(const std::string& fields) {
        return "NRRD0004\ntype: short\ndimension: 3\nsizes: 3 4 5\n" + fields;
    }
    // An attached file: `fields` (each line ended by \n), the blank line, `data`.
    fs::path attached(const std::string& name, const std::string& fields, const Bytes& data) {
        const fs::path p = dir_ / name;
        writeFile(p, header(fields) + "\n", data);
        return p;
    }
    // The int16 test values' bytes from byte `from` for `count` voxels.
    static Bytes part(std::size_t from, std::size_t count, ByteOrder order = ByteOrder::Little) {
        const auto v = values();
        return stored(std::vector<std::int16_t>(v.begin() + long(from), v.begin() + long(from + count)), order);
    }
};

TEST_F(NrrdFiles, AttachedRawBothByteOrders) {
    const auto little = attached("little.nrrd", "encoding: raw\nendian: little\n", stored(values(), ByteOrder::Little));
    const auto big = attached("big.nrrd", "encoding: raw\nendian: big\n", stored(values(), ByteOrder::Big));
    const Volume l = readNrrd(little, {});
    const Volume b = readNrrd(big, {});
    expectValues(l);
    expectValues(b);
    EXPECT_TRUE(voxelsOf(l) == voxelsOf(b));
    EXPECT_EQ(l.header.format, "NRRD (attached, raw, little-endian)");
    EXPECT_EQ(b.header.format, "NRRD (attached, raw, big-endian)");
    EXPECT_EQ(l.header.files, std::vector<fs::path>{little});
    EXPECT_FALSE(l.header.spacing_known);  // no spacings, no directions
    EXPECT_EQ(l.header.spacing, (Vec3{1, 1, 1}));
}

TEST_F(NrrdFiles, BigEndianCopiesReadTheSameValuesForEveryType) {
    const auto check = [&](const char* type, auto values) {
        const std::string fields = std::string("type: ") + type + "\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n";
        writeFile(dir_ / "l.nrrd", "NRRD0005\n" + fields + "endian: little\n\n", stored(values, ByteOrder::Little));
        writeFile(dir_ / "b.nrrd", "NRRD0005\n" + fields + "endian: big\n\n", stored(values, ByteOrder::Big));
        const Volume l = readNrrd(dir_ / "l.nrrd", {});
        const Volume b = readNrrd(dir_ / "b.nrrd", {});
        for (std::size_t i = 0; i < values.size(); ++i) {
            EXPECT_EQ(l.value(std::int64_t(i)), double(values[i])) << type << " " << i;
            EXPECT_EQ(b.value(std::int64_t(i)), double(values[i])) << type << " " << i;
        }
    };
    check("ushort", std::vector<std::uint16_t>{0, 1, 255, 256, 1000, 40000, 65534, 65535});
    check("short", std::vector<std::int16_t>{-32768, -1, 0, 1, 256, 300, 32000, 32767});
    check("uint", std::vector<std::uint32_t>{0, 1, 65536, 16777216, 4000000000u, 7, 8, 4294967295u});
    check("int", std::vector<std::int32_t>{-2147483647 - 1, -1, 0, 1, 65536, 16777216, -5, 2147483647});
    check("float", std::vector<float>{-1.5f, 0, 1e-30f, 3.25f, 1e30f, -7, 0.1f, 65504});
    check("double", std::vector<double>{-1.5, 0, 1e-300, 3.25, 1e300, -7, 0.1, 12345.678});
}

TEST_F(NrrdFiles, EveryTypeSpelling) {
    const std::pair<const char*, VoxelType> spellings[] = {
        {"signed char", VoxelType::Int8},
        {"int8", VoxelType::Int8},
        {"int8_t", VoxelType::Int8},
        {"uchar", VoxelType::UInt8},
        {"unsigned char", VoxelType::UInt8},
        {"uint8", VoxelType::UInt8},
        {"uint8_t", VoxelType::UInt8},
        {"short", VoxelType::Int16},
        {"short int", VoxelType::Int16},
        {"signed short", VoxelType::Int16},
        {"signed short int", VoxelType::Int16},
        {"int16", VoxelType::Int16},
        {"int16_t", VoxelType::Int16},
        {"ushort", VoxelType::UInt16},
        {"unsigned short", VoxelType::UInt16},
        {"unsigned short int", VoxelType::UInt16},
        {"uint16", VoxelType::UInt16},
        {"uint16_t", VoxelType::UInt16},
        {"int", VoxelType::Int32},
        {"signed int", VoxelType::Int32},
        {"int32", VoxelType::Int32},
        {"int32_t", VoxelType::Int32},
        {"uint", VoxelType::UInt32},
        {"unsigned int", VoxelType::UInt32},
        {"uint32", VoxelType::UInt32},
        {"uint32_t", VoxelType::UInt32},
        {"float", VoxelType::Float32},
        {"double", VoxelType::Float64},
        {"Unsigned  Short", VoxelType::UInt16},  // case and spacing do not matter
    };
    for (const auto& [spelling, type] : spellings) {
        const std::size_t vb = voxelBytes(type);
        Bytes data(8 * vb, 0);
        data[vb - 1] = 1;  // voxel 0: 1 in its big-endian last byte
        writeFile(
            dir_ / "t.nrrd",
            std::string("NRRD0004\ntype: ") + spelling + "\ndimension: 3\nsizes: 2 2 2\nencoding: raw\nendian: big\n\n",
            data);
        const Volume v = readNrrd(dir_ / "t.nrrd", {});
        EXPECT_EQ(v.header.type, type) << spelling;
        if (type != VoxelType::Float32 && type != VoxelType::Float64) {
            EXPECT_EQ(v.value(0), 1.0) << spelling;
        }
        EXPECT_EQ(v.value(7), 0.0) << spelling;
    }
}

TEST_F(NrrdFiles, DetachedSingleFileBesideTheHeader) {
    fs::create_directories(dir_ / "sub");
    writeFile(dir_ / "sub/data.raw", "", stored(values(), ByteOrder::Big));
    writeFile(dir_ / "h.nhdr", header("encoding: raw\nendian: big\ndatafile: ./sub/data.raw\n"));
    const Volume v = readNrrd(dir_ / "h.nhdr", {});
    expectValues(v);
    EXPECT_EQ(v.header.files, std::vector<fs::path>{dir_ / "sub/data.raw"});
    EXPECT_EQ(v.header.format, "NRRD (detached header, raw, big-endian)");
}

TEST_F(NrrdFiles, DetachedListOfSlices) {
    for (int z = 0; z < 5; ++z) writeFile(dir_ / ("s" + std::to_string(z) + ".raw"), "", part(std::size_t(z) * 12, 12));
    writeFile(dir_ / "h.nhdr",
              header("encoding: raw\nendian: little\ndata file: LIST\ns0.raw\ns1.raw\ns2.raw\ns3.raw\ns4.raw\n"));
    const Volume v = readNrrd(dir_ / "h.nhdr", {});
    expectValues(v);
    EXPECT_EQ(v.header.files.size(), 5u);
    EXPECT_EQ(v.header.files[3], dir_ / "s3.raw");
    EXPECT_EQ(v.header.format, "NRRD (detached header, 5 data files, raw, little-endian)");
}

TEST_F(NrrdFiles, DetachedListWithAFileDimension) {
    // subdim 1: every file holds one row of 3 voxels, 20 files
    std::string list = "data file: LIST 1\n";
    for (int r = 0; r < 20; ++r) {
        writeFile(dir_ / ("r" + std::to_string(r)), "", part(std::size_t(r) * 3, 3));
        list += "r" + std::to_string(r) + "\n";
    }
    writeFile(dir_ / "h.nhdr", header("encoding: raw\nendian: little\n" + list));
    expectValues(readNrrd(dir_ / "h.nhdr", {}));
}

TEST_F(NrrdFiles, DetachedPrintfPatternZeroPaddedAndBackwards) {
    // slices z = 0..4 in files slice.008, slice.006, ..., slice.000 (step -2)
    for (int z = 0; z < 5; ++z) {
        char name[32];
        std::snprintf(name, sizeof name, "slice.%03d", 8 - 2 * z);
        writeFile(dir_ / name, "", part(std::size_t(z) * 12, 12, ByteOrder::Big));
    }
    writeFile(dir_ / "h.nhdr", header("encoding: raw\nendian: big\ndata file: slice.%03d 8 0 -2 2\n"));
    const Volume v = readNrrd(dir_ / "h.nhdr", {});
    expectValues(v);
    ASSERT_EQ(v.header.files.size(), 5u);
    EXPECT_EQ(v.header.files.front(), dir_ / "slice.008");
    EXPECT_EQ(v.header.files.back(), dir_ / "slice.000");
}

TEST_F(NrrdFiles, GzipAttachedAndPerFile) {
    const auto gz =
        attached("gz.nrrd", "encoding: gzip\nendian: little\n", gzipped(stored(values(), ByteOrder::Little)));
    const Volume a = readNrrd(gz, {});
    expectValues(a);
    EXPECT_EQ(a.header.format, "NRRD (attached, gzip, little-endian)");

    for (int z = 0; z < 5; ++z)
        writeFile(dir_ / ("s" + std::to_string(z) + ".gz"), "", gzipped(part(std::size_t(z) * 12, 12, ByteOrder::Big)));
    writeFile(dir_ / "h.nhdr", header("encoding: gz\nendian: big\ndata file: s%d.gz 0 4 1\n"));
    const Volume d = readNrrd(dir_ / "h.nhdr", {});
    expectValues(d);
    EXPECT_EQ(d.header.format, "NRRD (detached header, 5 data files, gzip, big-endian)");
}

TEST_F(NrrdFiles, GzipByteSkipSkipsInflatedBytes) {
    const Bytes skipped(10, 0xAB);
    const auto p = attached("g.nrrd", "encoding: gzip\nendian: little\nbyte skip: 10\n",
                            gzipped(skipped + stored(values(), ByteOrder::Little)));
    expectValues(readNrrd(p, {}));
}

TEST_F(NrrdFiles, ByteSkipMinusOneReadsTheEndOfTheFile) {
    writeFile(dir_ / "d.raw", "some header of another format, 41 bytes\n", stored(values(), ByteOrder::Little));
    writeFile(dir_ / "h.nhdr", header("encoding: raw\nendian: little\nbyte skip: -1\ndata file: d.raw\n"));
    expectValues(readNrrd(dir_ / "h.nhdr", {}));
}

TEST_F(NrrdFiles, LineSkipThenByteSkip) {
    writeFile(dir_ / "d.raw", "line one\nline two\nXYZ", stored(values(), ByteOrder::Little));
    writeFile(dir_ / "h.nhdr", header("encoding: raw\nendian: little\nline skip: 2\nbyte skip: 3\ndata file: d.raw\n"));
    expectValues(readNrrd(dir_ / "h.nhdr", {}));
    // attached: the skips count from the end of the header
    const auto p = attached("a.nrrd", "encoding: raw\nendian: little\nlineskip: 1\nbyteskip: 2\n",
                            Bytes{'x', '\n', 'y', 'z'} + stored(values(), ByteOrder::Little));
    expectValues(readNrrd(p, {}));
}

TEST_F(NrrdFiles, AsciiEncoding) {
    std::string text;
    for (std::int16_t x : values()) text += std::to_string(x) + (x % 3 ? " " : ",\n");
    writeFile(dir_ / "a.nrrd", header("encoding: ascii\n") + "\n" + text);
    const Volume v = readNrrd(dir_ / "a.nrrd", {});
    expectValues(v);
    EXPECT_EQ(v.header.format, "NRRD (attached, ascii)");
    writeFile(dir_ / "f.nrrd", "NRRD0004\ntype: float\ndimension: 3\nsizes: 1 1 3\nencoding: text\n\n1.5 -2e3\n0.25");
    const Volume f = readNrrd(dir_ / "f.nrrd", {});
    EXPECT_EQ(f.value(0), 1.5);
    EXPECT_EQ(f.value(1), -2000);
    EXPECT_EQ(f.value(2), 0.25);
}

TEST_F(NrrdFiles, SpaceDirectionsRasBecomeLps) {
    const auto p = attached("ras.nrrd",
                            "encoding: raw\nendian: little\nspace: right-anterior-superior\n"
                            "space directions: (0,2,0) (-3,0,0) (0, 0, 4)\nspace origin: (10,20,30)\n",
                            stored(values(), ByteOrder::Little));
    const Volume v = readNrrd(p, {});
    expectValues(v);
    EXPECT_EQ(v.header.spacing, (Vec3{2, 3, 4}));
    EXPECT_TRUE(v.header.spacing_known);
    EXPECT_EQ(v.header.direction[0], (Vec3{0, -1, 0}));  // anterior is -posterior
    EXPECT_EQ(v.header.direction[1], (Vec3{1, 0, 0}));   // -right is left
    EXPECT_EQ(v.header.direction[2], (Vec3{0, 0, 1}));
    EXPECT_EQ(v.header.origin, (Vec3{-10, -20, 30}));
}

TEST_F(NrrdFiles, OtherSpacesKeepOrFlipTheirAxes) {
    const std::string dirs = "space directions: (0.5,0,0) (0,0.5,0.5) (0,0,-2)\nspace origin: (1,2,3)\n";
    const auto lps = attached("lps.nrrd", "encoding: raw\nendian: little\nspace: LPS\n" + dirs, part(0, 60));
    const auto las = attached("las.nrrd", "encoding: raw\nendian: little\nspace: LAS\n" + dirs, part(0, 60));
    const auto xyz = attached("xyz.nrrd", "encoding: raw\nendian: little\nspace: scanner-xyz\n" + dirs, part(0, 60));
    const auto dim = attached("dim.nrrd", "encoding: raw\nendian: little\nspace dimension: 3\n" + dirs, part(0, 60));
    const double h = std::sqrt(0.5);
    for (const auto& p : {lps, xyz, dim}) {
        const Volume v = readNrrd(p, {});
        EXPECT_DOUBLE_EQ(v.header.spacing[1], std::sqrt(0.5)) << p;
        EXPECT_EQ(v.header.spacing[0], 0.5) << p;
        EXPECT_EQ(v.header.spacing[2], 2) << p;
        EXPECT_DOUBLE_EQ(v.header.direction[1][1], h) << p;
        EXPECT_DOUBLE_EQ(v.header.direction[1][2], h) << p;
        EXPECT_EQ(v.header.direction[2], (Vec3{0, 0, -1})) << p;
        EXPECT_EQ(v.header.origin, (Vec3{1, 2, 3})) << p;
    }
    const Volume v = readNrrd(las, {});
    EXPECT_DOUBLE_EQ(v.header.direction[1][1], -h);  // anterior to posterior
    EXPECT_DOUBLE_EQ(v.header.direction[1][2], h);
    EXPECT_EQ(v.header.origin, (Vec3{1, -2, 3}));
}

TEST_F(NrrdFiles, SpacingsNegativeAndUnknown) {
    const auto p = attached("s.nrrd", "encoding: raw\nendian: little\nspacings: 0.5 -2 1.25\n", part(0, 60));
    const Volume v = readNrrd(p, {});
    EXPECT_EQ(v.header.spacing, (Vec3{0.5, 2, 1.25}));
    EXPECT_EQ(v.header.direction[1], (Vec3{0, -1, 0}));
    EXPECT_TRUE(v.header.spacing_known);
    const auto n = attached("n.nrrd", "encoding: raw\nendian: little\nspacings: nan 2 3\n", part(0, 60));
    const Volume u = readNrrd(n, {});
    EXPECT_FALSE(u.header.spacing_known);
    EXPECT_EQ(u.header.spacing, (Vec3{1, 2, 3}));
}

TEST_F(NrrdFiles, FourDimensionsWithAScalarFirstAxis) {
    writeFile(dir_ / "four.nrrd",
              "NRRD0005\ntype: int16\ndimension: 4\nsizes: 1 3 4 5\nencoding: raw\nendian: little\n"
              "space: LPS\nspace directions: none (2,0,0) (0,3,0) (0,0,4)\nkinds: scalar domain domain domain\n\n",
              stored(values(), ByteOrder::Little));
    const Volume v = readNrrd(dir_ / "four.nrrd", {});
    expectValues(v);
    EXPECT_EQ(v.header.spacing, (Vec3{2, 3, 4}));
}

TEST_F(NrrdFiles, CommentsKeyValuesUnknownFieldsAndCrlfAreIgnored) {
    writeFile(dir_ / "c.nrrd",
              "NRRD0001\r\n# a comment: with a colon\r\ntype: short\r\ndimension: 3\r\nsizes: 3 4 5\r\n"
              "content: tooth:=not a key\r\nmy key:=my: value\r\nkinds: domain domain domain\r\n"
              "min: 0\r\nmax: 1\r\nold min: 0\r\nunits: mm mm mm\r\nlabels: \"x\" \"y\" \"z\"\r\n"
              "some future field: 42\r\nencoding: raw\r\nendian: little\r\n\r\n",
              stored(values(), ByteOrder::Little));
    expectValues(readNrrd(dir_ / "c.nrrd", {}));
}

// ---- bad input: an InputError naming the file and the problem ----

TEST_F(NrrdFiles, TruncatedAndTooLongData) {
    const auto short_data = part(0, 59);
    const auto t = attached("t.nrrd", "encoding: raw\nendian: little\n", short_data);
    EXPECT_INPUT_ERROR(readNrrd(t, {}), t, "truncated");
    const auto l = attached("l.nrrd", "encoding: raw\nendian: little\n", part(0, 60) + Bytes{0, 0});
    EXPECT_INPUT_ERROR(readNrrd(l, {}), l, "do not match");
    EXPECT_INPUT_ERROR(readNrrd(l, {}), l, "122");  // both numbers named
    EXPECT_INPUT_ERROR(readNrrd(l, {}), l, "120");

    writeFile(dir_ / "d.raw", "", part(0, 50));
    writeFile(dir_ / "h.nhdr", header("encoding: raw\nendian: little\ndata file: d.raw\n"));
    EXPECT_INPUT_ERROR(readNrrd(dir_ / "h.nhdr", {}), dir_ / "d.raw", "truncated");
    EXPECT_INPUT_ERROR(readNrrd(dir_ / "h.nhdr", {}), dir_ / "h.nhdr", "data file of");

    writeFile(dir_ / "e.raw", "", part(0, 30));
    writeFile(dir_ / "e.nhdr", header("encoding: raw\nendian: little\nbyte skip: -1\ndata file: e.raw\n"));
    EXPECT_INPUT_ERROR(readNrrd(dir_ / "e.nhdr", {}), dir_ / "e.raw", "truncated");

    const auto g = attached("g.nrrd", "encoding: gzip\nendian: little\n", gzipped(part(0, 59)));
    EXPECT_INPUT_ERROR(readNrrd(g, {}), g, "bytes expected");

    writeFile(dir_ / "a.nrrd", header("encoding: ascii\n") + "\n1 2 3");
    EXPECT_INPUT_ERROR(readNrrd(dir_ / "a.nrrd", {}), dir_ / "a.nrrd", "truncated");
    std::string ones;  // 61 values for 60 voxels
    for (int i = 0; i < 61; ++i) ones += "1 ";
    writeFile(dir_ / "b.nrrd", header("encoding: ascii\n") + "\n" + ones);
    EXPECT_INPUT_ERROR(readNrrd(dir_ / "b.nrrd", {}), dir_ / "b.nrrd", "do not match");
    writeFile(dir_ / "c.nrrd", header("encoding: ascii\n") + "\n1 2 x");
    EXPECT_INPUT_ERROR(readNrrd(dir_ / "c.nrrd", {}), dir_ / "c.nrrd", "\"x\" is not a number of type int16");
    writeFile(dir_ / "o.nrrd", header("encoding: ascii\n") + "\n1 2 40000");
    EXPECT_INPUT_ERROR(readNrrd(dir_ / "o.nrrd", {}), dir_ / "o.nrrd", "\"40000\" is not a number of type int16");
}

TEST_F(NrrdFiles, SizesThatOverflowOrExceedTheLimit) {
    writeFile(dir_ / "o.nrrd",
              "NRRD0004\ntype: double\ndimension: 3\nsizes: 4294967296 4294967296 4294967296\n"
              "encoding: raw\nendian: little\n\n");
    EXPECT_INPUT_ERROR(readNrrd(dir_ / "o.nrrd", {}), dir_ / "o.nrrd", "overflows");
    writeFile(dir_ / "b.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 100000 100000 100000\nencoding: raw\n\n");
    EXPECT_INPUT_ERROR(readNrrd(dir_ / "b.nrrd", {}), dir_ / "b.nrrd", "allowed");  // half of the memory
    const auto p = attached("p.nrrd", "encoding: raw\nendian: little\n", part(0, 60));
    EXPECT_INPUT_ERROR(readNrrd(p, ReadLimits{119}), p, "allowed");
    EXPECT_NO_THROW(readNrrd(p, ReadLimits{120}));
    writeFile(dir_ / "h.nrrd",
              "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 1 1 99999999999999999999\nencoding: raw\n\n");
    EXPECT_INPUT_ERROR(readNrrd(dir_ / "h.nrrd", {}), dir_ / "h.nrrd", "sizes: \"99999999999999999999\"");
    writeFile(dir_ / "z.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 1 0 1\nencoding: raw\n\n");
    EXPECT_INPUT_ERROR(readNrrd(dir_ / "z.nrrd", {}), dir_ / "z.nrrd", ">= 1");
}

TEST_F(NrrdFiles, UnsupportedTypesAndEncodings) {
    const auto with = [&](const std::string& type, const std::string& encoding) {
        writeFile(dir_ / "u.nrrd", "NRRD0004\ntype: " + type + "\ndimension: 3\nsizes: 1 1 1\nencoding: " + encoding +
                                       "\nendian: little\n\n12345678");
        return dir_ / "u.nrrd";
    };
    EXPECT_INPUT_ERROR(readNrrd(with("block", "raw"), {}), dir_ / "u.nrrd", "type \"block\" is not supported");
    EXPECT_INPUT_ERROR(readNrrd(with("int64", "raw"), {}), dir_ / "u.nrrd", "type \"int64\" is not supported");
    EXPECT_INPUT_ERROR(readNrrd(with("unsigned long long", "raw"), {}), dir_ / "u.nrrd", "not supported");
    EXPECT_INPUT_ERROR(readNrrd(with("complex", "raw"), {}), dir_ / "u.nrrd", "\"complex\" is not a NRRD type");
    EXPECT_INPUT_ERROR(readNrrd(with("uchar", "hex"), {}), dir_ / "u.nrrd", "encoding \"hex\" is not supported");
    EXPECT_INPUT_ERROR(readNrrd(with("uchar", "bzip2"), {}), dir_ / "u.nrrd", "encoding \"bzip2\" is not supported");
    EXPECT_INPUT_ERROR(readNrrd(with("uchar", "zip"), {}), dir_ / "u.nrrd", "\"zip\" is not a NRRD encoding");
}

TEST_F(NrrdFiles, MissingFieldsAndMismatchedCounts) {
    const std::pair<std::string, std::string> cases[] = {
        {"type: short\nsizes: 3 4 5\nencoding: raw\nendian: little\n", "no dimension: field"},
        {"type: short\ndimension: 3\nencoding: raw\nendian: little\n", "no sizes: field"},
        {"dimension: 3\nsizes: 3 4 5\nencoding: raw\nendian: little\n", "no type: field"},
        {"type: short\ndimension: 3\nsizes: 3 4 5\nendian: little\n", "no encoding: field"},
        {"type: short\ndimension: 3\nsizes: 3 4 5\nencoding: raw\n", "no endian: field"},
        {"type: short\ndimension: 3\nsizes: 3 4\nencoding: raw\nendian: little\n", "2 sizes for dimension 3"},
        {"type: short\ndimension: 2\nsizes: 3 4\nencoding: raw\nendian: little\n", "only 3D volumes"},
        {"type: short\ndimension: 4\nsizes: 2 3 4 5\nencoding: raw\nendian: little\n", "first size of 1"},
        {"type: short\ndimension: three\nsizes: 3 4 5\nencoding: raw\nendian: little\n", "not a whole number"},
        {"type: short\ndimension: 3\nsizes: 3 4 5\nencoding: raw\nendian: middle\n", "neither little nor big"},
        {"type: short\ndimension: 3\nsizes: 3 4 5\nsizes: 3 4 5\nencoding: raw\nendian: little\n", "given twice"},
        {"type: short\ndimension: 3\nsizes: 3 4 5\nencoding: raw\nendian: little\nspacings: 1 1\n",
         "2 spacings for dimension 3"},
        {"type: short\ndimension: 3\nsizes: 3 4 5\nencoding: raw\nendian: little\nspacings: 1 inf 1\n",
         "finite non-zero"},
        {"type: short\ndimension: 3\nsizes: 3 4 5\nencoding: raw\nendian: little\nspace: RAS\n"
         "space directions: (1,0,0) none (0,0,1)\n",
         "axis 1 is none"},
        {"type: short\ndimension: 3\nsizes: 3 4 5\nencoding: raw\nendian: little\nspace: RAS\n"
         "space directions: (1,0,0) (0,1) (0,0,1)\n",
         "not a vector"},
        {"type: short\ndimension: 3\nsizes: 3 4 5\nencoding: raw\nendian: little\nspace: RAS\n"
         "space directions: (1,0,0) (2,0,0) (0,0,1)\n",
         "not independent"},
        {"type: short\ndimension: 3\nsizes: 3 4 5\nencoding: raw\nendian: little\nspace: RAS\n"
         "space directions: (1,0,0) (0,0,0) (0,0,1)\n",
         "has length 0"},
        {"type: short\ndimension: 3\nsizes: 3 4 5\nencoding: raw\nendian: little\n"
         "space directions: (1,0,0) (0,1,0) (0,0,1)\n",
         "without space"},
        {"type: short\ndimension: 3\nsizes: 3 4 5\nencoding: raw\nendian: little\nspace: RAST\n", "time axis"},
        {"type: short\ndimension: 3\nsizes: 3 4 5\nencoding: raw\nendian: little\nspace: moon\n", "not a NRRD space"},
        {"type: short\ndimension: 3\nsizes: 3 4 5\nencoding: raw\nendian: little\nline skip: -1\n", "line skip"},
        {"type: short\ndimension: 3\nsizes: 3 4 5\nencoding: raw\nendian: little\nbyte skip: -2\n", "byte skip"},
        {"type: short\ndimension: 3\nsizes: 3 4 5\nencoding: gzip\nendian: little\nbyte skip: -1\n",
         "only with encoding raw"},
        {"type: short\ndimension: 3\nsizes: 3 4 5\nencoding: raw\nendian: little\nthis line has no colon\n",
         "is neither a field"},
    };
    for (const auto& [fields, problem] : cases) {
        writeFile(dir_ / "m.nrrd", "NRRD0004\n" + fields + "\n", part(0, 60));
        EXPECT_INPUT_ERROR(readNrrd(dir_ / "m.nrrd", {}), dir_ / "m.nrrd", problem);
    }
}

TEST_F(NrrdFiles, DataFileListsAndPatternsThatDoNotFit) {
    writeFile(dir_ / "s0", "", part(0, 12));
    const std::pair<std::string, std::string> cases[] = {
        {"data file: LIST\ns0\ns0\n", "LIST names 2 files, the sizes need 5"},
        {"data file: s%d 0 3 1\n", "gives 4 files, the sizes need 5"},
        {"data file: s%d 0 4 0\n", "the step is 0"},
        {"data file: s%d 0 4\n", "MIN MAX STEP"},
        {"data file: s%d 0 4 1 2 9\n", "MIN MAX STEP"},
        {"data file: s%d 0 x 1\n", "must be whole numbers"},
        {"data file: s%d 0 4294967296 1\n", "must be whole numbers"},
        {"data file: s%d 4 0 1\n", "does not go from 4 to 0"},
        {"data file: s%s 0 4 1\n", "exactly one %d"},
        {"data file: s%d%d 0 4 1\n", "exactly one %d"},
        {"data file: s%99999d 0 4 1\n", "width over 64"},
        {"data file: s%d 0 4 1 7\n", "not between 1 and 3"},
        {"data file: LIST 0\ns0\n", "not between 1 and 3"},
    };
    for (const auto& [fields, problem] : cases) {
        writeFile(dir_ / "h.nhdr", header("encoding: raw\nendian: little\n" + fields));
        EXPECT_INPUT_ERROR(readNrrd(dir_ / "h.nhdr", {}), dir_ / "h.nhdr", problem);
    }
}

TEST_F(NrrdFiles, MissingDetachedDataFileIsNamed) {
    writeFile(dir_ / "h.nhdr", header("encoding: raw\nendian: little\ndata file: gone.raw\n"));
    EXPECT_INPUT_ERROR(readNrrd(dir_ / "h.nhdr", {}), dir_ / "gone.raw", "no such file");
    EXPECT_INPUT_ERROR(readNrrd(dir_ / "h.nhdr", {}), dir_ / "h.nhdr", "data file of");
    // a pattern: the first missing one is named
    for (int z = 0; z < 5; ++z)
        if (z != 2) writeFile(dir_ / ("s" + std::to_string(z)), "", part(std::size_t(z) * 12, 12));
    writeFile(dir_ / "p.nhdr", header("encoding: raw\nendian: little\ndata file: s%d 0 4 1\n"));
    EXPECT_INPUT_ERROR(readNrrd(dir_ / "p.nhdr", {}), dir_ / "s2", "no such file");
}

TEST_F(NrrdFiles, CorruptGzip) {
    const auto p = attached("c.nrrd", "encoding: gzip\nendian: little\n",
                            Bytes{'n', 'o', 't', ' ', 'g', 'z', 'i', 'p', ' ', 'd', 'a', 't', 'a'});
    EXPECT_INPUT_ERROR(readNrrd(p, {}), p, "corrupt compressed data");
    Bytes gz = gzipped(stored(values(), ByteOrder::Little));
    for (std::size_t i = 10; i < gz.size() - 8; ++i) gz[i] = std::uint8_t(gz[i] ^ 0x5A);  // the deflate blocks
    const auto q = attached("q.nrrd", "encoding: gzip\nendian: little\n", gz);
    const std::string message = inputErrorOf([&] { readNrrd(q, {}); });
    EXPECT_NE(message.find(q.string()), std::string::npos) << message;
    EXPECT_TRUE(message.find("corrupt") != std::string::npos || message.find("bytes expected") != std::string::npos)
        << message;
}

TEST_F(NrrdFiles, NotNrrdOrNotThere) {
    writeFile(dir_ / "fake.nrrd", "P5\n3 4\n255\n", Bytes(12, 7));
    EXPECT_INPUT_ERROR(readNrrd(dir_ / "fake.nrrd", {}), dir_ / "fake.nrrd", "not a NRRD file");
    writeFile(dir_ / "empty.nrrd", "");
    EXPECT_INPUT_ERROR(readNrrd(dir_ / "empty.nrrd", {}), dir_ / "empty.nrrd", "not a NRRD file");
    writeFile(dir_ / "nrrdx.nrrd", "NRRDX\ntype: short\n\n");
    EXPECT_INPUT_ERROR(readNrrd(dir_ / "nrrdx.nrrd", {}), dir_ / "nrrdx.nrrd", "not a NRRD file");
    writeFile(dir_ / "v9.nrrd", "NRRD0009\ntype: short\n\n");
    EXPECT_INPUT_ERROR(readNrrd(dir_ / "v9.nrrd", {}), dir_ / "v9.nrrd", "newer than");
    EXPECT_INPUT_ERROR(readNrrd(dir_ / "nothing.nrrd", {}), dir_ / "nothing.nrrd", "no such file");
    EXPECT_INPUT_ERROR(readNrrd(dir_, {}), dir_, "is a directory");
    const auto header_only = dir_ / "header_only.nrrd";
    writeFile(header_only, header("encoding: raw\nendian: little\n"));  // no blank line, no data
    EXPECT_INPUT_ERROR(readNrrd(header_only, {}), header_only, "truncated");
}

// ---- raw ----

TEST(RawName, MatchingNames) {
    const auto fuel = rawLayoutFromName("data/fuel_64x64x64_uint8.raw");
    ASSERT_TRUE(fuel);
    EXPECT_EQ(fuel->dims, (std::array<std::int64_t, 3>{64, 64, 64}));
    EXPECT_EQ(fuel->type, VoxelType::UInt8);
    EXPECT_EQ(fuel->byte_order, ByteOrder::Little);
    EXPECT_EQ(fuel->spacing, (Vec3{1, 1, 1}));
    EXPECT_EQ(fuel->header_bytes, 0u);
    const auto head = rawLayoutFromName("head_256x256x128_uint16.raw");
    ASSERT_TRUE(head);
    EXPECT_EQ(head->dims, (std::array<std::int64_t, 3>{256, 256, 128}));
    EXPECT_EQ(head->type, VoxelType::UInt16);
    for (VoxelType t : kVoxelTypes) {
        const auto l = rawLayoutFromName("my_scan_3x4x5_" + std::string(voxelTypeName(t)) + ".RAW");
        ASSERT_TRUE(l) << voxelTypeName(t);
        EXPECT_EQ(l->type, t);
        EXPECT_EQ(l->dims, (std::array<std::int64_t, 3>{3, 4, 5}));
    }
    EXPECT_EQ(rawLayoutFromName("a_1x2x3_float.raw")->type, VoxelType::Float32);
    EXPECT_EQ(rawLayoutFromName("a_1x2x3_double.raw")->type, VoxelType::Float64);
}

TEST(RawName, NonMatchingNames) {
    for (const char* name :
         {"fuel.raw", "fuel_uint8.raw", "fuel_64x64_uint8.raw", "fuel_64x64x64x64_uint8.raw",
          "fuel_64x64x64_uint12.raw", "fuel_64x64x64_uint8.nrrd", "fuel_64x64x64_uint8", "fuel_0x64x64_uint8.raw",
          "fuel_64x-1x64_uint8.raw", "fuel_64x+1x64_uint8.raw", "fuel_64x64x_uint8.raw", "fuel_64xx64_uint8.raw",
          "_64x64x64_uint8.raw", "fuel_64x64x64_.raw", "fuel_64 x64x64_uint8.raw",
          "fuel_99999999999999999999x1x1_uint8.raw", "fuel_64x64x64_Uint8.raw", ".raw", "64x64x64_uint8.raw"})
        EXPECT_FALSE(rawLayoutFromName(name)) << name;
}

class RawFiles : public NrrdFiles {};

TEST_F(RawFiles, LayoutWithHeaderBytesAndBothByteOrders) {
    writeFile(dir_ / "l.raw", "HDR", stored(values(), ByteOrder::Little));
    writeFile(dir_ / "b.raw", "HDR", stored(values(), ByteOrder::Big));
    RawLayout layout;
    layout.dims = {3, 4, 5};
    layout.type = VoxelType::Int16;
    layout.spacing = {0.5, 0.5, 2};
    layout.header_bytes = 3;
    const Volume l = readRaw(dir_ / "l.raw", layout, {});
    expectValues(l);
    EXPECT_EQ(l.header.spacing, (Vec3{0.5, 0.5, 2}));
    EXPECT_EQ(l.header.format, "raw (int16, little-endian)");
    EXPECT_EQ(l.header.files, std::vector<fs::path>{dir_ / "l.raw"});
    layout.byte_order = ByteOrder::Big;
    const Volume b = readRaw(dir_ / "b.raw", layout, {});
    expectValues(b);
    EXPECT_EQ(b.header.format, "raw (int16, big-endian)");
}

TEST_F(RawFiles, NamedFileReadsWithItsNameLayout) {
    const fs::path p = dir_ / "cube_3x4x5_int16.raw";
    writeFile(p, "", stored(values(), ByteOrder::Little));
    const auto layout = rawLayoutFromName(p);
    ASSERT_TRUE(layout);
    expectValues(readRaw(p, *layout, {}));
}

TEST_F(RawFiles, SizeMismatchBothWaysAndOtherErrors) {
    RawLayout layout;
    layout.dims = {3, 4, 5};
    layout.type = VoxelType::Int16;
    writeFile(dir_ / "short.raw", "", part(0, 59));
    EXPECT_INPUT_ERROR(readRaw(dir_ / "short.raw", layout, {}), dir_ / "short.raw", "truncated");
    writeFile(dir_ / "long.raw", "", part(0, 60) + Bytes{1});
    EXPECT_INPUT_ERROR(readRaw(dir_ / "long.raw", layout, {}), dir_ / "long.raw", "do not match");
    EXPECT_INPUT_ERROR(readRaw(dir_ / "long.raw", layout, {}), dir_ / "long.raw", "121");  // both sizes named
    EXPECT_INPUT_ERROR(readRaw(dir_ / "long.raw", layout, {}), dir_ / "long.raw", "120");
    layout.header_bytes = 1;
    EXPECT_NO_THROW(readRaw(dir_ / "long.raw", layout, {}));
    EXPECT_INPUT_ERROR(readRaw(dir_ / "long.raw", layout, ReadLimits{100}), dir_ / "long.raw", "allowed");
    EXPECT_INPUT_ERROR(readRaw(dir_ / "gone.raw", layout, {}), dir_ / "gone.raw", "no such file");
    layout.spacing = {1, 0, 1};
    EXPECT_INPUT_ERROR(readRaw(dir_ / "long.raw", layout, {}), dir_ / "long.raw", "positive and finite");
    layout.spacing = {1, 1, 1};
    layout.dims = {1 << 30, 1 << 30, 1 << 30};
    EXPECT_INPUT_ERROR(readRaw(dir_ / "long.raw", layout, {}), dir_ / "long.raw", "overflows");
    layout.dims = {0, 4, 5};
    EXPECT_INPUT_ERROR(readRaw(dir_ / "long.raw", layout, {}), dir_ / "long.raw", "at least 1");
}

}  // namespace
