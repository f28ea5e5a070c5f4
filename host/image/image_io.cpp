#include "host/image/image_io.h"

#include <OpenEXR/Iex.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <png.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <string>
#include <system_error>

#include "host/common/atomic_file.h"
#include "host/common/error.h"

namespace fracvol {
namespace fs = std::filesystem;

namespace {

const auto& quoted = quotedPath;

// Image writers run on the open temporary of writeFileAtomically.
void writeViaTemp(const fs::path& path, const FileWriteBody& body) { writeFileAtomically(path, "output", body); }

// A malformed Image is the caller's bug, not the user's input, hence RuntimeError.
void checkImageShape(const fs::path& path, const Image& img, ImageFormat format) {
    const std::string where = "output " + quoted(path) + ": image " + std::to_string(img.width) +
                              "x" + std::to_string(img.height);
    if (img.width <= 0 || img.height <= 0) throw RuntimeError(where + " has no pixels");
    const size_t pixels = size_t(img.width) * size_t(img.height);
    if (img.rgba.size() != 4 * pixels) {
        throw RuntimeError(where + " has " + std::to_string(img.rgba.size()) +
                           " rgba values (expected " + std::to_string(4 * pixels) + ")");
    }
    // PNG has nowhere to put depth, so only EXR insists on it.
    if (format == ImageFormat::Exr && img.depth.size() != pixels) {
        throw RuntimeError(where + " has " + std::to_string(img.depth.size()) +
                           " depth values (expected " + std::to_string(pixels) + ")");
    }
}

// ---- EXR ----

// OpenEXR's OutputFile writes the line-offset table in its destructor and swallows any error
// there, so we own the stream and remember the first failure ourselves.
class FileOStream final : public Imf::OStream {
public:
    FileOStream(std::FILE* f, const fs::path& name) : Imf::OStream(name.c_str()), file_(f) {}

    void write(const char c[], int n) override {
        if (std::fwrite(c, 1, size_t(n), file_) != size_t(n)) fail("write");
    }
    uint64_t tellp() override {
        const off_t pos = ::ftello(file_);
        if (pos < 0) fail("tell");
        return uint64_t(pos);
    }
    void seekp(uint64_t pos) override {
        if (::fseeko(file_, off_t(pos), SEEK_SET) != 0) fail("seek");
    }
    int error() const { return error_; }

private:
    [[noreturn]] void fail(const char* what) {
        const int err = errno != 0 ? errno : EIO;
        if (error_ == 0) error_ = err;
        throw Iex::IoExc(std::string(what) + " failed: " + errnoText(err));
    }

    std::FILE* file_;
    int error_ = 0;
};

constexpr const char* kExrChannels[] = {"R", "G", "B", "A", "Z"};

void writeExrBody(std::FILE* f, const fs::path& finalPath, const fs::path& tmp, const Image& img) {
    Imf::Header header(img.width, img.height);
    header.compression() = Imf::ZIP_COMPRESSION;  // lossless, so FLOAT round-trips exactly
    for (const char* name : kExrChannels) header.channels().insert(name, Imf::Channel(Imf::FLOAT));

    const Imath::V2i origin(0, 0);
    const size_t rgbaX = 4 * sizeof(float), rgbaY = rgbaX * size_t(img.width);
    Imf::FrameBuffer fb;
    for (int c = 0; c < 4; ++c) {
        fb.insert(kExrChannels[c], Imf::Slice::Make(Imf::FLOAT, img.rgba.data() + c, origin,
                                                    img.width, img.height, rgbaX, rgbaY));
    }
    fb.insert("Z", Imf::Slice::Make(Imf::FLOAT, img.depth.data(), origin, img.width, img.height,
                                    sizeof(float), sizeof(float) * size_t(img.width)));

    FileOStream os(f, tmp);
    try {
        Imf::OutputFile out(os, header);
        out.setFrameBuffer(fb);
        out.writePixels(img.height);
    } catch (const std::exception& e) {
        throw RuntimeError("output " + quoted(finalPath) + ": OpenEXR failed: " + e.what());
    }
    if (os.error() != 0) {  // from the destructor's line-offset write
        throw RuntimeError("output " + quoted(finalPath) + ": writing " + quoted(tmp) +
                           " failed: " + errnoText(os.error()));
    }
}

// ---- PNG ----

struct PngErrorState {
    char message[256];
    int errnoAtError;  // libpng's "Write Error" does not say why; fwrite's errno does
};

void pngOnError(png_structp png, png_const_charp msg) {
    auto* state = static_cast<PngErrorState*>(png_get_error_ptr(png));
    state->errnoAtError = errno;
    std::snprintf(state->message, sizeof state->message, "%s", msg);
    png_longjmp(png, 1);
}

// We hand libpng well-formed 8-bit RGB; its warnings would tell a user nothing actionable.
void pngOnWarning(png_structp, png_const_charp) {}

// longjmp skips destructors, so this frame holds only plain C data; everything that needs a
// destructor lives in the caller.
bool writePngRgb8(std::FILE* f, int width, int height, const uint8_t* rgb, PngErrorState* state) {
    png_structp png =
        png_create_write_struct(PNG_LIBPNG_VER_STRING, state, pngOnError, pngOnWarning);
    if (png == nullptr) {
        std::snprintf(state->message, sizeof state->message, "png_create_write_struct failed");
        return false;
    }
    png_infop info = png_create_info_struct(png);
    if (info == nullptr) {
        png_destroy_write_struct(&png, nullptr);
        std::snprintf(state->message, sizeof state->message, "png_create_info_struct failed");
        return false;
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        return false;
    }
    png_init_io(png, f);
    png_set_IHDR(png, info, png_uint_32(width), png_uint_32(height), 8, PNG_COLOR_TYPE_RGB,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    // Tag the encoding so viewers do not guess.
    png_set_sRGB_gAMA_and_cHRM(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
    png_write_info(png, info);
    for (int y = 0; y < height; ++y) png_write_row(png, rgb + size_t(y) * size_t(width) * 3);
    png_write_end(png, info);
    png_destroy_write_struct(&png, &info);
    return true;
}

uint8_t toSrgb8(float linear) {
    // Clamp in linear space first: NaN and negatives to black, >= 1 (incl. inf) to white.
    if (!(linear > 0.0f)) return 0;
    if (linear >= 1.0f) return 255;
    return uint8_t(std::lround(std::min(srgbEncode(linear) * 255.0f, 255.0f)));
}

std::vector<uint8_t> compositeToSrgb8(const Image& img, const std::array<float, 3>& bg) {
    const size_t pixels = size_t(img.width) * size_t(img.height);
    std::vector<uint8_t> rgb(3 * pixels);
    for (size_t i = 0; i < pixels; ++i) {
        const float* px = &img.rgba[4 * i];
        const float uncovered = 1.0f - px[3];
        for (int c = 0; c < 3; ++c) rgb[3 * i + c] = toSrgb8(px[c] + uncovered * bg[c]);
    }
    return rgb;
}

}  // namespace

float srgbEncode(float linear) {
    return linear <= 0.0031308f ? 12.92f * linear : 1.055f * std::pow(linear, 1.0f / 2.4f) - 0.055f;
}

float srgbDecode(float encoded) {
    return encoded <= 0.04045f ? encoded / 12.92f : std::pow((encoded + 0.055f) / 1.055f, 2.4f);
}

ImageFormat imageFormatFor(const fs::path& path) {
    const std::string ext = path.extension().string();
    std::string lower = ext;
    for (char& ch : lower) ch = char(std::tolower(static_cast<unsigned char>(ch)));
    if (lower == ".exr") return ImageFormat::Exr;
    if (lower == ".png") return ImageFormat::Png;
    if (ext.empty()) {
        throw InputError("output " + quoted(path) + ": no image extension (expected .png or .exr)");
    }
    throw InputError("output " + quoted(path) + ": unknown image extension '" + ext +
                     "' (expected .png or .exr)");
}

void checkOutputWritable(const fs::path& path) {
    imageFormatFor(path);
    checkCanCreateBeside(path, "output");  // also refuses a directory, a block device or a socket there
}

void writeImage(const fs::path& path, const Image& img, const std::array<float, 3>& background) {
    const ImageFormat format = imageFormatFor(path);
    checkImageShape(path, img, format);
    if (format == ImageFormat::Exr) {
        writeViaTemp(path,
                     [&](std::FILE* f, const fs::path& tmp) { writeExrBody(f, path, tmp, img); });
        return;
    }
    // Converted before the temp file exists, so an allocation failure leaves nothing behind.
    const std::vector<uint8_t> rgb = compositeToSrgb8(img, background);
    writeViaTemp(path, [&](std::FILE* f, const fs::path&) {
        PngErrorState state{};
        if (!writePngRgb8(f, img.width, img.height, rgb.data(), &state)) {
            std::string why = state.message;
            if (std::ferror(f) && state.errnoAtError != 0) {
                why += " (" + errnoText(state.errnoAtError) + ")";
            }
            throw RuntimeError("output " + quoted(path) + ": libpng failed: " + why);
        }
    });
}

Image readExr(const fs::path& path) {
    try {
        Imf::InputFile in(path.c_str());
        const Imf::Header& header = in.header();
        for (const char* name : kExrChannels) {
            if (header.channels().findChannel(name) == nullptr) {
                throw InputError("EXR " + quoted(path) + ": no channel '" + name +
                                 "' (expected R, G, B, A and Z)");
            }
        }
        const Imath::Box2i dw = header.dataWindow();
        Image img;
        img.width = dw.max.x - dw.min.x + 1;
        img.height = dw.max.y - dw.min.y + 1;
        const size_t pixels = size_t(img.width) * size_t(img.height);
        img.rgba.resize(4 * pixels);
        img.depth.resize(pixels);

        // Slice::Make with the data window offsets the base pointer, so a window that does
        // not start at (0, 0) still lands at index 0.
        const size_t rgbaX = 4 * sizeof(float), rgbaY = rgbaX * size_t(img.width);
        Imf::FrameBuffer fb;
        for (int c = 0; c < 4; ++c) {
            fb.insert(kExrChannels[c],
                      Imf::Slice::Make(Imf::FLOAT, img.rgba.data() + c, dw, rgbaX, rgbaY));
        }
        fb.insert("Z", Imf::Slice::Make(Imf::FLOAT, img.depth.data(), dw, sizeof(float),
                                        sizeof(float) * size_t(img.width)));
        in.setFrameBuffer(fb);
        in.readPixels(dw.min.y, dw.max.y);
        return img;
    } catch (const InputError&) {
        throw;
    } catch (const Iex::BaseExc& e) {  // missing, unreadable or corrupt file
        throw InputError("EXR " + quoted(path) + ": " + e.what());
    } catch (const std::exception& e) {
        throw RuntimeError("EXR " + quoted(path) + ": " + e.what());
    }
}

std::vector<uint8_t> readPngRgb8(const fs::path& path, int& width, int& height) {
    // The simplified API does its own setjmp and converts any PNG to the layout we ask for.
    png_image image{};
    image.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&image, path.c_str())) {
        throw InputError("PNG " + quoted(path) + ": " + image.message);
    }
    image.format = PNG_FORMAT_RGB;
    std::vector<uint8_t> rgb;
    try {
        rgb.resize(PNG_IMAGE_SIZE(image));
    } catch (...) {
        png_image_free(&image);
        throw;
    }
    if (!png_image_finish_read(&image, nullptr, rgb.data(), 0, nullptr)) {
        png_image_free(&image);  // finish_read frees on success; harmless if already freed
        throw InputError("PNG " + quoted(path) + ": " + image.message);
    }
    width = int(image.width);
    height = int(image.height);
    return rgb;
}

}  // namespace fracvol
