// The TIFF stack, VolVis SLC and VolPack .den readers: the shared data sets (facts from their
// READMEs, checksums cross-checked outside these readers), files written here in both byte
// orders, and bad input, each refused with an InputError naming the file and the problem.
#include <gtest/gtest.h>
#include <tiffio.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "host/common/error.h"
#include "host/volume/readers.h"

namespace fracvol::volume {
namespace {

namespace fs = std::filesystem;
using Bytes = std::vector<std::uint8_t>;

const fs::path kShared = FRACVOL_SHARED_DATA;
const ReadLimits kNoLimits{};

// FNV-1a 64 over the voxel bytes: the checksums below were computed by separate code (Python)
// from the files' bytes: the uncompressed strips at the TIFFs' StripOffsets, an RLE decode of
// the SLC following its README, and the bytes after the .den's 62-byte header.
std::uint64_t fnv1a(const Volume& v) {
    std::uint64_t h = 0xcbf29ce484222325ull;
    for (std::size_t i = 0; i < v.voxels.size(); ++i) h = (h ^ v.voxels.data()[i]) * 0x100000001b3ull;
    return h;
}

std::pair<double, double> valueRange(const Volume& v) {
    double lo = INFINITY, hi = -INFINITY;
    for (std::int64_t i = 0; i < v.voxelCount(); ++i) {
        lo = std::min(lo, v.value(i));
        hi = std::max(hi, v.value(i));
    }
    return {lo, hi};
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// `read` throws an InputError whose message starts with the path and holds every part.
void expectInputError(const std::function<void()>& read, const fs::path& path,
                      std::initializer_list<std::string> parts) {
    try {
        read();
        ADD_FAILURE() << path << ": read without an error";
    } catch (const InputError& e) {
        const std::string m = e.what();
        EXPECT_EQ(m.rfind(path.string() + ": ", 0), 0u) << m;
        for (const std::string& p : parts) EXPECT_TRUE(contains(m, p)) << "\"" << p << "\" not in: " << m;
    } catch (const std::exception& e) {
        ADD_FAILURE() << path << ": not an InputError: " << e.what();
    }
}

Bytes fileBytes(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return Bytes(std::istreambuf_iterator<char>(in), {});
}

void writeBytes(const fs::path& path, const Bytes& bytes) {
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    ASSERT_TRUE(out.good()) << path;
}

void writeText(const fs::path& path, const std::string& text) { writeBytes(path, Bytes(text.begin(), text.end())); }

class VolumeFormatsTest : public ::testing::Test {
protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("fracvol_formats_" + std::to_string(getpid()) + "_" +
                                            ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(dir_);
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }
    fs::path path(const std::string& name) const { return dir_ / name; }
    // The first `keep` bytes of `from`, as `name`.
    fs::path cut(const fs::path& from, std::size_t keep, const std::string& name) const {
        Bytes b = fileBytes(from);
        b.resize(std::min(b.size(), keep));
        writeBytes(path(name), b);
        return path(name);
    }
    fs::path dir_;
};

// ---- TIFF written with libtiff ----

struct Page {
    std::uint32_t width = 0, height = 0;
    std::uint16_t bits = 8, format = SAMPLEFORMAT_UINT, spp = 1, photometric = PHOTOMETRIC_MINISBLACK;
    std::uint16_t compression = COMPRESSION_NONE, predictor = PREDICTOR_NONE;
    std::uint32_t rows_per_strip = 0;  // 0: the whole page in one strip
    std::uint32_t tile = 0;            // tile width and height; 0: strips
    std::uint32_t subfile = 0;
    Bytes data;  // host order, x fastest
};

template <typename T>
Bytes bytesOf(const std::vector<T>& values) {
    Bytes b(values.size() * sizeof(T));
    std::memcpy(b.data(), values.data(), b.size());
    return b;
}

template <typename T>
Page pageOf(std::uint32_t w, std::uint32_t h, std::uint16_t format, const std::function<T(std::uint32_t)>& f) {
    std::vector<T> v(std::size_t(w) * h);
    for (std::uint32_t i = 0; i < v.size(); ++i) v[i] = f(i);
    Page p;
    p.width = w;
    p.height = h;
    p.bits = sizeof(T) * 8;
    p.format = format;
    p.data = bytesOf(v);
    return p;
}

struct TiffExtras {
    std::string description;
    std::optional<float> xres, yres;
    std::uint16_t resolution_unit = RESUNIT_NONE;
};

// mode "wb" big-endian, "wl" little-endian; libtiff swaps the samples it writes.
void writeTiff(const fs::path& path, const char* mode, const std::vector<Page>& pages, const TiffExtras& extras = {}) {
    TIFF* t = TIFFOpen(path.c_str(), mode);
    ASSERT_NE(t, nullptr) << path;
    for (std::size_t z = 0; z < pages.size(); ++z) {
        const Page& p = pages[z];
        TIFFSetField(t, TIFFTAG_IMAGEWIDTH, p.width);
        TIFFSetField(t, TIFFTAG_IMAGELENGTH, p.height);
        TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, p.bits);
        TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, p.spp);
        TIFFSetField(t, TIFFTAG_SAMPLEFORMAT, p.format);
        TIFFSetField(t, TIFFTAG_PHOTOMETRIC, p.photometric);
        TIFFSetField(t, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
        TIFFSetField(t, TIFFTAG_COMPRESSION, p.compression);
        if (p.predictor != PREDICTOR_NONE) TIFFSetField(t, TIFFTAG_PREDICTOR, p.predictor);
        if (p.subfile) TIFFSetField(t, TIFFTAG_SUBFILETYPE, p.subfile);
        if (z == 0 && !extras.description.empty())
            TIFFSetField(t, TIFFTAG_IMAGEDESCRIPTION, extras.description.c_str());
        if (z == 0 && extras.xres) TIFFSetField(t, TIFFTAG_XRESOLUTION, *extras.xres);
        if (z == 0 && extras.yres) TIFFSetField(t, TIFFTAG_YRESOLUTION, *extras.yres);
        if (z == 0 && (extras.xres || extras.yres)) TIFFSetField(t, TIFFTAG_RESOLUTIONUNIT, extras.resolution_unit);
        const std::size_t px = std::size_t(p.bits / 8) * p.spp;
        const std::size_t row = (std::size_t(p.width) * p.bits * p.spp + 7) / 8;
        Bytes copy = p.data;  // libtiff swaps the buffer it is given in place
        if (p.tile) {
            TIFFSetField(t, TIFFTAG_TILEWIDTH, p.tile);
            TIFFSetField(t, TIFFTAG_TILELENGTH, p.tile);
            Bytes tile(std::size_t(p.tile) * p.tile * px);
            for (std::uint32_t y = 0; y < p.height; y += p.tile)
                for (std::uint32_t x = 0; x < p.width; x += p.tile) {
                    std::fill(tile.begin(), tile.end(), 0xEE);  // the padding outside the page
                    for (std::uint32_t r = 0; r < p.tile && y + r < p.height; ++r)
                        std::memcpy(tile.data() + r * p.tile * px, p.data.data() + (y + r) * row + x * px,
                                    std::min<std::size_t>(p.tile, p.width - x) * px);
                    ASSERT_GE(TIFFWriteTile(t, tile.data(), x, y, 0, 0), 0);
                }
        } else {
            const std::uint32_t rps = p.rows_per_strip ? p.rows_per_strip : p.height;
            TIFFSetField(t, TIFFTAG_ROWSPERSTRIP, rps);
            for (std::uint32_t y = 0, s = 0; y < p.height; y += rps, ++s) {
                const std::size_t rows = std::min(rps, p.height - y);
                ASSERT_GE(TIFFWriteEncodedStrip(t, s, copy.data() + y * row, tmsize_t(rows * row)), 0);
            }
        }
        ASSERT_TRUE(TIFFWriteDirectory(t));
    }
    TIFFClose(t);
}

// The raw (undecoded) bytes of page 0's strip 0 as stored in the file.
Bytes rawStrip0(const fs::path& path) {
    TIFF* t = TIFFOpen(path.c_str(), "r");
    if (!t) return {};
    Bytes b(std::size_t(TIFFRawStripSize(t, 0)));
    TIFFReadRawStrip(t, 0, b.data(), tmsize_t(b.size()));
    TIFFClose(t);
    return b;
}

Page uint16Page(std::uint32_t w, std::uint32_t h, std::uint32_t z) {
    return pageOf<std::uint16_t>(w, h, SAMPLEFORMAT_UINT,
                                 [&](std::uint32_t i) { return std::uint16_t(0x0102 + 257 * i + 4099 * z); });
}

std::vector<Page> uint16Stack(std::uint32_t w, std::uint32_t h, std::uint32_t d) {
    std::vector<Page> pages;
    for (std::uint32_t z = 0; z < d; ++z) pages.push_back(uint16Page(w, h, z));
    return pages;
}

// ---- shared data ----

TEST_F(VolumeFormatsTest, BeadsTiffIsAnAnisotropicUint8ImageJStack) {
    const fs::path file = kShared / "microscopy_beads_tiff" / "Bead_Image1_crop.tif";
    const Volume v = readTiffStack(file, kNoLimits);
    EXPECT_EQ(v.header.dims, (std::array<std::int64_t, 3>{150, 150, 41}));
    // the file's BitsPerSample is 8 (a palette page: ImageJ's LUT), not 16 as ITK reported
    EXPECT_EQ(v.header.type, VoxelType::UInt8);
    EXPECT_EQ(v.voxels.size(), 150u * 150u * 41u);
    EXPECT_TRUE(v.header.spacing_known);
    // XResolution = YResolution = 44.460534 pixels per µm, ImageJ spacing=0.125
    EXPECT_NEAR(v.header.spacing[0], 1 / 44.460534, 1e-7);
    EXPECT_NEAR(v.header.spacing[1], 1 / 44.460534, 1e-7);
    EXPECT_DOUBLE_EQ(v.header.spacing[2], 0.125);
    EXPECT_EQ(valueRange(v), (std::pair<double, double>{1, 156}));
    EXPECT_EQ(fnv1a(v), 0xfcb6ebd709f3d5c5ull);
    EXPECT_EQ(v.header.format,
              "TIFF stack (41 pages, uint8, big-endian, palette indices, ImageJ, spacing in \xC2\xB5m)");
    ASSERT_EQ(v.header.files.size(), 1u);
    EXPECT_EQ(v.header.files[0].string(), file.string());
}

TEST_F(VolumeFormatsTest, ArabidopsisTiffHasNoSpacing) {
    const Volume v =
        readTiffStack(kShared / "microscopy_arabidopsis_embryo_tiff" / "arabidopsis-embryo.tif", kNoLimits);
    EXPECT_EQ(v.header.dims, (std::array<std::int64_t, 3>{109, 112, 106}));
    EXPECT_EQ(v.header.type, VoxelType::UInt8);
    EXPECT_FALSE(v.header.spacing_known);
    EXPECT_EQ(v.header.spacing, (Vec3{1, 1, 1}));
    EXPECT_EQ(valueRange(v), (std::pair<double, double>{0, 255}));
    EXPECT_EQ(fnv1a(v), 0xf914dd6c92a896deull);
    EXPECT_EQ(v.header.format, "TIFF stack (106 pages, uint8, big-endian, ImageJ)");
}

TEST_F(VolumeFormatsTest, NeghipSlcIsRleDecoded) {
    const Volume v = readSlc(kShared / "sim_neghip_slc" / "neghip.slc", kNoLimits);
    EXPECT_EQ(v.header.dims, (std::array<std::int64_t, 3>{66, 66, 66}));
    EXPECT_EQ(v.header.type, VoxelType::UInt8);
    EXPECT_TRUE(v.header.spacing_known);
    EXPECT_EQ(v.header.spacing, (Vec3{1, 1, 1}));
    EXPECT_EQ(valueRange(v), (std::pair<double, double>{0, 255}));
    EXPECT_EQ(fnv1a(v), 0x5b33aa68485af472ull);
    EXPECT_EQ(v.header.format, "VolVis SLC (RLE)");
}

TEST_F(VolumeFormatsTest, BrainsmallDenIsUint8AfterItsHeader) {
    const Volume v = readVolPackDen(kShared / "mri_head_volpack_den" / "brainsmall.den", kNoLimits);
    EXPECT_EQ(v.header.dims, (std::array<std::int64_t, 3>{128, 128, 84}));
    EXPECT_EQ(v.header.type, VoxelType::UInt8);
    EXPECT_FALSE(v.header.spacing_known);
    EXPECT_EQ(v.header.spacing, (Vec3{1, 1, 1}));
    EXPECT_EQ(valueRange(v), (std::pair<double, double>{0, 202}));
    EXPECT_EQ(fnv1a(v), 0x14612c7132ab9dd6ull);
    EXPECT_EQ(v.header.format, "VolPack .den (little-endian header)");
}

TEST_F(VolumeFormatsTest, SharedFilesOverASmallLimitAreRefused) {
    const ReadLimits small{1000};
    const fs::path tif = kShared / "microscopy_beads_tiff" / "Bead_Image1_crop.tif";
    expectInputError([&] { readTiffStack(tif, small); }, tif, {"150 x 150 x 41", "allowed"});
    const fs::path slc = kShared / "sim_neghip_slc" / "neghip.slc";
    expectInputError([&] { readSlc(slc, small); }, slc, {"66 x 66 x 66", "allowed"});
    const fs::path den = kShared / "mri_head_volpack_den" / "brainsmall.den";
    expectInputError([&] { readVolPackDen(den, small); }, den, {"128 x 128 x 84", "allowed"});
}

// ---- TIFF: byte orders, types, encodings ----

TEST_F(VolumeFormatsTest, TiffBothByteOrdersReadTheSameUint16Values) {
    const auto pages = uint16Stack(5, 3, 4);
    writeTiff(path("le.tif"), "wl", pages);
    writeTiff(path("be.tif"), "wb", pages);
    // the files really differ: the first sample, 0x0102, is stored 02 01 and 01 02
    const Bytes le = rawStrip0(path("le.tif")), be = rawStrip0(path("be.tif"));
    ASSERT_GE(le.size(), 2u);
    ASSERT_GE(be.size(), 2u);
    EXPECT_EQ((std::array<int, 2>{le[0], le[1]}), (std::array<int, 2>{2, 1}));
    EXPECT_EQ((std::array<int, 2>{be[0], be[1]}), (std::array<int, 2>{1, 2}));
    for (const char* name : {"le.tif", "be.tif"}) {
        SCOPED_TRACE(name);
        const Volume v = readTiffStack(path(name), kNoLimits);
        EXPECT_EQ(v.header.dims, (std::array<std::int64_t, 3>{5, 3, 4}));
        EXPECT_EQ(v.header.type, VoxelType::UInt16);
        EXPECT_FALSE(v.header.spacing_known);  // no ImageJ calibration
        for (std::uint32_t z = 0; z < 4; ++z)
            for (std::uint32_t i = 0; i < 15; ++i)
                ASSERT_EQ(v.value(z * 15 + i), double(std::uint16_t(0x0102 + 257 * i + 4099 * z))) << z << " " << i;
    }
    EXPECT_EQ(readTiffStack(path("le.tif"), kNoLimits).header.format, "TIFF stack (4 pages, uint16, little-endian)");
    EXPECT_EQ(readTiffStack(path("be.tif"), kNoLimits).header.format, "TIFF stack (4 pages, uint16, big-endian)");
}

TEST_F(VolumeFormatsTest, TiffSampleTypesMapToVoxelTypes) {
    struct Case {
        const char* name;
        Page page;
        VoxelType type;
        std::function<double(std::uint32_t)> value;
    };
    const std::vector<Case> cases = {
        {"uint8", pageOf<std::uint8_t>(4, 3, SAMPLEFORMAT_UINT, [](std::uint32_t i) { return std::uint8_t(250 + i); }),
         VoxelType::UInt8, [](std::uint32_t i) { return double(std::uint8_t(250 + i)); }},
        {"int8", pageOf<std::int8_t>(4, 3, SAMPLEFORMAT_INT, [](std::uint32_t i) { return std::int8_t(-6 + int(i)); }),
         VoxelType::Int8, [](std::uint32_t i) { return -6.0 + i; }},
        {"int16",
         pageOf<std::int16_t>(4, 3, SAMPLEFORMAT_INT,
                              [](std::uint32_t i) { return std::int16_t(-30000 + 5000 * int(i)); }),
         VoxelType::Int16, [](std::uint32_t i) { return double(std::int16_t(-30000 + 5000 * int(i))); }},
        {"uint32",
         pageOf<std::uint32_t>(4, 3, SAMPLEFORMAT_UINT, [](std::uint32_t i) { return 0xF0000000u + 65537u * i; }),
         VoxelType::UInt32, [](std::uint32_t i) { return double(0xF0000000u + 65537u * i); }},
        {"int32",
         pageOf<std::int32_t>(4, 3, SAMPLEFORMAT_INT,
                              [](std::uint32_t i) { return std::int32_t(-2000000000 + 300000000LL * i); }),
         VoxelType::Int32, [](std::uint32_t i) { return -2000000000.0 + 300000000.0 * i; }},
        {"float32", pageOf<float>(4, 3, SAMPLEFORMAT_IEEEFP, [](std::uint32_t i) { return -1.5f + 0.25f * float(i); }),
         VoxelType::Float32, [](std::uint32_t i) { return -1.5 + 0.25 * i; }},
        {"float64", pageOf<double>(4, 3, SAMPLEFORMAT_IEEEFP, [](std::uint32_t i) { return 1e-300 * (1 + i); }),
         VoxelType::Float64, [](std::uint32_t i) { return 1e-300 * (1 + i); }},
    };
    for (const Case& c : cases)
        for (const char* mode : {"wl", "wb"}) {
            SCOPED_TRACE(std::string(c.name) + " " + mode);
            const fs::path file = path(std::string(c.name) + mode + ".tif");
            writeTiff(file, mode, {c.page, c.page});
            const Volume v = readTiffStack(file, kNoLimits);
            EXPECT_EQ(v.header.type, c.type);
            EXPECT_EQ(v.header.dims, (std::array<std::int64_t, 3>{4, 3, 2}));
            for (std::uint32_t i = 0; i < 24; ++i) ASSERT_EQ(v.value(i), c.value(i % 12)) << i;
        }
}

TEST_F(VolumeFormatsTest, TiffCompressionStripsAndTilesDecode) {
    // 16-bit big-endian with a horizontal predictor, floats with the float predictor, several
    // strips with a short last one, and tiles that overhang the page
    Page lzw = uint16Page(37, 23, 0);
    lzw.compression = COMPRESSION_LZW;
    lzw.predictor = PREDICTOR_HORIZONTAL;
    lzw.rows_per_strip = 5;
    Page deflate =
        pageOf<float>(37, 23, SAMPLEFORMAT_IEEEFP, [](std::uint32_t i) { return std::sin(0.1f * float(i)); });
    deflate.compression = COMPRESSION_ADOBE_DEFLATE;
    Page float_predictor = deflate;
    float_predictor.predictor = PREDICTOR_FLOATINGPOINT;
    Page tiled = uint16Page(37, 23, 0);
    tiled.tile = 16;
    tiled.compression = COMPRESSION_PACKBITS;
    // libtiff 4.5.0 writes the float predictor wrongly in big-endian files on little-endian hosts
    // (its own reader and Technical Note 3 decode other values): that one is written little-endian
    for (const auto& [name, mode, page, part] :
         {std::tuple{"lzw", "wb", lzw, "LZW"}, std::tuple{"deflate", "wb", deflate, "AdobeDeflate"},
          std::tuple{"predictor", "wl", float_predictor, "AdobeDeflate"}, std::tuple{"tiled", "wb", tiled, "tiled"}}) {
        SCOPED_TRACE(name);
        const fs::path file = path(std::string(name) + ".tif");
        writeTiff(file, mode, {page, page, page});
        const Volume v = readTiffStack(file, kNoLimits);
        ASSERT_EQ(v.header.dims, (std::array<std::int64_t, 3>{37, 23, 3}));
        ASSERT_EQ(v.voxels.size(), 3 * page.data.size());
        for (int z = 0; z < 3; ++z)
            EXPECT_EQ(std::memcmp(v.voxels.data() + z * page.data.size(), page.data.data(), page.data.size()), 0) << z;
        EXPECT_TRUE(contains(v.header.format, part)) << v.header.format;
    }
}

TEST_F(VolumeFormatsTest, TiffImageJCalibrationGivesTheSpacing) {
    const auto pages = uint16Stack(4, 4, 3);
    TiffExtras calibrated{"ImageJ=1.53f\nimages=3\nslices=3\nunit=micron\nspacing=2.5\nloop=false\n", 4.0f, 2.0f};
    writeTiff(path("calibrated.tif"), "wb", pages, calibrated);
    Volume v = readTiffStack(path("calibrated.tif"), kNoLimits);
    EXPECT_TRUE(v.header.spacing_known);
    EXPECT_EQ(v.header.spacing, (Vec3{0.25, 0.5, 2.5}));
    EXPECT_TRUE(contains(v.header.format, "ImageJ, spacing in \xC2\xB5m")) << v.header.format;

    // calibrated in-plane with no spacing=: ImageJ's slice distance is 1 unit
    writeTiff(path("flat.tif"), "wl", pages, {"ImageJ=1.53f\nimages=3\nunit=mm\n", 8.0f, 8.0f});
    v = readTiffStack(path("flat.tif"), kNoLimits);
    EXPECT_TRUE(v.header.spacing_known);
    EXPECT_EQ(v.header.spacing, (Vec3{0.125, 0.125, 1}));

    // resolution tags without ImageJ are a print resolution: no voxel size
    writeTiff(path("dpi.tif"), "wl", pages, {"", 72.0f, 72.0f, RESUNIT_INCH});
    v = readTiffStack(path("dpi.tif"), kNoLimits);
    EXPECT_FALSE(v.header.spacing_known);
    EXPECT_EQ(v.header.spacing, (Vec3{1, 1, 1}));

    // an uncalibrated ImageJ stack
    writeTiff(path("pixel.tif"), "wl", pages, {"ImageJ=1.53f\nimages=3\nunit=pixel\nspacing=3\n", 1.0f, 1.0f});
    EXPECT_FALSE(readTiffStack(path("pixel.tif"), kNoLimits).header.spacing_known);

    writeTiff(path("bad.tif"), "wl", pages, {"ImageJ=1.53f\nimages=3\nunit=mm\nspacing=-2\n", 1.0f, 1.0f});
    expectInputError([&] { readTiffStack(path("bad.tif"), kNoLimits); }, path("bad.tif"), {"spacing=-2"});
    writeTiff(path("count.tif"), "wl", pages, TiffExtras{"ImageJ=1.53f\nimages=7\n", {}, {}});
    expectInputError([&] { readTiffStack(path("count.tif"), kNoLimits); }, path("count.tif"), {"7 images", "3 pages"});
    writeTiff(path("channels.tif"), "wl", pages, TiffExtras{"ImageJ=1.53f\nimages=3\nchannels=3\n", {}, {}});
    expectInputError([&] { readTiffStack(path("channels.tif"), kNoLimits); }, path("channels.tif"), {"3 channels"});
}

// ImageJ's layout for stacks over 4 GiB (one directory, `images=N`, the images one after another
// from the first strip on), written by hand: big-endian, 16-bit, w x h pixels, `data_images` of
// them present.
Bytes imageJContiguousTiff(std::uint32_t images, std::size_t data_images, std::uint16_t w = 3, std::uint16_t h = 2) {
    const std::string desc =
        "ImageJ=1.53f\nimages=" + std::to_string(images) + "\nslices=" + std::to_string(images) + "\n";
    Bytes b = {'M', 'M', 0, 42};
    auto u16 = [&](std::uint32_t v) {
        b.push_back(std::uint8_t(v >> 8));
        b.push_back(std::uint8_t(v));
    };
    auto u32 = [&](std::uint32_t v) {
        u16(v >> 16);
        u16(v & 0xffff);
    };
    const std::uint32_t entries = 9, ifd = 8, desc_at = ifd + 2 + 12 * entries + 4;
    const std::uint32_t data_at = desc_at + std::uint32_t(desc.size() + 1);
    u32(ifd);
    u16(entries);
    auto entry = [&](std::uint16_t tag, std::uint16_t type, std::uint32_t count, std::uint32_t value) {
        u16(tag);
        u16(type);
        u32(count);
        if (type == 3 && count == 1) {
            u16(value);
            u16(0);
        } else {
            u32(value);
        }
    };
    entry(256, 3, 1, w);                                     // ImageWidth
    entry(257, 3, 1, h);                                     // ImageLength
    entry(258, 3, 1, 16);                                    // BitsPerSample
    entry(262, 3, 1, 1);                                     // Photometric: min-is-black
    entry(270, 2, std::uint32_t(desc.size() + 1), desc_at);  // ImageDescription
    entry(273, 4, 1, data_at);                               // StripOffsets
    entry(277, 3, 1, 1);                                     // SamplesPerPixel
    entry(278, 3, 1, h);                                     // RowsPerStrip
    entry(279, 4, 1, 2u * w * h);                            // StripByteCounts: the first image only
    u32(0);
    b.insert(b.end(), desc.begin(), desc.end());
    b.push_back(0);
    for (std::uint32_t i = 0; i < std::uint32_t(w) * h * data_images; ++i) u16(1000 + 7 * i);
    return b;
}

TEST_F(VolumeFormatsTest, TiffImageJContiguousStackReadsEveryImage) {
    writeBytes(path("big.tif"), imageJContiguousTiff(3, 3));
    const Volume v = readTiffStack(path("big.tif"), kNoLimits);
    EXPECT_EQ(v.header.dims, (std::array<std::int64_t, 3>{3, 2, 3}));
    EXPECT_EQ(v.header.type, VoxelType::UInt16);
    for (int i = 0; i < 18; ++i) ASSERT_EQ(v.value(i), 1000 + 7 * i) << i;
    EXPECT_EQ(v.header.format, "TIFF stack (3 images in 1 page, uint16, big-endian, ImageJ contiguous)");

    writeBytes(path("short.tif"), imageJContiguousTiff(3, 2));
    expectInputError([&] { readTiffStack(path("short.tif"), kNoLimits); }, path("short.tif"), {"truncated"});
}

TEST_F(VolumeFormatsTest, TiffThumbnailPagesAreSkipped) {
    Page thumb = pageOf<std::uint8_t>(2, 2, SAMPLEFORMAT_UINT, [](std::uint32_t i) { return std::uint8_t(i); });
    thumb.subfile = FILETYPE_REDUCEDIMAGE;
    // built in order (an insert into the middle trips GCC 12's false -Warray-bounds at -O3)
    std::vector<Page> pages;
    pages.push_back(uint16Page(6, 5, 0));
    pages.push_back(thumb);
    pages.push_back(uint16Page(6, 5, 1));
    pages.push_back(uint16Page(6, 5, 2));
    writeTiff(path("thumb.tif"), "wl", pages);
    const Volume v = readTiffStack(path("thumb.tif"), kNoLimits);
    EXPECT_EQ(v.header.dims, (std::array<std::int64_t, 3>{6, 5, 3}));
    EXPECT_EQ(v.value(30), double(std::uint16_t(0x0102 + 4099)));  // slice 1 is the page after the thumbnail
    EXPECT_EQ(v.value(60), double(std::uint16_t(0x0102 + 2 * 4099)));
    EXPECT_TRUE(contains(v.header.format, "thumbnails skipped")) << v.header.format;
}

// ---- TIFF: bad input ----

TEST_F(VolumeFormatsTest, TruncatedTiffsAreRefused) {
    // ImageJ writes the first directory, the data, then the other directories
    const fs::path beads = kShared / "microscopy_beads_tiff" / "Bead_Image1_crop.tif";
    const fs::path half = cut(beads, 500000, "half.tif");
    expectInputError([&] { readTiffStack(half, kNoLimits); }, half, {"page 2's directory cannot be read", "libtiff"});
    // a directory whose data is missing: refused before the volume is allocated
    writeBytes(path("nodata.tif"), imageJContiguousTiff(1, 0, 300, 200));
    expectInputError([&] { readTiffStack(path("nodata.tif"), kNoLimits); }, path("nodata.tif"),
                     {"truncated: 1 uncompressed pages of 120000 bytes"});
    writeBytes(path("partial.tif"), imageJContiguousTiff(1, 0, 3, 2));
    expectInputError([&] { readTiffStack(path("partial.tif"), kNoLimits); }, path("partial.tif"),
                     {"page 1: strip 0", "cannot be read"});
    // libtiff writes each directory after its data: a cut breaks the chain of pages
    writeTiff(path("whole.tif"), "wl", uint16Stack(20, 20, 4));
    const fs::path chain = cut(path("whole.tif"), std::size_t(fs::file_size(path("whole.tif")) * 2 / 3), "chain.tif");
    expectInputError([&] { readTiffStack(chain, kNoLimits); }, chain, {"cannot be read"});
    // compressed data cut inside a strip
    Page lzw = uint16Page(64, 64, 0);
    lzw.compression = COMPRESSION_LZW;
    writeTiff(path("lzw.tif"), "wl", {lzw});
    const Bytes whole = fileBytes(path("lzw.tif"));
    Bytes damaged = whole;
    // the directory follows the strip: keep it, cut the strip by overwriting its second half
    const Bytes strip = rawStrip0(path("lzw.tif"));
    ASSERT_GT(strip.size(), 100u);
    std::fill(damaged.begin() + 8 + std::ptrdiff_t(strip.size() / 2),
              damaged.begin() + 8 + std::ptrdiff_t(strip.size()), 0xFF);
    writeBytes(path("damaged.tif"), damaged);
    expectInputError([&] { readTiffStack(path("damaged.tif"), kNoLimits); }, path("damaged.tif"),
                     {"page 1", "strip 0"});
    for (std::size_t keep : {0, 3, 8, 100}) {
        const fs::path f = cut(beads, keep, "cut" + std::to_string(keep) + ".tif");
        expectInputError([&] { readTiffStack(f, kNoLimits); }, f, {});
    }
}

TEST_F(VolumeFormatsTest, TiffPagesOfDifferentSizesOrTypesAreRefused) {
    auto pages = uint16Stack(6, 5, 3);
    pages[2] = uint16Stack(6, 4, 1)[0];
    writeTiff(path("sizes.tif"), "wl", pages);
    expectInputError([&] { readTiffStack(path("sizes.tif"), kNoLimits); }, path("sizes.tif"),
                     {"page 3: 6 x 4 pixels", "page 1 has 6 x 5"});
    pages[2] = pageOf<std::uint8_t>(6, 5, SAMPLEFORMAT_UINT, [](std::uint32_t i) { return std::uint8_t(i); });
    writeTiff(path("types.tif"), "wl", pages);
    expectInputError([&] { readTiffStack(path("types.tif"), kNoLimits); }, path("types.tif"),
                     {"page 3: uint8 samples", "page 1 has uint16"});
}

TEST_F(VolumeFormatsTest, TiffRgbAndOtherSampleLayoutsAreRefused) {
    Page rgb = pageOf<std::uint8_t>(4, 4, SAMPLEFORMAT_UINT, [](std::uint32_t i) { return std::uint8_t(i); });
    rgb.data.resize(rgb.data.size() * 3);
    rgb.spp = 3;
    rgb.photometric = PHOTOMETRIC_RGB;
    writeTiff(path("rgb.tif"), "wl", {rgb});
    expectInputError([&] { readTiffStack(path("rgb.tif"), kNoLimits); }, path("rgb.tif"),
                     {"page 1", "3 samples per pixel (RGB)"});
    Page half = pageOf<std::uint16_t>(4, 4, SAMPLEFORMAT_IEEEFP, [](std::uint32_t) { return std::uint16_t(0x3c00); });
    writeTiff(path("half.tif"), "wl", {half});
    expectInputError([&] { readTiffStack(path("half.tif"), kNoLimits); }, path("half.tif"), {"16-bit floats"});
    Page bilevel;
    bilevel.width = 8;
    bilevel.height = 2;
    bilevel.bits = 1;
    bilevel.data = Bytes(2, 0x5a);
    writeTiff(path("bilevel.tif"), "wl", {bilevel});
    expectInputError([&] { readTiffStack(path("bilevel.tif"), kNoLimits); }, path("bilevel.tif"),
                     {"1 bits per sample"});
}

TEST_F(VolumeFormatsTest, ATifThatIsNotTiffIsRefused) {
    writeText(path("text.tif"), "P5\n2 2\n255\nabcd");
    expectInputError([&] { readTiffStack(path("text.tif"), kNoLimits); }, path("text.tif"),
                     {"not a TIFF file", "libtiff"});
    writeText(path("empty.tif"), "");
    expectInputError([&] { readTiffStack(path("empty.tif"), kNoLimits); }, path("empty.tif"), {"empty"});
    expectInputError([&] { readTiffStack(path("missing.tif"), kNoLimits); }, path("missing.tif"), {"no such file"});
}

TEST_F(VolumeFormatsTest, TiffOverTheLimitIsRefusedBeforeReading) {
    writeTiff(path("stack.tif"), "wl", uint16Stack(20, 10, 6));  // 2400 bytes of voxels
    expectInputError([&] { readTiffStack(path("stack.tif"), ReadLimits{2399}); }, path("stack.tif"),
                     {"20 x 10 x 6", "allowed"});
    EXPECT_EQ(readTiffStack(path("stack.tif"), ReadLimits{2400}).voxels.size(), 2400u);
}

// ---- SLC ----

std::string slcHeader(const std::string& dims_bits, const std::string& spacing, int compression, int icon = 2) {
    std::string s = "11111\n" + dims_bits + "\n" + spacing + "\n1 6 0 " + std::to_string(compression) + "\n" +
                    std::to_string(icon) + " " + std::to_string(icon) + " X";
    s.append(std::size_t(3 * icon * icon), '\x11');
    return s;
}

TEST_F(VolumeFormatsTest, SlcRleAndUncompressedRead) {
    // 3 x 2 x 2: slice 0 = 5 5 5 1 2 3 (a run, a literal), slice 1 = 9 x 6
    const std::string slice0("\x03\x05\x83\x01\x02\x03\x00", 7), slice1("\x06\x09\x00", 3);  // 0: the end code
    const std::string rle = slcHeader("3 2 2 8", "0.5 0.5 2.0", 1) + "7 X" + slice0 + "\n3 X" + slice1;
    writeText(path("rle.slc"), rle);
    const Volume a = readSlc(path("rle.slc"), kNoLimits);
    EXPECT_EQ(a.header.dims, (std::array<std::int64_t, 3>{3, 2, 2}));
    EXPECT_EQ(a.header.spacing, (Vec3{0.5, 0.5, 2.0}));
    EXPECT_EQ(a.header.format, "VolVis SLC (RLE)");
    const std::vector<double> want = {5, 5, 5, 1, 2, 3, 9, 9, 9, 9, 9, 9};
    for (std::size_t i = 0; i < want.size(); ++i) EXPECT_EQ(a.value(std::int64_t(i)), want[i]) << i;

    std::string raw = slcHeader("3 2 2 8", "1 1 1", 0, 0);
    for (double w : want) raw.push_back(char(w));
    writeText(path("raw.slc"), raw);
    const Volume b = readSlc(path("raw.slc"), kNoLimits);
    EXPECT_EQ(b.header.format, "VolVis SLC (uncompressed)");
    ASSERT_EQ(b.voxels.size(), a.voxels.size());
    EXPECT_EQ(std::memcmp(a.voxels.data(), b.voxels.data(), a.voxels.size()), 0);
}

TEST_F(VolumeFormatsTest, BadSlcFilesAreRefused) {
    const fs::path neghip = kShared / "sim_neghip_slc" / "neghip.slc";
    const fs::path half = cut(neghip, 80000, "half.slc");
    expectInputError([&] { readSlc(half, kNoLimits); }, half, {"truncated"});
    const fs::path header_only = cut(neghip, 40, "header.slc");
    expectInputError([&] { readSlc(header_only, kNoLimits); }, header_only, {"truncated"});

    Bytes magic = fileBytes(neghip);
    magic[4] = '2';
    writeBytes(path("magic.slc"), magic);
    expectInputError([&] { readSlc(path("magic.slc"), kNoLimits); }, path("magic.slc"), {"magic number"});

    auto slc = [&](const std::string& name, const std::string& text) {
        writeText(path(name), text);
        return path(name);
    };
    const std::string h = slcHeader("2 2 1 8", "1 1 1", 1);
    const fs::path past = slc("past.slc", h + std::string("3 X\x05\x07\x00", 6));
    expectInputError([&] { readSlc(past, kNoLimits); }, past, {"slice 0", "runs past the slice", "run of 5"});
    const fs::path literal = slc("literal.slc", h + std::string("3 X\x83\x01\x02", 6));
    expectInputError([&] { readSlc(literal, kNoLimits); }, literal, {"slice 0", "literal run of 3"});
    const fs::path few = slc("few.slc", h + std::string("3 X\x02\x07\x00", 6));
    expectInputError([&] { readSlc(few, kNoLimits); }, few, {"holds 2 voxels, the slice has 4"});
    const fs::path size = slc("size.slc", h + std::string("9 X\x04\x07\x00", 6));
    expectInputError([&] { readSlc(size, kNoLimits); }, size, {"truncated", "9 bytes of RLE data"});
    const fs::path no_x = slc("nox.slc", h + std::string("3 Y\x04\x07\x00", 6));
    expectInputError([&] { readSlc(no_x, kNoLimits); }, no_x, {"'X' expected"});

    expectInputError([&] { readSlc(slc("bits.slc", slcHeader("2 2 1 16", "1 1 1", 0)), kNoLimits); }, path("bits.slc"),
                     {"16 bits per voxel"});
    expectInputError([&] { readSlc(slc("spacing.slc", slcHeader("2 2 1 8", "1 0 1", 0)), kNoLimits); },
                     path("spacing.slc"), {"spacing", "positive"});
    expectInputError([&] { readSlc(slc("nan.slc", slcHeader("2 2 1 8", "1 nan 1", 0)), kNoLimits); }, path("nan.slc"),
                     {"spacing: a number expected"});
    expectInputError([&] { readSlc(slc("comp.slc", slcHeader("2 2 1 8", "1 1 1", 2)), kNoLimits); }, path("comp.slc"),
                     {"compression 2"});
    expectInputError([&] { readSlc(slc("dims.slc", slcHeader("2 x2 1 8", "1 1 1", 0)), kNoLimits); }, path("dims.slc"),
                     {"dims: an integer expected", "\"x2\""});
    expectInputError([&] { readSlc(slc("zero.slc", slcHeader("2 0 1 8", "1 1 1", 0)), kNoLimits); }, path("zero.slc"),
                     {"at least 1"});
    expectInputError(
        [&] { readSlc(slc("overflow.slc", slcHeader("4294967296 4294967296 4294967296 8", "1 1 1", 1)), kNoLimits); },
        path("overflow.slc"), {"overflows 64 bits"});
    expectInputError([&] { readSlc(slc("huge.slc", slcHeader("100 100 100 8", "1 1 1", 1)), ReadLimits{999999}); },
                     path("huge.slc"), {"100 x 100 x 100", "allowed"});
    // more bytes than any RLE encoding of 2 x 2 x 1 takes
    expectInputError([&] { readSlc(slc("long.slc", h + "3 X\x04\x07" + std::string(100, '\0')), kNoLimits); },
                     path("long.slc"), {"more than an SLC of 2 x 2 x 1"});
}

// ---- VolPack .den ----

Bytes denFile(bool big, std::array<int, 3> dims, std::int32_t map_length, std::size_t voxels, int version = 1) {
    Bytes b;
    auto put = [&](std::uint32_t v, int bytes) {
        for (int k = 0; k < bytes; ++k) {
            const int shift = 8 * (big ? bytes - 1 - k : k);
            b.push_back(std::uint8_t(v >> shift));
        }
    };
    put(std::uint32_t(version), 2);
    for (int block = 0; block < 3; ++block) {  // orig, extr, map: min, max, len
        for (int a = 0; a < 3; ++a) put(0, 2);
        for (int a = 0; a < 3; ++a) put(std::uint32_t(dims[a] - 1), 2);
        for (int a = 0; a < 3; ++a) put(std::uint32_t(dims[a]), 2);
    }
    put(3, 2);  // map_warps
    put(std::uint32_t(map_length), 4);
    for (std::size_t i = 0; i < voxels; ++i) b.push_back(std::uint8_t(i * 3));
    return b;
}

TEST_F(VolumeFormatsTest, DenBothHeaderByteOrdersRead) {
    writeBytes(path("le.den"), denFile(false, {3, 2, 2}, 12, 12));
    writeBytes(path("be.den"), denFile(true, {3, 2, 2}, 12, 12));
    for (const char* name : {"le.den", "be.den"}) {
        SCOPED_TRACE(name);
        const Volume v = readVolPackDen(path(name), kNoLimits);
        EXPECT_EQ(v.header.dims, (std::array<std::int64_t, 3>{3, 2, 2}));
        for (int i = 0; i < 12; ++i) ASSERT_EQ(v.value(i), 3 * i);
    }
    EXPECT_EQ(readVolPackDen(path("be.den"), kNoLimits).header.format, "VolPack .den (big-endian header)");
}

TEST_F(VolumeFormatsTest, BadDenFilesAreRefused) {
    const fs::path brain = kShared / "mri_head_volpack_den" / "brainsmall.den";
    const fs::path half = cut(brain, 700000, "half.den");
    expectInputError([&] { readVolPackDen(half, kNoLimits); }, half, {"truncated", "128 x 128 x 84", "1376256"});
    const fs::path header = cut(brain, 61, "header.den");
    expectInputError([&] { readVolPackDen(header, kNoLimits); }, header, {"truncated", "62-byte header", "only 61"});

    writeBytes(path("extra.den"), denFile(false, {2, 2, 2}, 8, 9));
    expectInputError([&] { readVolPackDen(path("extra.den"), kNoLimits); }, path("extra.den"),
                     {"2 x 2 x 2", "need 8 bytes", "the file has 9"});
    writeBytes(path("length.den"), denFile(false, {2, 2, 2}, 9, 8));
    expectInputError([&] { readVolPackDen(path("length.den"), kNoLimits); }, path("length.den"),
                     {"map_length 9", "2 x 2 x 2"});
    writeBytes(path("version.den"), denFile(false, {2, 2, 2}, 8, 8, 2));
    expectInputError([&] { readVolPackDen(path("version.den"), kNoLimits); }, path("version.den"),
                     {"not a VolPack .den file"});
    writeBytes(path("negative.den"), denFile(false, {2, -2, 2}, 8, 8));
    expectInputError([&] { readVolPackDen(path("negative.den"), kNoLimits); }, path("negative.den"), {"at least 1"});
    // 16-bit dims cannot overflow; the largest exceed the limit before anything is read
    writeBytes(path("huge.den"), denFile(true, {32767, 32767, 32767}, 0, 0));
    expectInputError([&] { readVolPackDen(path("huge.den"), ReadLimits{1 << 20}); }, path("huge.den"),
                     {"32767 x 32767 x 32767", "allowed"});
}

}  // namespace
}  // namespace fracvol::volume
