// Truths: EXR stores FLOAT R, G, B, A, Z bit-exactly (ZIP is lossless), each under its own
// name as OpenEXR's own reader and writer see it; PNG holds the premultiplied colour
// composited over the background and sRGB-encoded, within 1 LSB of a double-precision reference; bad paths fail as InputError before anything is created; a
// successful write leaves exactly the final file.
#include "host/image/image_io.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfCompression.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfLineOrder.h>
#include <OpenEXR/ImfOutputFile.h>
#include <gtest/gtest.h>
#include <png.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "host/common/error.h"

namespace fracvol {
namespace {
namespace fs = std::filesystem;

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
const std::array<float, 3> kBackground = {0.2f, 0.4f, 0.6f};

// Double precision, clamped like an 8-bit encoder must be; the reference the PNG is held to.
int referenceSrgb8(double linear) {
    if (!(linear > 0.0)) return 0;
    if (linear >= 1.0) return 255;
    const double e =
        linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(linear, 1 / 2.4) - 0.055;
    return int(std::lround(e * 255.0));
}

uint32_t bitsOf(float f) {
    uint32_t u;
    std::memcpy(&u, &f, sizeof u);
    return u;
}

Image makeImage(int width, int height, const std::vector<std::array<float, 4>>& rgba,
                const std::vector<float>& depth) {
    Image img;
    img.width = width;
    img.height = height;
    for (const auto& px : rgba) img.rgba.insert(img.rgba.end(), px.begin(), px.end());
    img.depth = depth;
    return img;
}

// A 3x2 image whose values exercise sign, range, denormals and +inf depth.
Image exrSample() {
    return makeImage(3, 2,
                     {{0.0f, 0.0f, 0.0f, 0.0f},
                      {1.0f, 0.5f, 0.25f, 1.0f},
                      {-0.125f, 3.75f, 1e-40f, 0.75f},
                      {0.1f, 0.2f, 0.3f, 0.4f},
                      {65504.0f, 1e30f, 1.0f / 3.0f, 1.0f},
                      {0.3f, 0.2f, 0.1f, 0.5f}},
                     {kInf, 1.5f, 0.0f, 1e-3f, 12345.678f, kInf});
}

class ImageIoTest : public ::testing::Test {
protected:
    void SetUp() override {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        dir_ = fs::temp_directory_path() /
               ("fracvol_image_io_test-" + std::to_string(::getpid()) + "-" + info->name());
        fs::remove_all(dir_);
        fs::create_directories(dir_);
    }
    void TearDown() override {
        std::error_code ignored;
        fs::remove_all(dir_, ignored);
    }
    std::set<std::string> entries() const {
        std::set<std::string> names;
        for (const auto& e : fs::directory_iterator(dir_)) names.insert(e.path().filename());
        return names;
    }
    fs::path dir_;
};

// Runs fn, expects an InputError whose message contains every needle.
template <class Fn>
void expectInputError(Fn&& fn, const std::vector<std::string>& needles) {
    try {
        fn();
        ADD_FAILURE() << "expected InputError";
    } catch (const InputError& e) {
        for (const auto& n : needles) {
            EXPECT_NE(std::string(e.what()).find(n), std::string::npos)
                << "message \"" << e.what() << "\" lacks \"" << n << "\"";
        }
    }
}

TEST(ImageFormatFor, ByExtensionIgnoringCase) {
    EXPECT_EQ(imageFormatFor("a/b.exr"), ImageFormat::Exr);
    EXPECT_EQ(imageFormatFor("B.EXR"), ImageFormat::Exr);
    EXPECT_EQ(imageFormatFor("c.png"), ImageFormat::Png);
    EXPECT_EQ(imageFormatFor("d.PnG"), ImageFormat::Png);
}

TEST(ImageFormatFor, UnknownExtensionIsInputErrorNamingIt) {
    expectInputError([] { imageFormatFor("x.jpg"); },
                     {"'x.jpg'", "'.jpg'", "expected .png or .exr"});
    expectInputError([] { imageFormatFor("out.exr.bak"); }, {"'.bak'"});
    expectInputError([] { imageFormatFor("render"); }, {"'render'", "no image extension"});
}

TEST(Srgb, MatchesTheStandardCurve) {
    EXPECT_EQ(srgbEncode(0.0f), 0.0f);
    EXPECT_NEAR(srgbEncode(1.0f), 1.0f, 1e-6f);
    EXPECT_NEAR(srgbEncode(0.5f), 0.735357f, 1e-5f);          // published value
    EXPECT_NEAR(srgbEncode(0.002f), 12.92f * 0.002f, 1e-7f);  // linear toe
    EXPECT_NEAR(srgbDecode(0.5f), 0.214041f, 1e-5f);
    for (int i = 0; i <= 1000; ++i) {
        const float x = float(i) / 1000.0f;
        EXPECT_NEAR(srgbDecode(srgbEncode(x)), x, 2e-6f + 1e-5f * x) << "x " << x;
    }
    // Every 8-bit code survives decode -> encode -> round.
    for (int code = 0; code < 256; ++code) {
        const float e = srgbEncode(srgbDecode(float(code) / 255.0f));
        EXPECT_EQ(std::lround(e * 255.0f), code);
    }
}

TEST_F(ImageIoTest, ExrRoundTripIsExactWithAllChannels) {
    const Image src = exrSample();
    const fs::path path = dir_ / "frame.exr";
    writeImage(path, src, kBackground);

    Imf::InputFile in(path.c_str());
    std::set<std::string> names;
    for (auto it = in.header().channels().begin(); it != in.header().channels().end(); ++it) {
        names.insert(it.name());
        EXPECT_EQ(it.channel().type, Imf::FLOAT) << "channel " << it.name();
    }
    EXPECT_EQ(names, (std::set<std::string>{"R", "G", "B", "A", "Z"}));

    const Image back = readExr(path);
    ASSERT_EQ(back.width, src.width);
    ASSERT_EQ(back.height, src.height);
    ASSERT_EQ(back.rgba.size(), src.rgba.size());
    ASSERT_EQ(back.depth.size(), src.depth.size());
    for (size_t i = 0; i < src.rgba.size(); ++i) {
        EXPECT_EQ(bitsOf(back.rgba[i]), bitsOf(src.rgba[i]))
            << "pixel " << i / 4 << " channel "
            << "RGBA"[i % 4] << ": wrote " << src.rgba[i] << " read " << back.rgba[i];
    }
    for (size_t i = 0; i < src.depth.size(); ++i) {
        EXPECT_EQ(bitsOf(back.depth[i]), bitsOf(src.depth[i]))
            << "depth " << i << ": wrote " << src.depth[i] << " read " << back.depth[i];
    }
    EXPECT_TRUE(std::isinf(back.depth[0]) && back.depth[0] > 0);
}

// Channel c of pixel i in the tests that read or write with OpenEXR's own API: distinct per
// channel and per pixel, so a swapped channel, a flipped row or a wrong stride reads wrong.
float channelValue(int c, int i) { return float(1000 * (c + 1) + i) + 0.25f; }
const char* const kChannelNames[] = {"R", "G", "B", "A", "Z"};

// The writer, checked with OpenEXR's reader and the channel names the file claims, not
// with fracvol's own channel table (a swap there would cancel out in readExr).
TEST_F(ImageIoTest, ExrChannelsReadByNameWithOpenExrAreTheWrittenOnes) {
    const int width = 4, height = 3, pixels = width * height;
    Image src;
    src.width = width;
    src.height = height;
    for (int i = 0; i < pixels; ++i) {
        for (int c = 0; c < 4; ++c) src.rgba.push_back(channelValue(c, i));
        src.depth.push_back(channelValue(4, i));
    }
    const fs::path path = dir_ / "channels.exr";
    writeImage(path, src, kBackground);

    Imf::InputFile in(path.c_str());
    const Imf::Header& header = in.header();
    // docs: lossless ZIP (image_io.cpp; README "float R, G, B, A ... and Z")
    EXPECT_EQ(header.compression(), Imf::ZIP_COMPRESSION);
    EXPECT_EQ(header.lineOrder(), Imf::INCREASING_Y);
    const Imath::Box2i dw = header.dataWindow();
    ASSERT_EQ(dw.min, Imath::V2i(0, 0));
    ASSERT_EQ(dw.max, Imath::V2i(width - 1, height - 1));
    EXPECT_EQ(header.displayWindow(), dw);

    std::vector<std::vector<float>> planes(5, std::vector<float>(pixels, kNaN));
    Imf::FrameBuffer fb;
    for (int c = 0; c < 5; ++c) {
        const Imf::Channel* ch = header.channels().findChannel(kChannelNames[c]);
        ASSERT_NE(ch, nullptr) << "no channel " << kChannelNames[c];
        EXPECT_EQ(ch->type, Imf::FLOAT) << kChannelNames[c];
        EXPECT_EQ(ch->xSampling, 1);
        EXPECT_EQ(ch->ySampling, 1);
        fb.insert(kChannelNames[c], Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(planes[c].data()),
                                               sizeof(float), sizeof(float) * width));
    }
    in.setFrameBuffer(fb);
    in.readPixels(dw.min.y, dw.max.y);
    for (int c = 0; c < 5; ++c) {
        for (int i = 0; i < pixels; ++i) {
            EXPECT_EQ(bitsOf(planes[c][i]), bitsOf(channelValue(c, i)))
                << "channel " << kChannelNames[c] << " pixel (" << i % width << ", " << i / width
                << "): expected " << channelValue(c, i) << " read " << planes[c][i];
        }
    }
}

// The reader, on a file written with OpenEXR's own writer by channel name (channels
// inserted out of order, so the file's alphabetical order differs from R, G, B, A, Z).
TEST_F(ImageIoTest, ReadExrTakesEachChannelByName) {
    const int width = 3, height = 2, pixels = width * height;
    const fs::path path = dir_ / "foreign.exr";
    std::vector<std::vector<float>> planes(5);
    for (int c = 0; c < 5; ++c)
        for (int i = 0; i < pixels; ++i) planes[c].push_back(channelValue(c, i));
    {
        Imf::Header header(width, height);
        Imf::FrameBuffer fb;
        for (int c : {4, 2, 0, 3, 1}) {
            header.channels().insert(kChannelNames[c], Imf::Channel(Imf::FLOAT));
            fb.insert(kChannelNames[c], Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(planes[c].data()),
                                                   sizeof(float), sizeof(float) * width));
        }
        Imf::OutputFile out(path.c_str(), header);
        out.setFrameBuffer(fb);
        out.writePixels(height);
    }
    const Image back = readExr(path);
    ASSERT_EQ(back.width, width);
    ASSERT_EQ(back.height, height);
    ASSERT_EQ(back.rgba.size(), size_t(4 * pixels));
    ASSERT_EQ(back.depth.size(), size_t(pixels));
    for (int i = 0; i < pixels; ++i) {
        for (int c = 0; c < 4; ++c) {
            EXPECT_EQ(bitsOf(back.rgba[4 * i + c]), bitsOf(channelValue(c, i)))
                << "rgba[" << c << "] of pixel " << i << ": expected channel " << kChannelNames[c] << " = "
                << channelValue(c, i) << ", read " << back.rgba[4 * i + c];
        }
        EXPECT_EQ(bitsOf(back.depth[i]), bitsOf(channelValue(4, i)))
            << "depth of pixel " << i << ": expected Z = " << channelValue(4, i) << ", read " << back.depth[i];
    }
}

TEST_F(ImageIoTest, ReadExrWithoutDepthIsInputErrorNamingTheChannel) {
    const fs::path path = dir_ / "rgba_only.exr";
    {
        Imf::Header header(1, 1);
        for (const char* c : {"R", "G", "B", "A"})
            header.channels().insert(c, Imf::Channel(Imf::FLOAT));
        float px[4] = {1, 2, 3, 4};
        Imf::FrameBuffer fb;
        for (int c = 0; c < 4; ++c) {
            fb.insert(std::string(1, "RGBA"[c]),
                      Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(px + c), 16, 16));
        }
        Imf::OutputFile out(path.c_str(), header);
        out.setFrameBuffer(fb);
        out.writePixels(1);
    }
    expectInputError([&] { readExr(path); }, {path.string(), "'Z'"});
    expectInputError([&] { readExr(dir_ / "absent.exr"); }, {"absent.exr"});
}

TEST_F(ImageIoTest, PngIsCompositedSrgbRgb8) {
    // Row 0 (top): opaque red, empty (background only), half covered.
    // Row 1: opaque 18% grey, over-bright and inf (clamp to 255), negative and NaN (clamp to 0).
    const std::vector<std::array<float, 4>> px = {
        {1.0f, 0.0f, 0.0f, 1.0f},    {0.0f, 0.0f, 0.0f, 0.0f}, {0.25f, 0.1f, 0.0f, 0.5f},
        {0.18f, 0.18f, 0.18f, 1.0f}, {4.0f, kInf, 0.5f, 1.0f}, {-1.0f, kNaN, 0.001f, 1.0f}};
    const Image src = makeImage(3, 2, px, std::vector<float>(6, kInf));
    const fs::path path = dir_ / "frame.png";
    writeImage(path, src, kBackground);

    png_image header{};
    header.version = PNG_IMAGE_VERSION;
    ASSERT_TRUE(png_image_begin_read_from_file(&header, path.c_str())) << header.message;
    EXPECT_EQ(header.format, png_uint_32(PNG_FORMAT_RGB)) << "expected 8-bit RGB without alpha";
    png_image_free(&header);

    int width = 0, height = 0;
    const std::vector<uint8_t> rgb = readPngRgb8(path, width, height);
    ASSERT_EQ(width, 3);
    ASSERT_EQ(height, 2);
    ASSERT_EQ(rgb.size(), size_t(3 * 3 * 2));
    for (size_t i = 0; i < px.size(); ++i) {
        for (int c = 0; c < 3; ++c) {
            const double linear = double(px[i][c]) + (1.0 - double(px[i][3])) * kBackground[c];
            const int expected = referenceSrgb8(linear);
            EXPECT_NEAR(int(rgb[3 * i + c]), expected, 1)
                << "pixel " << i << " channel "
                << "RGB"[c] << ": premultiplied " << px[i][c] << " alpha " << px[i][3] << " over "
                << kBackground[c] << " = linear " << linear;
        }
    }
    // Exact anchors that need no reference curve.
    EXPECT_EQ(rgb[0], 255);
    EXPECT_EQ(rgb[1], 0);
    EXPECT_EQ(rgb[3 * 4 + 0], 255);
    EXPECT_EQ(rgb[3 * 4 + 1], 255);
    EXPECT_EQ(rgb[3 * 5 + 0], 0);
    EXPECT_EQ(rgb[3 * 5 + 1], 0);
}

TEST_F(ImageIoTest, UnknownExtensionFailsWithoutCreatingAnything) {
    const fs::path path = dir_ / "x.jpg";
    expectInputError([&] { checkOutputWritable(path); }, {"'.jpg'"});
    expectInputError([&] { writeImage(path, exrSample(), kBackground); }, {"'.jpg'"});
    EXPECT_TRUE(entries().empty());
}

TEST_F(ImageIoTest, MissingDirectoryIsInputError) {
    const fs::path path = dir_ / "missing" / "out.png";
    expectInputError([&] { checkOutputWritable(path); },
                     {path.string(), "No such file or directory"});
    expectInputError([&] { writeImage(path, exrSample(), kBackground); },
                     {path.string(), "No such file or directory"});
    EXPECT_TRUE(entries().empty());
}

// Root ignores chmod 0555, so the unwritable case tests run as is a parent that is a file.
TEST_F(ImageIoTest, ParentThatIsAFileIsInputError) {
    std::ofstream(dir_ / "plain") << "not a directory";
    const fs::path path = dir_ / "plain" / "out.exr";
    expectInputError([&] { checkOutputWritable(path); }, {path.string(), "Not a directory"});
    expectInputError([&] { writeImage(path, exrSample(), kBackground); },
                     {path.string(), "Not a directory"});
    EXPECT_EQ(entries(), (std::set<std::string>{"plain"}));
    EXPECT_EQ(fs::file_size(dir_ / "plain"), std::string("not a directory").size());
}

// The rename is what fails here, so this also proves the temp is cleaned up after it exists.
TEST_F(ImageIoTest, OutputThatIsADirectoryIsInputErrorAndLeavesNoTemp) {
    const fs::path path = dir_ / "out.png";
    fs::create_directory(path);
    expectInputError([&] { checkOutputWritable(path); }, {path.string(), "is a directory"});
    expectInputError([&] { writeImage(path, exrSample(), kBackground); }, {path.string()});
    EXPECT_EQ(entries(), (std::set<std::string>{"out.png"}));
    EXPECT_TRUE(fs::is_directory(path));
}

TEST_F(ImageIoTest, MalformedImageIsRuntimeErrorAndCreatesNothing) {
    Image bad = exrSample();
    bad.rgba.pop_back();
    EXPECT_THROW(writeImage(dir_ / "bad.exr", bad, kBackground), RuntimeError);
    EXPECT_THROW(writeImage(dir_ / "bad.png", bad, kBackground), RuntimeError);
    Image noDepth = exrSample();
    noDepth.depth.clear();
    EXPECT_THROW(writeImage(dir_ / "bad.exr", noDepth, kBackground), RuntimeError);
    EXPECT_NO_THROW(writeImage(dir_ / "ok.png", noDepth, kBackground)) << "PNG has no depth";
    EXPECT_EQ(entries(), (std::set<std::string>{"ok.png"}));
}

TEST_F(ImageIoTest, SuccessfulWritesLeaveOnlyTheFinalFiles) {
    checkOutputWritable(dir_ / "a.exr");
    EXPECT_TRUE(entries().empty()) << "the probe must be removed";

    Image first = exrSample();
    writeImage(dir_ / "a.exr", first, kBackground);
    writeImage(dir_ / "b.png", first, kBackground);
    // Overwriting replaces the old file.
    Image second = first;
    second.rgba[0] = 42.0f;
    writeImage(dir_ / "a.exr", second, kBackground);
    EXPECT_EQ(readExr(dir_ / "a.exr").rgba[0], 42.0f);
    checkOutputWritable(dir_ / "a.exr");  // an existing file is fine; it will be replaced
    EXPECT_EQ(entries(), (std::set<std::string>{"a.exr", "b.png"}));
}

TEST_F(ImageIoTest, BareFileNameUsesTheCurrentDirectory) {
    const fs::path saved = fs::current_path();
    fs::current_path(dir_);
    EXPECT_NO_THROW(checkOutputWritable("here.png"));
    EXPECT_NO_THROW(writeImage("here.png", exrSample(), kBackground));
    fs::current_path(saved);
    EXPECT_EQ(entries(), (std::set<std::string>{"here.png"}));
}

}  // namespace
}  // namespace fracvol
