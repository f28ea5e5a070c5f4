// The readers that go through ITK's ImageIO (NIfTI, MetaImage, legacy VTK) and GDCM (DICOM
// series): the shared data sets with the facts their READMEs state, files the tests craft
// (byte orders, gzip, scaling, DICOM geometry) and bad input, which must be an InputError naming
// the file and the problem. Checksums are FNV-1a 64 of the voxels in host byte order, computed
// independently from the raw bytes (Python, byte-swapping the big-endian NIfTI).
#include <gtest/gtest.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "host/common/error.h"
#include "host/volume/readers.h"

namespace fracvol::volume {
namespace {

namespace fs = std::filesystem;
using Bytes = std::vector<std::uint8_t>;

const fs::path kData = FRACVOL_SHARED_DATA;
const fs::path kNifti = kData / "mri_brain_nifti_bigendian" / "anatomical.nii";
const fs::path kMhd = kData / "mri_head_metaimage" / "HeadMRVolume.mhd";
const fs::path kVtk = kData / "sim_iron_protein_vtk" / "ironProt.vtk";
const fs::path kDicom = kData / "dicom_mr_cptac_sar";
constexpr ReadLimits kLimits{64u << 20};

std::uint64_t fnv1a(const Volume& v) {
    std::uint64_t h = 0xcbf29ce484222325ull;
    for (std::size_t i = 0; i < v.voxels.size(); ++i) h = (h ^ v.voxels.data()[i]) * 0x100000001b3ull;
    return h;
}

std::pair<double, double> range(const Volume& v, std::int64_t from = 0, std::int64_t to = -1) {
    if (to < 0) to = v.voxelCount();
    double lo = std::numeric_limits<double>::max(), hi = -lo;
    for (std::int64_t i = from; i < to; ++i) lo = std::min(lo, v.value(i)), hi = std::max(hi, v.value(i));
    return {lo, hi};
}

Bytes readBytes(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return Bytes(std::istreambuf_iterator<char>(in), {});
}

void writeBytes(const fs::path& p, const Bytes& b) {
    std::ofstream out(p, std::ios::binary);
    out.write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
    ASSERT_TRUE(out.good()) << p;
}

Bytes text(const std::string& s) { return Bytes(s.begin(), s.end()); }

Bytes cat(Bytes a, const Bytes& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
}

Bytes gzip(const Bytes& in) {
    z_stream z{};
    EXPECT_EQ(deflateInit2(&z, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY), Z_OK);
    Bytes out(deflateBound(&z, uLong(in.size())) + 64);
    z.next_in = const_cast<Bytef*>(in.data());
    z.avail_in = uInt(in.size());
    z.next_out = out.data();
    z.avail_out = uInt(out.size());
    EXPECT_EQ(deflate(&z, Z_FINISH), Z_STREAM_END);
    out.resize(z.total_out);
    deflateEnd(&z);
    return out;
}

Bytes zlibCompress(const Bytes& in) {
    uLongf n = compressBound(uLong(in.size()));
    Bytes out(n);
    EXPECT_EQ(compress(out.data(), &n, in.data(), uLong(in.size())), Z_OK);
    out.resize(n);
    return out;
}

template <typename T>
void put(Bytes& b, std::size_t at, T v, bool big = false) {
    std::array<std::uint8_t, sizeof(T)> raw;
    std::memcpy(raw.data(), &v, sizeof(T));
    if (big != (std::endian::native == std::endian::big)) std::reverse(raw.begin(), raw.end());
    if (b.size() < at + sizeof(T)) b.resize(at + sizeof(T));
    std::copy(raw.begin(), raw.end(), b.begin() + std::ptrdiff_t(at));
}

template <typename T>
Bytes values(const std::vector<T>& v, bool big = false) {
    Bytes b;
    for (std::size_t i = 0; i < v.size(); ++i) put(b, i * sizeof(T), v[i], big);
    return b;
}

// A test's own directory, removed with everything in it at the end.
class TempDir {
public:
    TempDir() {
        std::random_device rd;
        path_ = fs::temp_directory_path() / ("fracvol_itk_test_" + std::to_string(::getpid()) + "_" + std::to_string(rd()));
        fs::create_directories(path_);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(path_, ec);
    }
    const fs::path& path() const { return path_; }
    fs::path operator/(const std::string& name) const { return path_ / name; }

private:
    fs::path path_;
};

// The read must fail with an InputError that names the file and says `what`.
void expectInputError(const std::function<Volume()>& read, const fs::path& path, const std::string& what) {
    try {
        read();
        ADD_FAILURE() << path << ": read, expected an InputError saying '" << what << "'";
    } catch (const InputError& e) {
        const std::string m = e.what();
        EXPECT_EQ(m.rfind(path.string(), 0), 0u) << m;
        EXPECT_NE(m.find(what), std::string::npos) << "'" << what << "' not in: " << m;
    } catch (const std::exception& e) {
        ADD_FAILURE() << path << ": not an InputError: " << e.what();
    }
}

void expectVec(const Vec3& got, const Vec3& want) {
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(got[a], want[a], 1e-9) << "axis " << a;
}

// ---- NIfTI ---------------------------------------------------------------------------------

// NIfTI-1's header fields wider than a byte (offset, bytes, width of one value), for swapping.
struct Field {
    int at, bytes, width;
};
constexpr std::array<Field, 23> kNiftiFields{{{0, 4, 4},     {32, 4, 4},    {36, 2, 2},   {40, 16, 2},  {56, 12, 4},
                                             {68, 2, 2},    {70, 2, 2},    {72, 2, 2},   {74, 2, 2},   {76, 32, 4},
                                             {108, 4, 4},   {112, 4, 4},   {116, 4, 4},  {120, 2, 2},  {124, 16, 4},
                                             {140, 4, 4},   {144, 4, 4},   {252, 2, 2},  {254, 2, 2},  {256, 24, 4},
                                             {280, 16, 4},  {296, 16, 4},  {312, 16, 4}}};

// The shared big-endian file rewritten little-endian, field by field and voxel by voxel.
Bytes littleEndianCopy(Bytes b) {
    for (const Field& f : kNiftiFields)
        for (int i = f.at; i < f.at + f.bytes; i += f.width) std::reverse(b.begin() + i, b.begin() + i + f.width);
    for (std::size_t i = 352; i + 1 < b.size(); i += 2) std::swap(b[i], b[i + 1]);
    return b;
}

// A small NIfTI-1 single file: dims (x, y, z[, t]), 1 mm, qform_code 1 (scanner), no rotation.
Bytes niftiFile(std::vector<std::int16_t> dims, std::int16_t datatype, std::int16_t bitpix, const Bytes& data,
                float slope = 1, float inter = 0, std::int32_t header_size = 348) {
    Bytes h(352, 0);
    put(h, 0, header_size);
    put(h, 40, std::int16_t(dims.size()));
    for (std::size_t i = 0; i < 7; ++i) put(h, 42 + 2 * i, i < dims.size() ? dims[i] : std::int16_t(1));
    put(h, 70, datatype);
    put(h, 72, bitpix);
    for (int i = 0; i < 8; ++i) put(h, 76 + 4 * i, 1.0f);
    put(h, 108, 352.0f);
    put(h, 112, slope);
    put(h, 116, inter);
    put(h, 252, std::int16_t(1));
    std::memcpy(h.data() + 344, "n+1", 4);
    h.insert(h.end(), data.begin(), data.end());
    return h;
}

TEST(NiftiShared, BigEndianBrainMatchesItsReadme) {
    const Volume v = readNifti(kNifti, {});
    EXPECT_EQ(v.header.dims, (std::array<std::int64_t, 3>{33, 41, 25}));
    EXPECT_EQ(v.header.type, VoxelType::Int16);
    expectVec(v.header.spacing, {2, 2, 2});
    // srow (RAS) x = (-2,0,0,32), y = (0,2,0,-40), z = (0,0,2,-16): LPS flips x and y
    expectVec(v.header.origin, {-32, 40, -16});
    expectVec(v.header.direction[0], {1, 0, 0});
    expectVec(v.header.direction[1], {0, -1, 0});
    expectVec(v.header.direction[2], {0, 0, 1});
    EXPECT_EQ(v.header.rescale_slope, 1.0);
    EXPECT_EQ(v.header.rescale_intercept, 0.0);
    EXPECT_EQ(range(v), std::make_pair(-610.0, 30393.0));
    EXPECT_EQ(v.value(0), 10712);
    EXPECT_EQ(v.value(1000), 4222);
    EXPECT_EQ(fnv1a(v), 0x9989293a00c99fe0ull);
    EXPECT_NE(v.header.format.find("big-endian"), std::string::npos) << v.header.format;
    EXPECT_EQ(v.header.files, std::vector<fs::path>{kNifti});
}

TEST(Nifti, LittleEndianCopyReadsTheSameAsTheBigEndianOriginal) {
    TempDir dir;
    writeBytes(dir / "le.nii", littleEndianCopy(readBytes(kNifti)));
    const Volume big = readNifti(kNifti, {});
    const Volume little = readNifti(dir / "le.nii", {});
    EXPECT_NE(little.header.format.find("little-endian"), std::string::npos) << little.header.format;
    EXPECT_EQ(little.header.dims, big.header.dims);
    EXPECT_EQ(little.header.type, big.header.type);
    expectVec(little.header.origin, big.header.origin);
    for (int a = 0; a < 3; ++a) expectVec(little.header.direction[a], big.header.direction[a]);
    EXPECT_EQ(fnv1a(little), 0x9989293a00c99fe0ull);
}

TEST(Nifti, GzipReadsTheSameAsUncompressed) {
    TempDir dir;
    writeBytes(dir / "big.nii.gz", gzip(readBytes(kNifti)));
    writeBytes(dir / "little.nii.gz", gzip(littleEndianCopy(readBytes(kNifti))));
    for (const char* name : {"big.nii.gz", "little.nii.gz"}) {
        const Volume v = readNifti(dir / name, {});
        EXPECT_NE(v.header.format.find(".nii.gz"), std::string::npos) << v.header.format;
        EXPECT_EQ(v.header.dims, (std::array<std::int64_t, 3>{33, 41, 25}));
        expectVec(v.header.origin, {-32, 40, -16});
        EXPECT_EQ(fnv1a(v), 0x9989293a00c99fe0ull) << name;
    }
}

TEST(Nifti, SlopeAndInterceptGoToTheHeaderWithTheStoredValues) {
    TempDir dir;
    std::vector<std::int16_t> stored(4 * 3 * 2);
    for (std::size_t i = 0; i < stored.size(); ++i) stored[i] = std::int16_t(i * 7 - 50);
    writeBytes(dir / "scaled.nii", niftiFile({4, 3, 2}, 4, 16, values(stored), 2.0f, -10.0f));
    writeBytes(dir / "scaled.nii.gz", gzip(niftiFile({4, 3, 2}, 4, 16, values(stored), 2.0f, -10.0f)));
    writeBytes(dir / "unscaled.nii", niftiFile({4, 3, 2}, 4, 16, values(stored), 0.0f, -10.0f));  // slope 0: none
    for (const char* name : {"scaled.nii", "scaled.nii.gz", "unscaled.nii"}) {
        const bool scaled = name[0] == 's';
        const Volume v = readNifti(dir / name, {});
        EXPECT_EQ(v.header.type, VoxelType::Int16) << name;  // not ITK's float32
        EXPECT_EQ(v.header.rescale_slope, scaled ? 2.0 : 1.0) << name;
        EXPECT_EQ(v.header.rescale_intercept, scaled ? -10.0 : 0.0) << name;
        for (std::size_t i = 0; i < stored.size(); ++i)
            EXPECT_EQ(v.value(std::int64_t(i)), scaled ? 2.0 * stored[i] - 10 : stored[i]) << name << " " << i;
    }
}

TEST(Nifti, TwoDimensionalImageIsOneSlice) {
    TempDir dir;
    writeBytes(dir / "flat.nii", niftiFile({4, 3}, 2, 8, Bytes{1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12}));
    const Volume v = readNifti(dir / "flat.nii", {});
    EXPECT_EQ(v.header.dims, (std::array<std::int64_t, 3>{4, 3, 1}));
    EXPECT_EQ(v.header.type, VoxelType::UInt8);
    EXPECT_EQ(v.value(11), 12);
}

TEST(Nifti, BadInputIsAnInputErrorNamingTheProblem) {
    TempDir dir;
    const Bytes le = littleEndianCopy(readBytes(kNifti));
    const auto read = [](const fs::path& p) { return [p] { return readNifti(p, kLimits); }; };
    const auto check = [&](const std::string& name, const Bytes& bytes, const std::string& what) {
        writeBytes(dir / name, bytes);
        expectInputError(read(dir / name), dir / name, what);
    };
    // ITK reads a cut file without a word (the missing voxels stay zero): our size check says so
    check("cut.nii", Bytes(le.begin(), le.begin() + 30000), "truncated");
    check("cut.nii.gz", [&] { Bytes g = gzip(le); g.resize(g.size() / 2); return g; }(), "truncated");
    Bytes more_slices = le;
    put(more_slices, 46, std::int16_t(50));  // dim[3] 25 -> 50: the header promises twice the data
    check("dims.nii", more_slices, "truncated");
    check("dims.nii.gz", gzip(more_slices), "truncated");
    std::mt19937 random(7);
    Bytes noise(5000);
    for (auto& b : noise) b = std::uint8_t(random());
    check("noise.nii", noise, "not a NIfTI-1 file");
    check("short.nii", Bytes(le.begin(), le.begin() + 100), "not a NIfTI-1 file");
    // 30000^3 int16 (54 TB): refused from the header, before anything is allocated
    check("huge.nii", niftiFile({30000, 30000, 30000}, 4, 16, Bytes(64)), "30000 x 30000 x 30000");
    check("t5.nii", niftiFile({4, 3, 2, 5}, 4, 16, Bytes(240)), "4 x 3 x 2 x 5");
    check("rgb.nii", niftiFile({4, 3, 2}, 128, 24, Bytes(72)), "RGB");
    check("int64.nii", niftiFile({4, 3, 2}, 1024, 64, Bytes(192)), "64-bit integer");
    check("complex.nii", niftiFile({4, 3, 2}, 32, 64, Bytes(192)), "complex");
    check("nifti2.nii", niftiFile({4, 3, 2}, 4, 16, Bytes(48), 1, 0, 540), "NIfTI-2");
    check("zero_dim.nii", niftiFile({4, 0, 2}, 4, 16, Bytes(48)), "at least 1");
    Bytes analyze = niftiFile({4, 3, 2}, 4, 16, Bytes(48));
    std::memset(analyze.data() + 344, 0, 4);
    check("analyze.nii", analyze, "no NIfTI magic");
    // ITK hands a non-finite sform to VNL, which abort()s the process (found by the fuzzer)
    Bytes nan_sform = niftiFile({4, 3, 2}, 4, 16, Bytes(48));
    put(nan_sform, 254, std::int16_t(1));
    put(nan_sform, 284, std::numeric_limits<float>::quiet_NaN());
    check("nan_sform.nii", nan_sform, "the sform (srow_x, srow_y, srow_z) holds nan");
    check("packed.nii", gzip(le), "gzip-compressed, but not named .nii.gz");
    expectInputError(read(dir / "absent.nii"), dir / "absent.nii", "no such file");
}

// ---- NIfTI-2 -------------------------------------------------------------------------------

template <typename T>
T get(const Bytes& b, std::size_t at, bool big) {
    std::array<std::uint8_t, sizeof(T)> raw;
    std::copy(b.begin() + std::ptrdiff_t(at), b.begin() + std::ptrdiff_t(at + sizeof(T)), raw.begin());
    if (big != (std::endian::native == std::endian::big)) std::reverse(raw.begin(), raw.end());
    return std::bit_cast<T>(raw);
}

// A NIfTI-1 single file (either byte order) rewritten as NIfTI-2 (nifti2.h's struct
// nifti_2_header) in the order `big` says: the fields the readers use, widened, then the voxels,
// swapped where the byte order changes.
Bytes nifti2From(const Bytes& n1, bool big) {
    const bool from_big = get<std::int32_t>(n1, 0, true) == 348;
    const auto i16 = [&](std::size_t at) { return get<std::int16_t>(n1, at, from_big); };
    const auto f32 = [&](std::size_t at) { return double(get<float>(n1, at, from_big)); };
    Bytes h(544, 0);
    put(h, 0, std::int32_t(540), big);
    std::memcpy(h.data() + 4, "n+2\0\r\n\032\n", 8);
    put(h, 12, i16(70), big);  // datatype
    put(h, 14, i16(72), big);  // bitpix
    for (std::size_t i = 0; i < 8; ++i) put(h, 16 + 8 * i, std::int64_t(i16(40 + 2 * i)), big);
    for (std::size_t i = 0; i < 8; ++i) put(h, 104 + 8 * i, f32(76 + 4 * i), big);
    put(h, 168, std::int64_t(544), big);
    put(h, 176, f32(112), big);  // scl_slope, scl_inter
    put(h, 184, f32(116), big);
    put(h, 344, std::int32_t(i16(252)), big);  // qform_code, sform_code
    put(h, 348, std::int32_t(i16(254)), big);
    for (std::size_t i = 0; i < 6; ++i) put(h, 352 + 8 * i, f32(256 + 4 * i), big);
    for (std::size_t i = 0; i < 12; ++i) put(h, 400 + 8 * i, f32(280 + 4 * i), big);
    const auto width = std::size_t(std::max(1, i16(72) / 8));
    for (std::size_t at = std::size_t(f32(108)); at + width <= n1.size(); at += width) {
        Bytes voxel(n1.begin() + std::ptrdiff_t(at), n1.begin() + std::ptrdiff_t(at + width));
        if (from_big != big) std::reverse(voxel.begin(), voxel.end());
        h.insert(h.end(), voxel.begin(), voxel.end());
    }
    return h;
}

void expectSameVolume(const Volume& got, const Volume& want, double tolerance, const std::string& name) {
    SCOPED_TRACE(name);
    EXPECT_EQ(got.header.dims, want.header.dims);
    EXPECT_EQ(got.header.type, want.header.type);
    EXPECT_EQ(got.header.rescale_slope, want.header.rescale_slope);
    EXPECT_EQ(got.header.rescale_intercept, want.header.rescale_intercept);
    for (int a = 0; a < 3; ++a) {
        EXPECT_NEAR(got.header.spacing[a], want.header.spacing[a], tolerance) << "spacing " << a;
        EXPECT_NEAR(got.header.origin[a], want.header.origin[a], tolerance) << "origin " << a;
        for (int r = 0; r < 3; ++r)
            EXPECT_NEAR(got.header.direction[a][r], want.header.direction[a][r], tolerance) << "direction " << a << " " << r;
    }
    ASSERT_EQ(got.voxels.size(), want.voxels.size());
    EXPECT_EQ(std::memcmp(got.voxels.data(), want.voxels.data(), got.voxels.size()), 0);
}

TEST(Nifti2, SharedBrainConvertedReadsTheSameAsTheNifti1Original) {
    TempDir dir;
    const Bytes original = readBytes(kNifti);  // sform and qform both set (codes 2)
    const Volume want = readNifti(kNifti, {});
    for (const bool big : {false, true})
        for (const bool gz : {false, true}) {
            const std::string name = std::string(big ? "big" : "little") + (gz ? ".nii.gz" : ".nii");
            const Bytes file = nifti2From(original, big);
            writeBytes(dir / name, gz ? gzip(file) : file);
            const Volume v = readNifti(dir / name, {});
            EXPECT_EQ(v.header.format, std::string("NIfTI-2 (") + (gz ? ".nii.gz" : ".nii") + ", " +
                                           (big ? "big" : "little") + "-endian)");
            expectSameVolume(v, want, 1e-12, name);
            EXPECT_EQ(fnv1a(v), 0x9989293a00c99fe0ull) << name;
            EXPECT_EQ(v.header.files, std::vector<fs::path>{dir / name});
        }
}

// A NIfTI-1 file with the shared brain's dims replaced by a 4 x 3 x 2 int16 ramp, spacing
// (0.5, 1.5, 2.5), and the transform `set` writes into it.
Bytes niftiWithTransform(const std::function<void(Bytes&)>& set) {
    std::vector<std::int16_t> stored(24);
    for (std::size_t i = 0; i < stored.size(); ++i) stored[i] = std::int16_t(i * 111 - 900);
    Bytes f = niftiFile({4, 3, 2}, 4, 16, values(stored));
    put(f, 80, 0.5f);
    put(f, 84, 1.5f);
    put(f, 88, 2.5f);
    put(f, 252, std::int16_t(0));
    set(f);
    return f;
}

TEST(Nifti2, QformSformAndNoTransformMatchNifti1) {
    TempDir dir;
    // a rotation about an oblique axis, qfac -1 (a left-handed index frame), a shift
    const auto qform = [](Bytes& f) {
        put(f, 76, -1.0f);
        put(f, 252, std::int16_t(1));
        const float q[6] = {0.1f, 0.3f, -0.2f, 12.5f, -7.25f, 30};
        for (std::size_t i = 0; i < 6; ++i) put(f, 256 + 4 * i, q[i]);
    };
    // the same kind of geometry as an sform: rows (RAS) of a rotation times the spacing, plus a shift
    const auto sform = [](Bytes& f) {
        put(f, 254, std::int16_t(2));
        const float c = 0.8f, s = 0.6f;  // 36.87 degrees about z
        const float rows[12] = {c * 0.5f, -s * 1.5f, 0, -4, s * 0.5f, c * 1.5f, 0, 5, 0, 0, 2.5f, 6};
        for (std::size_t i = 0; i < 12; ++i) put(f, 280 + 4 * i, rows[i]);
    };
    const auto none = [](Bytes&) {};  // ITK: the identity in LPS, origin 0
    const std::vector<std::pair<std::string, std::function<void(Bytes&)>>> cases{{"qform", qform}, {"sform", sform}, {"none", none}};
    for (const auto& [name, set] : cases) {
        const Bytes n1 = niftiWithTransform(set);
        writeBytes(dir / (name + "1.nii"), n1);
        const Volume want = readNifti(dir / (name + "1.nii"), {});
        for (const bool big : {false, true}) {
            const std::string n2 = name + (big ? "_be" : "_le") + ".nii.gz";
            writeBytes(dir / n2, gzip(nifti2From(n1, big)));
            // niftilib computes NIfTI-1's transforms in float, we NIfTI-2's in double
            expectSameVolume(readNifti(dir / n2, {}), want, 1e-5, n2);
        }
    }
    // the qform's rotation, checked by hand too: LPS columns are unit vectors, the origin negated in x and y
    writeBytes(dir / "q.nii", nifti2From(niftiWithTransform(qform), false));
    const Volume q = readNifti(dir / "q.nii", {});
    expectVec(q.header.spacing, {0.5, 1.5, 2.5});
    expectVec(q.header.origin, {-12.5, 7.25, 30});
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(std::hypot(q.header.direction[a][0], q.header.direction[a][1], q.header.direction[a][2]), 1, 1e-12);
}

TEST(Nifti2, ScalingAndTwoDimensionsAsInNifti1) {
    TempDir dir;
    std::vector<std::int16_t> stored(24);
    for (std::size_t i = 0; i < stored.size(); ++i) stored[i] = std::int16_t(i * 7 - 50);
    writeBytes(dir / "scaled.nii", nifti2From(niftiFile({4, 3, 2}, 4, 16, values(stored), 2.0f, -10.0f), true));
    const Volume v = readNifti(dir / "scaled.nii", {});
    EXPECT_EQ(v.header.type, VoxelType::Int16);
    EXPECT_EQ(v.header.rescale_slope, 2.0);
    EXPECT_EQ(v.header.rescale_intercept, -10.0);
    for (std::size_t i = 0; i < stored.size(); ++i) EXPECT_EQ(v.value(std::int64_t(i)), 2.0 * stored[i] - 10) << i;
    const Bytes flat = niftiFile({4, 3}, 2, 8, Bytes{1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12});
    writeBytes(dir / "flat1.nii", flat);
    writeBytes(dir / "flat2.nii", nifti2From(flat, false));
    expectSameVolume(readNifti(dir / "flat2.nii", {}), readNifti(dir / "flat1.nii", {}), 1e-12, "flat");
}

TEST(Nifti2, BadInputIsAnInputErrorNamingTheProblem) {
    TempDir dir;
    const Bytes le = nifti2From(readBytes(kNifti), false);
    const Bytes small = nifti2From(niftiFile({4, 3, 2}, 4, 16, Bytes(48)), true);
    const auto read = [](const fs::path& p) { return [p] { return readNifti(p, kLimits); }; };
    const auto check = [&](const std::string& name, const Bytes& bytes, const std::string& what) {
        writeBytes(dir / name, bytes);
        expectInputError(read(dir / name), dir / name, what);
    };
    const auto patched = [](Bytes b, const std::function<void(Bytes&)>& change) {
        change(b);
        return b;
    };
    check("cut.nii", Bytes(le.begin(), le.begin() + 30000), "truncated");
    check("cut.nii.gz", [&] { Bytes g = gzip(le); g.resize(g.size() / 2); return g; }(), "truncated");
    check("cut_header.nii", Bytes(le.begin(), le.begin() + 400), "not a NIfTI-2 file: 400 bytes, fewer than its 540-byte header");
    check("cut_header.nii.gz", gzip(Bytes(le.begin(), le.begin() + 400)), "holds only 400 of the 540 bytes");
    const Bytes more_slices = patched(le, [](Bytes& b) { put(b, 40, std::int64_t(50)); });  // dim[3] 25 -> 50
    check("dims.nii", more_slices, "truncated");
    check("dims.nii.gz", gzip(more_slices), "truncated");
    check("dim0.nii", patched(small, [](Bytes& b) { put(b, 16, std::int64_t(9), true); }), "dim[0] is 9, not a dimension count 1..7");
    check("dim0_zero.nii", patched(small, [](Bytes& b) { put(b, 16, std::int64_t(0), true); }), "dim[0] is 0");
    check("zero_dim.nii", patched(small, [](Bytes& b) { put(b, 32, std::int64_t(0), true); }), "dims 4 x 0 x 2: every size must be at least 1");
    check("t5.nii", patched(small, [](Bytes& b) {
              put(b, 16, std::int64_t(4), true);
              put(b, 48, std::int64_t(5), true);
          }),
          "a 4-D image (4 x 3 x 2 x 5)");
    check("huge.nii", patched(small, [](Bytes& b) { for (std::size_t i = 1; i <= 3; ++i) put(b, 16 + 8 * i, std::int64_t(3000000), true); }),
          "3000000 x 3000000 x 3000000");
    check("absurd.nii", patched(small, [](Bytes& b) { put(b, 24, std::int64_t(1) << 50, true); }), "are absurd");
    check("negative_offset.nii", patched(small, [](Bytes& b) { put(b, 168, std::int64_t(-8), true); }),
          "vox_offset -8 is not a byte offset after the 540-byte header");
    check("nan_srow.nii", patched(small, [](Bytes& b) {
              put(b, 348, std::int32_t(1), true);
              put(b, 408, std::numeric_limits<double>::quiet_NaN(), true);
          }),
          "the sform (srow_x, srow_y, srow_z) holds nan");
    check("inf_qform.nii", patched(small, [](Bytes& b) { put(b, 376, std::numeric_limits<double>::infinity(), true); }),
          "the qform (quatern_*, qoffset_*) holds inf");
    check("zero_sform.nii", patched(small, [](Bytes& b) { put(b, 348, std::int32_t(1), true); }), "column 0 of the sform is zero");
    check("rgb.nii", patched(small, [](Bytes& b) { put(b, 12, std::int16_t(128), true); }), "NIfTI datatype 128 is RGB");
    check("int64.nii", patched(small, [](Bytes& b) { put(b, 12, std::int16_t(1024), true); }), "64-bit integer");
    check("unknown_type.nii", patched(small, [](Bytes& b) { put(b, 12, std::int16_t(3), true); }), "not a NIfTI-2 datatype");
    check("magic.nii", patched(small, [](Bytes& b) { std::memcpy(b.data() + 4, "n+1\0", 4); }), "without the NIfTI-2 magic 'n+2'");
    check("pair.nii", patched(small, [](Bytes& b) { std::memcpy(b.data() + 4, "ni2\0", 4); }), "magic 'ni2'");
    check("packed.nii", gzip(le), "gzip-compressed, but not named .nii.gz");
}

// ---- MetaImage -----------------------------------------------------------------------------

TEST(MetaImageShared, HeadMatchesItsReadme) {
    const Volume v = readMetaImage(kMhd, {});
    EXPECT_EQ(v.header.dims, (std::array<std::int64_t, 3>{48, 62, 42}));
    EXPECT_EQ(v.header.type, VoxelType::UInt8);
    expectVec(v.header.spacing, {4, 4, 4});
    EXPECT_TRUE(v.header.spacing_known);
    expectVec(v.header.origin, {0, 0, 0});
    for (int a = 0; a < 3; ++a) expectVec(v.header.direction[a], kIdentity[a]);
    EXPECT_EQ(range(v), std::make_pair(0.0, 255.0));
    EXPECT_EQ(v.value(5000), 19);
    EXPECT_EQ(fnv1a(v), 0xaff3b7eda5462c2dull);
    EXPECT_EQ(v.header.files, (std::vector<fs::path>{kMhd, kMhd.parent_path() / "HeadMRVolume.raw"}));
}

std::string mhaHeader(const std::string& element_type, const std::string& extra = "") {
    return "ObjectType = Image\nNDims = 3\nDimSize = 4 3 2\nElementType = " + element_type + "\n" + extra +
           "ElementDataFile = LOCAL\n";
}

std::vector<std::int16_t> ramp(std::size_t n, int scale) {
    std::vector<std::int16_t> v(n);
    for (std::size_t i = 0; i < n; ++i) v[i] = std::int16_t(int(i) * scale - 3000);
    return v;
}

TEST(MetaImage, LocalBigEndianWithGeometry) {
    TempDir dir;
    const auto stored = ramp(24, 250);
    Bytes file = text(mhaHeader("MET_SHORT", "ElementByteOrderMSB = True\nElementSpacing = 1 2 3\nOffset = 5 6 7\n"));
    const Bytes data = values(stored, true);
    file.insert(file.end(), data.begin(), data.end());
    writeBytes(dir / "be.mha", file);
    const Volume v = readMetaImage(dir / "be.mha", {});
    EXPECT_NE(v.header.format.find("big-endian"), std::string::npos) << v.header.format;
    EXPECT_EQ(v.header.type, VoxelType::Int16);
    expectVec(v.header.spacing, {1, 2, 3});
    expectVec(v.header.origin, {5, 6, 7});
    for (std::size_t i = 0; i < stored.size(); ++i) EXPECT_EQ(v.value(std::int64_t(i)), stored[i]) << i;
}

TEST(MetaImage, CompressedAndAsciiData) {
    TempDir dir;
    const auto stored = ramp(24, 100);
    const Bytes packed = zlibCompress(values(stored));
    Bytes file = text(mhaHeader("MET_SHORT", "CompressedData = True\nCompressedDataSize = " + std::to_string(packed.size()) + "\n"));
    file.insert(file.end(), packed.begin(), packed.end());
    writeBytes(dir / "z.mha", file);
    std::string ascii = mhaHeader("MET_SHORT", "BinaryData = False\n");
    for (auto s : stored) ascii += std::to_string(s) + " ";
    writeBytes(dir / "a.mha", text(ascii));
    for (const char* name : {"z.mha", "a.mha"}) {
        const Volume v = readMetaImage(dir / name, {});
        EXPECT_NE(v.header.format.find(name[0] == 'z' ? "zlib" : "ASCII"), std::string::npos) << v.header.format;
        EXPECT_FALSE(v.header.spacing_known);
        for (std::size_t i = 0; i < stored.size(); ++i) EXPECT_EQ(v.value(std::int64_t(i)), stored[i]) << name << " " << i;
    }
}

TEST(MetaImage, BadInputIsAnInputErrorNamingTheProblem) {
    TempDir dir;
    const auto read = [](const fs::path& p) { return [p] { return readMetaImage(p, kLimits); }; };
    const auto check = [&](const std::string& name, const Bytes& bytes, const std::string& what) {
        writeBytes(dir / name, bytes);
        expectInputError(read(dir / name), dir / name, what);
    };
    // ITK reads a short .raw with only a note on stderr: the data file's size is checked first
    fs::copy_file(kMhd, dir / "HeadMRVolume.mhd");
    const Bytes raw = readBytes(kMhd.parent_path() / "HeadMRVolume.raw");
    writeBytes(dir / "HeadMRVolume.raw", Bytes(raw.begin(), raw.begin() + 100000));
    expectInputError(read(dir / "HeadMRVolume.mhd"), dir / "HeadMRVolume.mhd", "truncated");
    fs::remove(dir / "HeadMRVolume.raw");
    expectInputError(read(dir / "HeadMRVolume.mhd"), dir / "HeadMRVolume.mhd", "HeadMRVolume.raw does not exist");

    Bytes cut = text(mhaHeader("MET_SHORT"));
    cut.resize(cut.size() + 20);
    check("cut.mha", cut, "truncated");
    const Bytes packed = zlibCompress(values(ramp(24, 1)));
    Bytes cut_z = text(mhaHeader("MET_SHORT", "CompressedData = True\n"));
    cut_z.insert(cut_z.end(), packed.begin(), packed.begin() + std::ptrdiff_t(packed.size() / 2));
    check("cut_z.mha", cut_z, "compressed data");  // metaio: "Uncompress failed", then zeros
    check("cut_a.mha", text(mhaHeader("MET_UCHAR", "BinaryData = False\n") + "1 2 3"), "ASCII data holds 3 values");
    check("frac_a.mha", text(mhaHeader("MET_UCHAR", "BinaryData = False\n") + "1 2 3.5"), "ASCII voxel value 3 (3.500000) is not a uint8");
    check("noise.mhd", Bytes(3000, 0xA5), "not a MetaImage header: no NDims line");
    check("no_type.mha", text("NDims = 3\nDimSize = 3 2 2\nElementDataFile = LOCAL\n"), "no ElementType line");
    check("int64.mha", [&] { Bytes b = text(mhaHeader("MET_LONG_LONG")); b.resize(b.size() + 192); return b; }(), "8 bytes");
    check("rgb.mha", [&] { Bytes b = text(mhaHeader("MET_UCHAR", "ElementNumberOfChannels = 3\n")); b.resize(b.size() + 72); return b; }(),
          "3 components");
    check("huge.mha", text("ObjectType = Image\nNDims = 3\nDimSize = 100000 100000 100000\nElementType = MET_UCHAR\n"
                           "ElementDataFile = LOCAL\n"), "100000 x 100000 x 100000");
    // metaio would sprintf() this pattern and divide by its step 0 (a crash the fuzzer found)
    check("pattern.mhd", text("NDims = 3\nDimSize = 4 3 2\nElementType = MET_UCHAR\nElementDataFile = s%n%d.raw 1 2 0\n"),
          "a list or pattern of slice files");
    check("list.mhd", text("NDims = 3\nDimSize = 4 3 2\nElementType = MET_UCHAR\nElementDataFile = LIST\na.raw\nb.raw\n"),
          "a list or pattern of slice files");
    // metaio loops (practically) forever reading DimSize for a negative NDims (found by the fuzzer)
    check("ndims.mha", text("NDims = -3\nDimSize = 3 2 2\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n"),
          "NDims ' -3' is not a dimension count");
    check("t2.mha", cat(text("NDims = 4\nDimSize = 4 3 2 2\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n"), Bytes(48)), "4 x 3 x 2 x 2");
}

// ---- legacy VTK ----------------------------------------------------------------------------

TEST(VtkShared, IronProteinMatchesItsReadme) {
    const Volume v = readVtkLegacy(kVtk, {});
    EXPECT_EQ(v.header.dims, (std::array<std::int64_t, 3>{68, 68, 68}));
    EXPECT_EQ(v.header.type, VoxelType::UInt8);
    expectVec(v.header.spacing, {1, 1, 1});
    expectVec(v.header.origin, {0, 0, 0});
    EXPECT_EQ(range(v), std::make_pair(0.0, 255.0));
    EXPECT_EQ(v.value(100000), 50);
    EXPECT_EQ(fnv1a(v), 0x246a9b3b9787c4b2ull);
}

std::string vtkHeader(const std::string& encoding, const std::string& type, const std::string& scalars_extra = "") {
    return "# vtk DataFile Version 3.0\ncrafted\n" + encoding + "\nDATASET STRUCTURED_POINTS\nDIMENSIONS 4 3 2\n"
           "SPACING 1.5 2 3\nORIGIN 10 20 30\nPOINT_DATA 24\nSCALARS s " + type + scalars_extra + "\nLOOKUP_TABLE default\n";
}

TEST(Vtk, BinaryIsBigEndianAndAsciiReads) {
    TempDir dir;
    std::vector<std::uint16_t> stored(24);
    for (std::size_t i = 0; i < stored.size(); ++i) stored[i] = std::uint16_t(i * 2600 + 1);
    Bytes binary = text(vtkHeader("BINARY", "unsigned_short"));
    const Bytes data = values(stored, true);
    binary.insert(binary.end(), data.begin(), data.end());
    writeBytes(dir / "b.vtk", binary);
    std::string ascii = vtkHeader("ASCII", "unsigned_short");
    for (auto s : stored) ascii += std::to_string(s) + "\n";
    writeBytes(dir / "a.vtk", text(ascii));
    for (const char* name : {"b.vtk", "a.vtk"}) {
        const Volume v = readVtkLegacy(dir / name, {});
        EXPECT_NE(v.header.format.find(name[0] == 'b' ? "binary" : "ASCII"), std::string::npos) << v.header.format;
        EXPECT_EQ(v.header.type, VoxelType::UInt16);
        expectVec(v.header.spacing, {1.5, 2, 3});
        expectVec(v.header.origin, {10, 20, 30});
        for (std::size_t i = 0; i < stored.size(); ++i) EXPECT_EQ(v.value(std::int64_t(i)), stored[i]) << name << " " << i;
    }
}

TEST(Vtk, BadInputIsAnInputErrorNamingTheProblem) {
    TempDir dir;
    const auto read = [](const fs::path& p) { return [p] { return readVtkLegacy(p, kLimits); }; };
    const auto check = [&](const std::string& name, const Bytes& bytes, const std::string& what) {
        writeBytes(dir / name, bytes);
        expectInputError(read(dir / name), dir / name, what);
    };
    const Bytes iron = readBytes(kVtk);
    check("cut.vtk", Bytes(iron.begin(), iron.begin() + 100000), "truncated");  // ITK: silently short
    check("cut_header.vtk", Bytes(iron.begin(), iron.begin() + 150), "Premature EOF");
    check("cut_ascii.vtk", text(vtkHeader("ASCII", "short") + "1 2 3 4\n"), "ASCII data holds 4 values");
    check("word_ascii.vtk", text(vtkHeader("ASCII", "short") + "1 2 three 4\n"), "'three', not a number");
    check("noise.vtk", Bytes(4000, 0x5A), "not a legacy VTK file");
    check("poly.vtk", text("# vtk DataFile Version 3.0\nx\nASCII\nDATASET POLYDATA\nPOINTS 1 float\n0 0 0\n"), "tructured points");
    check("vector.vtk", cat(text(vtkHeader("BINARY", "float", " 3")), Bytes(288)), "3 components");
    check("long.vtk", cat(text(vtkHeader("BINARY", "long")), Bytes(192)), "8 bytes");
    check("huge.vtk",
          text("# vtk DataFile Version 3.0\nx\nBINARY\nDATASET STRUCTURED_POINTS\nDIMENSIONS 100000 100000 100000\n"
               "SPACING 1 1 1\nORIGIN 0 0 0\nPOINT_DATA 1000000000000000\nSCALARS s unsigned_char\nLOOKUP_TABLE default\n"),
          "100000 x 100000 x 100000");
}

// ---- DICOM ---------------------------------------------------------------------------------

// Replaces the value of the one top-level (gggg,eeee) element with explicit VR `vr` (a short-length
// VR), padded with spaces to its old length, in the bytes of an Explicit VR Little Endian file.
void patchDicom(Bytes& file, std::uint16_t group, std::uint16_t element, const char* vr, const std::string& value) {
    const std::uint8_t tag[6] = {std::uint8_t(group), std::uint8_t(group >> 8), std::uint8_t(element),
                                 std::uint8_t(element >> 8), std::uint8_t(vr[0]), std::uint8_t(vr[1])};
    const auto at = std::search(file.begin(), file.end(), std::begin(tag), std::end(tag));
    ASSERT_NE(at, file.end());
    ASSERT_EQ(std::search(at + 1, file.end(), std::begin(tag), std::end(tag)), file.end()) << "tag found twice";
    const std::size_t length = std::size_t(at[6]) | std::size_t(at[7]) << 8;
    ASSERT_LE(value.size(), length);
    std::string padded = value + std::string(length - value.size(), vr == std::string("UI") ? '\0' : ' ');
    std::copy(padded.begin(), padded.end(), at + 8);
}

void copyPatched(const std::string& from, const fs::path& to, double z, const std::string& series_uid = "") {
    Bytes b = readBytes(kDicom / from);
    if (!std::isnan(z)) patchDicom(b, 0x0020, 0x0032, "DS", "-250\\-250\\" + std::to_string(int(z)));
    if (!series_uid.empty()) patchDicom(b, 0x0020, 0x000e, "UI", series_uid);
    writeBytes(to, b);
}

constexpr double kKeepZ = std::numeric_limits<double>::quiet_NaN();
const std::string kSeries = "1.3.6.1.4.1.14519.5.2.1.6450.2626.543752157596610030891930347431";

TEST(DicomShared, SeriesMatchesItsReadmeAndSidecarsAreIgnored) {
    const Volume v = readDicomSeries(kDicom, {});  // the folder also holds README.md, LICENSE.txt, ...
    EXPECT_EQ(v.header.dims, (std::array<std::int64_t, 3>{512, 512, 3}));
    EXPECT_EQ(v.header.type, VoxelType::UInt16);
    expectVec(v.header.spacing, {0.9765625, 0.9765625, 12});
    expectVec(v.header.origin, {-250, -250, -12});  // the lowest slice along the normal (0,0,1) comes first
    for (int a = 0; a < 3; ++a) expectVec(v.header.direction[a], kIdentity[a]);
    EXPECT_EQ(v.header.modality, "MR");
    EXPECT_EQ(v.header.units, "");
    EXPECT_EQ(v.header.rescale_slope, 1.0);
    EXPECT_EQ(v.header.rescale_intercept, 0.0);
    EXPECT_EQ(v.header.format, "DICOM series (3 files, MR)");
    EXPECT_EQ(v.header.files, (std::vector<fs::path>{kDicom / "1-3.dcm", kDicom / "1-2.dcm", kDicom / "1-1.dcm"}));
    const std::int64_t slice = 512 * 512;
    EXPECT_EQ(range(v, 0, slice), std::make_pair(0.0, 298.0));  // 1-3.dcm, z = -12
    EXPECT_EQ(range(v, slice, 2 * slice), std::make_pair(0.0, 293.0));
    EXPECT_EQ(range(v, 2 * slice, 3 * slice), std::make_pair(0.0, 346.0));
    EXPECT_EQ(fnv1a(v), 0xbd76daf90a3c48fbull);
    // one file of the series names the series
    EXPECT_EQ(fnv1a(readDicomSeries(kDicom / "1-2.dcm", {})), 0xbd76daf90a3c48fbull);
}

TEST(Dicom, SlicesAreOrderedByPositionNotByName) {
    TempDir dir;
    // names sort as z = 0, 12, -12
    fs::copy_file(kDicom / "1-2.dcm", dir / "a.dcm");
    fs::copy_file(kDicom / "1-1.dcm", dir / "b.dcm");
    fs::copy_file(kDicom / "1-3.dcm", dir / "c.dcm");
    const Volume v = readDicomSeries(dir.path(), {});
    EXPECT_EQ(v.header.files, (std::vector<fs::path>{dir / "c.dcm", dir / "a.dcm", dir / "b.dcm"}));
    EXPECT_EQ(fnv1a(v), 0xbd76daf90a3c48fbull);
}

TEST(Dicom, MissingSliceIsAGapUnlessOnlyTwoAreLeft) {
    TempDir dir;
    // Without the middle file the shared set is two slices 24 mm apart: a valid stack, not a gap.
    fs::create_directory(dir / "two");
    fs::copy_file(kDicom / "1-1.dcm", dir / "two" / "1-1.dcm");
    fs::copy_file(kDicom / "1-3.dcm", dir / "two" / "1-3.dcm");
    const Volume two = readDicomSeries(dir / "two", {});
    EXPECT_EQ(two.header.dims[2], 2);
    EXPECT_NEAR(two.header.spacing[2], 24, 1e-9);
    // Four slices at 0, 12, 24 and 48 mm: the one at 36 is missing.
    fs::create_directory(dir / "gap");
    copyPatched("1-1.dcm", dir / "gap" / "s1.dcm", 0);
    copyPatched("1-1.dcm", dir / "gap" / "s2.dcm", 12);
    copyPatched("1-1.dcm", dir / "gap" / "s3.dcm", 24);
    copyPatched("1-1.dcm", dir / "gap" / "s4.dcm", 48);
    expectInputError([&] { return readDicomSeries(dir / "gap", {}); }, dir / "gap",
                     "uneven slice spacing, a missing slice? s3.dcm (at 24 mm) and s4.dcm (at 48 mm) are 24 mm apart, the closest slices 12 mm");
    // The same four, evenly spaced, read.
    copyPatched("1-1.dcm", dir / "gap" / "s4.dcm", 36);
    const Volume four = readDicomSeries(dir / "gap", {});
    EXPECT_EQ(four.header.dims[2], 4);
    EXPECT_NEAR(four.header.spacing[2], 12, 1e-9);
}

TEST(Dicom, DuplicatePositionsAndMixedSeriesAreRefused) {
    TempDir dir;
    fs::create_directory(dir / "dup");
    copyPatched("1-1.dcm", dir / "dup" / "x.dcm", kKeepZ);
    copyPatched("1-2.dcm", dir / "dup" / "y.dcm", 12);
    expectInputError([&] { return readDicomSeries(dir / "dup", {}); }, dir / "dup", "duplicate slices: x.dcm and y.dcm are both at 12 mm");

    fs::create_directory(dir / "mixed");
    const std::string other = kSeries.substr(0, kSeries.size() - 1) + "9";
    copyPatched("1-1.dcm", dir / "mixed" / "1.dcm", kKeepZ);
    copyPatched("1-2.dcm", dir / "mixed" / "2.dcm", kKeepZ);
    copyPatched("1-3.dcm", dir / "mixed" / "3.dcm", kKeepZ, other);
    expectInputError([&] { return readDicomSeries(dir / "mixed", {}); }, dir / "mixed",
                     "mixed series: 2 series in one directory: " + kSeries + " (2 files), " + other + " (1 file)");
    // a file of the directory chooses its series
    EXPECT_EQ(readDicomSeries(dir / "mixed" / "2.dcm", {}).header.dims[2], 2);
    EXPECT_EQ(readDicomSeries(dir / "mixed" / "3.dcm", {}).header.dims[2], 1);
}

// A minimal single-frame Explicit VR Little Endian DICOM file: rows x cols int16 pixels.
struct SyntheticSlice {
    std::string modality = "CT";
    std::string series = "1.2.826.0.1.3680043.2.1125.7.1";
    double z = 0;
    std::optional<std::pair<double, double>> rescale;  // slope, intercept
    std::vector<std::int16_t> pixels;                  // 3 rows of 4
};

void dicomElement(Bytes& out, std::uint16_t group, std::uint16_t element, const std::string& vr, Bytes value) {
    if (value.size() % 2) value.push_back(vr == "UI" ? 0 : ' ');
    const std::size_t at = out.size();
    put(out, at, group);
    put(out, at + 2, element);
    out.push_back(std::uint8_t(vr[0]));
    out.push_back(std::uint8_t(vr[1]));
    if (vr == "OB" || vr == "OW") {
        put(out, out.size(), std::uint16_t(0));
        put(out, out.size(), std::uint32_t(value.size()));
    } else {
        put(out, out.size(), std::uint16_t(value.size()));
    }
    out.insert(out.end(), value.begin(), value.end());
}

Bytes us(std::uint16_t v) { return values(std::vector<std::uint16_t>{v}); }

Bytes syntheticDicom(const SyntheticSlice& s, int instance) {
    const std::string sop_class = s.modality == "CT" ? "1.2.840.10008.5.1.4.1.1.2" : "1.2.840.10008.5.1.4.1.1.4";
    const std::string sop = s.series + "." + std::to_string(instance);
    Bytes meta;
    dicomElement(meta, 0x0002, 0x0001, "OB", Bytes{0, 1});
    dicomElement(meta, 0x0002, 0x0002, "UI", text(sop_class));
    dicomElement(meta, 0x0002, 0x0003, "UI", text(sop));
    dicomElement(meta, 0x0002, 0x0010, "UI", text("1.2.840.10008.1.2.1"));
    Bytes out(128, 0);
    for (char c : std::string("DICM")) out.push_back(std::uint8_t(c));
    dicomElement(out, 0x0002, 0x0000, "UL", values(std::vector<std::uint32_t>{std::uint32_t(meta.size())}));
    out.insert(out.end(), meta.begin(), meta.end());
    dicomElement(out, 0x0008, 0x0016, "UI", text(sop_class));
    dicomElement(out, 0x0008, 0x0018, "UI", text(sop));
    dicomElement(out, 0x0008, 0x0060, "CS", text(s.modality));
    dicomElement(out, 0x0020, 0x000d, "UI", text("1.2.826.0.1.3680043.2.1125.7"));
    dicomElement(out, 0x0020, 0x000e, "UI", text(s.series));
    dicomElement(out, 0x0020, 0x0013, "IS", text(std::to_string(instance)));
    dicomElement(out, 0x0020, 0x0032, "DS", text("-10\\-20\\" + std::to_string(s.z)));
    dicomElement(out, 0x0020, 0x0037, "DS", text("1\\0\\0\\0\\1\\0"));
    dicomElement(out, 0x0028, 0x0002, "US", us(1));
    dicomElement(out, 0x0028, 0x0004, "CS", text("MONOCHROME2"));
    dicomElement(out, 0x0028, 0x0010, "US", us(3));
    dicomElement(out, 0x0028, 0x0011, "US", us(4));
    dicomElement(out, 0x0028, 0x0030, "DS", text("0.5\\0.25"));
    dicomElement(out, 0x0028, 0x0100, "US", us(16));
    dicomElement(out, 0x0028, 0x0101, "US", us(16));
    dicomElement(out, 0x0028, 0x0102, "US", us(15));
    dicomElement(out, 0x0028, 0x0103, "US", us(1));
    if (s.rescale) {
        dicomElement(out, 0x0028, 0x1052, "DS", text(std::to_string(s.rescale->second)));
        dicomElement(out, 0x0028, 0x1053, "DS", text(std::to_string(s.rescale->first)));
    }
    dicomElement(out, 0x7fe0, 0x0010, "OW", values(s.pixels));
    return out;
}

std::vector<std::int16_t> pixels(int base) {
    std::vector<std::int16_t> p(12);
    for (int i = 0; i < 12; ++i) p[std::size_t(i)] = std::int16_t(base + 37 * i);
    return p;
}

TEST(Dicom, UniformRescaleIsKeptInTheHeaderWithTheStoredValues) {
    TempDir dir;
    for (int i = 0; i < 3; ++i)
        writeBytes(dir / ("ct" + std::to_string(i) + ".dcm"),
                   syntheticDicom({"CT", "1.2.826.0.1.3680043.2.1125.7.1", 2.5 * (2 - i), std::make_pair(1.0, -1024.0), pixels(100 * i)}, i));
    writeBytes(dir / "notes.txt", text("not DICOM\n"));
    const Volume v = readDicomSeries(dir.path(), {});
    EXPECT_EQ(v.header.dims, (std::array<std::int64_t, 3>{4, 3, 3}));
    EXPECT_EQ(v.header.type, VoxelType::Int16);
    EXPECT_EQ(v.header.modality, "CT");
    EXPECT_EQ(v.header.units, "HU");
    EXPECT_EQ(v.header.rescale_slope, 1.0);
    EXPECT_EQ(v.header.rescale_intercept, -1024.0);
    expectVec(v.header.spacing, {0.25, 0.5, 2.5});  // PixelSpacing is (rows, columns)
    expectVec(v.header.origin, {-10, -20, 0});
    // ct2 is at z = 0, so it comes first
    EXPECT_EQ(v.header.files.front(), dir / "ct2.dcm");
    for (int k = 0; k < 3; ++k)
        for (int i = 0; i < 12; ++i) EXPECT_EQ(v.value(k * 12 + i), 100 * (2 - k) + 37 * i - 1024.0) << k << " " << i;
}

TEST(Dicom, PerSliceRescaleIsAppliedAsFloat) {
    TempDir dir;
    const std::array<std::pair<double, double>, 3> rescale{{{1.0, -1024.0}, {2.0, -1000.0}, {0.5, 10.0}}};
    for (int i = 0; i < 3; ++i)
        writeBytes(dir / ("s" + std::to_string(i) + ".dcm"),
                   syntheticDicom({"CT", "1.2.826.0.1.3680043.2.1125.7.2", 3.0 * i, rescale[std::size_t(i)], pixels(50 * i)}, i));
    const Volume v = readDicomSeries(dir.path(), {});
    EXPECT_EQ(v.header.type, VoxelType::Float32);
    EXPECT_EQ(v.header.rescale_slope, 1.0);
    EXPECT_EQ(v.header.rescale_intercept, 0.0);
    EXPECT_NE(v.header.format.find("per-slice rescale"), std::string::npos) << v.header.format;
    for (int k = 0; k < 3; ++k)
        for (int i = 0; i < 12; ++i) {
            const auto [slope, intercept] = rescale[std::size_t(k)];
            EXPECT_FLOAT_EQ(float(v.value(k * 12 + i)), float(slope * (50 * k + 37 * i) + intercept)) << k << " " << i;
        }
}

TEST(Dicom, BadInputIsAnInputErrorNamingTheProblem) {
    TempDir dir;
    fs::create_directory(dir / "none");
    writeBytes(dir / "none" / "README.md", text("# not DICOM\n"));
    writeBytes(dir / "none" / "metadata.csv", text("a,b\n1,2\n"));
    expectInputError([&] { return readDicomSeries(dir / "none", {}); }, dir / "none", "no DICOM image files in this directory (2 files");
    expectInputError([&] { return readDicomSeries(dir / "none" / "README.md", {}); }, dir / "none" / "README.md",
                     "not a DICOM image file");
    expectInputError([&] { return readDicomSeries(dir / "absent", {}); }, dir / "absent", "no such file or directory");
    fs::create_directory(dir / "big");
    writeBytes(dir / "big" / "a.dcm", syntheticDicom({"MR", "1.2.3.4", 0, std::nullopt, pixels(0)}, 1));
    writeBytes(dir / "big" / "b.dcm", syntheticDicom({"MR", "1.2.3.4", 1, std::nullopt, pixels(0)}, 2));
    expectInputError([&] { return readDicomSeries(dir / "big", ReadLimits{40}); }, dir / "big", "4 x 3 x 2");
}

}  // namespace
}  // namespace fracvol::volume

namespace fracvol::volume {
namespace {

// What tests/fuzz/dicom_fuzz found: files on which Debian's GDCM asserts (and so would end the
// process). Each is refused, naming the file, and the process goes on.
// What tests/fuzz/metaimage_fuzz found: a key metaio copies unchecked into a fixed buffer (the
// process ended in _FORTIFY_SOURCE's overflow check).
TEST(MetaImage, AGarbledKeyIsRefusedBeforeMetaioSeesIt) {
    const fs::path file = fs::path(FRACVOL_SOURCE_DIR) / "tests/fuzz/regressions/metaimage_fuzz/garbled_key.mha";
    expectInputError([&] { return readMetaImage(file, kLimits); }, file, "does not start with a key");
}

TEST(Dicom, FilesGdcmCannotSurviveAreRefusedNamingThem) {
    const fs::path regressions = fs::path(FRACVOL_SOURCE_DIR) / "tests/fuzz/regressions/dicom_fuzz";
    for (const auto& [name, what] : {std::pair{"meta_value_past_end.dcm", "file meta information"},
                                     std::pair{"meta_invalid_vr.dcm", "no valid value representation"},
                                     std::pair{"read_compat_assert.dcm", "GDCM, the DICOM library, ended on it"}}) {
        TempDir dir;
        fs::copy_file(regressions / name, dir / name);
        expectInputError([&] { return readDicomSeries(dir.path(), kLimits); }, dir / name, what);
    }
    // corrupt lengths GDCM allocated gigabytes for (seconds, 3.5 GB) before the address-space bound
    for (const char* name : {"huge_length_slow.dcm", "huge_length_timeout.dcm"}) {
        TempDir dir;
        fs::copy_file(regressions / name, dir / name);
        // refused by the bounded parse (without a sanitizer: GDCM fails its read) or, where the
        // sanitizer aborts the parsing child at the bound, by the child's death
        expectInputError([&] { return readDicomSeries(dir.path(), kLimits); }, dir.path(), "DICOM");
    }
}

}  // namespace
}  // namespace fracvol::volume
