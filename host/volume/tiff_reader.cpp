// Multi-page TIFF stacks through libtiff: every page (directory) is one z slice. libtiff decodes
// the compression, strips or tiles, and swaps big-endian samples to host order.
//
// Pages: one sample per pixel (grey; a palette page's indices are read as they are: ImageJ stores
// its display LUT there), 8/16/32-bit integers or 32/64-bit floats, all of one size and type.
// Reduced-resolution pages (thumbnails, SubfileType bit 0) are skipped.
//
// Spacing is read from ImageJ's calibration only: x, y = 1/XResolution, 1/YResolution in the
// description's `unit=` (or the ResolutionUnit), z = `spacing=` (ImageJ's default 1 when absent).
// Other TIFFs carry at most a print resolution (dpi), no voxel size: spacing 1, not known.
// ImageJ stacks over 4 GiB have one directory and `images=N` contiguous images; those are read
// from the first strip's offset on.
//
// libtiff's messages go to handlers set per TIFF (TIFFOpenExt's options), so nothing global
// changes: errors become the InputError's text, warnings (ImageJ's private tags) are dropped.
#include <tiffio.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "host/common/error.h"
#include "host/common/host_memory.h"
#include "host/volume/file_bytes.h"
#include "host/volume/readers.h"

namespace fracvol::volume {
namespace {

// libtiff's error messages for one file, joined.
struct Messages {
    std::string text;
};

int onError(TIFF*, void* user, const char* module, const char* fmt, va_list ap) {
    auto& m = static_cast<Messages*>(user)->text;
    char line[512];
    std::vsnprintf(line, sizeof line, fmt, ap);
    if (m.size() < 2048) m += (m.empty() ? "" : "; ") + std::string(module ? module : "") + (module ? ": " : "") + line;
    return 1;  // handled: libtiff's process-wide handler (stderr) is not called
}

int onWarning(TIFF*, void*, const char*, const char*, va_list) {
    return 1;  // unknown tags and the like: the reader's caller cannot act on them
}

struct OptionsFree {
    void operator()(TIFFOpenOptions* o) const { TIFFOpenOptionsFree(o); }
};
struct TiffClose {
    void operator()(TIFF* t) const { TIFFClose(t); }
};

struct Page {
    tdir_t dir = 0;  // directory index; "page dir+1" in messages
    std::uint32_t width = 0, height = 0;
    std::uint16_t bits = 0, format = 0, compression = 0, photometric = 0;
    bool tiled = false;
};

std::string pageName(tdir_t dir) { return "page " + std::to_string(dir + 1); }

class Reader {
public:
    Reader(const std::filesystem::path& path, const ReadLimits& limits) : path_(path), limits_(limits) {}

    Volume read();

private:
    InputError fail(const std::string& what) const {
        std::string s = path_.string() + ": " + what;
        if (!messages_.text.empty()) s += " (libtiff: " + messages_.text + ")";
        return InputError(s);
    }
    std::uint64_t limitBytes() const { return voxelByteLimit(limits_); }

    void open();
    void expectLike(const Page& a, const Page& b) const;
    void readCalibration();
    Page inspect(tdir_t dir) const;
    bool reduced() const;
    void parseImageJ();
    VoxelType typeOf(const Page& p) const;
    void readPage(const Page& p, std::uint8_t* out, std::uint64_t page_bytes, std::size_t voxel) const;
    void readStrips(const Page& p, std::uint8_t* out, std::uint64_t row_bytes) const;
    void readTiles(const Page& p, std::uint8_t* out, std::size_t voxel) const;
    void readContiguous(const Page& p, std::uint8_t* out, std::uint64_t bytes, std::size_t voxel) const;

    const std::filesystem::path& path_;
    const ReadLimits& limits_;
    Messages messages_;  // outlives tif_, which writes to it
    std::unique_ptr<TIFF, TiffClose> tif_;

    // ImageJ's description of the first page
    bool imagej_ = false;
    std::optional<std::int64_t> images_, slices_, channels_, frames_;
    std::optional<double> z_spacing_;
    std::string unit_;
    // the first page's calibration
    Vec3 spacing_{1, 1, 1};
    bool spacing_known_ = false;
};

void Reader::open() {
    const std::uint64_t size = fileSize(path_);  // our messages for a missing file or a directory
    if (size == 0) throw InputError(path_.string() + ": not a TIFF file: the file is empty");
    std::unique_ptr<TIFFOpenOptions, OptionsFree> options(TIFFOpenOptionsAlloc());
    if (!options) throw RuntimeError(path_.string() + ": libtiff: out of memory");
    TIFFOpenOptionsSetErrorHandlerExtR(options.get(), onError, &messages_);
    TIFFOpenOptionsSetWarningHandlerExtR(options.get(), onWarning, nullptr);
    // no allocation for a damaged tag or strip larger than the volume we may allocate (or than
    // 64 MiB, for the directories of small volumes)
    const std::uint64_t most = std::max<std::uint64_t>(limitBytes(), std::uint64_t(64) << 20);
    TIFFOpenOptionsSetMaxSingleMemAlloc(options.get(), static_cast<tmsize_t>(std::min<std::uint64_t>(most, INT64_MAX)));
    // "m": read(), not mmap(): a file cut while mapped would kill us with SIGBUS
    tif_.reset(TIFFOpenExt(path_.c_str(), "rm", options.get()));
    if (!tif_) throw fail("not a TIFF file, or one libtiff cannot open");
}

Page Reader::inspect(tdir_t dir) const {
    TIFF* t = tif_.get();
    Page p;
    p.dir = dir;
    const std::string page = pageName(dir) + ": ";
    if (!TIFFGetField(t, TIFFTAG_IMAGEWIDTH, &p.width) || !TIFFGetField(t, TIFFTAG_IMAGELENGTH, &p.height))
        throw fail(page + "no ImageWidth or ImageLength");
    if (p.width == 0 || p.height == 0)
        throw fail(page + std::to_string(p.width) + " x " + std::to_string(p.height) + " pixels: an empty page");
    std::uint16_t spp = 1;
    std::uint32_t depth = 1;
    TIFFGetFieldDefaulted(t, TIFFTAG_SAMPLESPERPIXEL, &spp);
    TIFFGetFieldDefaulted(t, TIFFTAG_BITSPERSAMPLE, &p.bits);
    TIFFGetFieldDefaulted(t, TIFFTAG_SAMPLEFORMAT, &p.format);
    TIFFGetFieldDefaulted(t, TIFFTAG_COMPRESSION, &p.compression);
    TIFFGetFieldDefaulted(t, TIFFTAG_IMAGEDEPTH, &depth);
    if (!TIFFGetField(t, TIFFTAG_PHOTOMETRIC, &p.photometric)) p.photometric = PHOTOMETRIC_MINISBLACK;
    p.tiled = TIFFIsTiled(t) != 0;
    if (spp != 1)
        throw fail(page + std::to_string(spp) + " samples per pixel (" +
                   (p.photometric == PHOTOMETRIC_RGB ? "RGB" : "colour or extra samples") +
                   "): a volume needs 1 (greyscale)");
    if (p.photometric != PHOTOMETRIC_MINISBLACK && p.photometric != PHOTOMETRIC_MINISWHITE &&
        p.photometric != PHOTOMETRIC_PALETTE)
        throw fail(page + "photometric interpretation " + std::to_string(p.photometric) +
                   ": greyscale (0, 1) or palette (3) expected");
    if (depth != 1) throw fail(page + "ImageDepth " + std::to_string(depth) + ": 3-D tiles are not read");
    if (!TIFFIsCODECConfigured(p.compression))
        throw fail(page + "compression " + std::to_string(p.compression) + " is not built into libtiff");
    (void)typeOf(p);  // refuses unsupported sample types with the page's name
    return p;
}

void Reader::expectLike(const Page& a, const Page& b) const {
    if (b.width != a.width || b.height != a.height)
        throw fail(pageName(b.dir) + ": " + std::to_string(b.width) + " x " + std::to_string(b.height) + " pixels, " +
                   pageName(a.dir) + " has " + std::to_string(a.width) + " x " + std::to_string(a.height) +
                   " (every page is a slice of one size)");
    if (typeOf(b) != typeOf(a))
        throw fail(pageName(b.dir) + ": " + std::string(voxelTypeName(typeOf(b))) + " samples, " + pageName(a.dir) +
                   " has " + std::string(voxelTypeName(typeOf(a))) + " (every page is a slice of one type)");
}

bool Reader::reduced() const {
    std::uint32_t subfile = 0;
    return TIFFGetField(tif_.get(), TIFFTAG_SUBFILETYPE, &subfile) && (subfile & FILETYPE_REDUCEDIMAGE);
}

VoxelType Reader::typeOf(const Page& p) const {
    const std::string page = pageName(p.dir) + ": ";
    switch (p.format) {
        case SAMPLEFORMAT_UINT:
        case SAMPLEFORMAT_VOID:
            if (p.bits == 8) return VoxelType::UInt8;
            if (p.bits == 16) return VoxelType::UInt16;
            if (p.bits == 32) return VoxelType::UInt32;
            break;
        case SAMPLEFORMAT_INT:
            if (p.bits == 8) return VoxelType::Int8;
            if (p.bits == 16) return VoxelType::Int16;
            if (p.bits == 32) return VoxelType::Int32;
            break;
        case SAMPLEFORMAT_IEEEFP:
            if (p.bits == 32) return VoxelType::Float32;
            if (p.bits == 64) return VoxelType::Float64;
            throw fail(page + std::to_string(p.bits) + "-bit floats: 32 or 64 bits are read");
        default:
            throw fail(page + "SampleFormat " + std::to_string(p.format) +
                       ": unsigned (1), signed (2) or float (3) samples are read");
    }
    throw fail(page + std::to_string(p.bits) + " bits per sample: 8, 16 or 32 are read");
}

// `key=value` lines; ImageJ escapes non-ASCII as \uXXXX (µ in "\u00B5m").
void Reader::parseImageJ() {
    char* text = nullptr;
    if (!TIFFGetField(tif_.get(), TIFFTAG_IMAGEDESCRIPTION, &text) || !text) return;
    std::string_view d(text);
    if (!d.starts_with("ImageJ=")) return;
    imagej_ = true;
    auto integer = [&](std::string_view key, std::string_view v) {
        std::int64_t n = 0;
        const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), n);
        if (ec != std::errc() || end != v.data() + v.size() || n < 1)
            throw fail("the ImageJ description's " + std::string(key) + "=" + std::string(v) + " is not a count");
        return n;
    };
    while (!d.empty()) {
        const std::size_t nl = d.find('\n');
        std::string_view line = d.substr(0, nl);
        d = nl == std::string_view::npos ? std::string_view() : d.substr(nl + 1);
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        const std::size_t eq = line.find('=');
        if (eq == std::string_view::npos) continue;
        const std::string_view key = line.substr(0, eq), v = line.substr(eq + 1);
        if (key == "images")
            images_ = integer(key, v);
        else if (key == "slices")
            slices_ = integer(key, v);
        else if (key == "channels")
            channels_ = integer(key, v);
        else if (key == "frames")
            frames_ = integer(key, v);
        else if (key == "spacing") {
            double s = 0;
            const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), s);
            if (ec != std::errc() || end != v.data() + v.size() || !std::isfinite(s) || s <= 0)
                throw fail("the ImageJ description's spacing=" + std::string(v) + " is not a positive number");
            z_spacing_ = s;
        } else if (key == "unit") {
            unit_.clear();
            for (std::size_t i = 0; i < v.size(); ++i) {
                if (v.substr(i).starts_with("\\u00B5") || v.substr(i).starts_with("\\u00b5")) {
                    unit_ += "\xC2\xB5";
                    i += 5;
                } else {
                    unit_ += v[i];
                }
            }
            if (unit_ == "micron" || unit_ == "um") unit_ = "\xC2\xB5m";
        }
    }
}

// ImageJ's calibration, on the first page: pixel size 1/resolution in its unit (the description's
// `unit=`, else the ResolutionUnit), slice distance `spacing=`; uncalibrated: unit "pixel" or none.
void Reader::readCalibration() {
    if (!imagej_) return;  // other writers' resolution is a print resolution, not a voxel size
    TIFF* t = tif_.get();
    std::uint16_t resolution_unit = RESUNIT_NONE;
    float res = 0;
    // the tag as written: its default (inch) is no calibration
    if (unit_.empty() && TIFFGetField(t, TIFFTAG_XRESOLUTION, &res) &&
        TIFFGetField(t, TIFFTAG_RESOLUTIONUNIT, &resolution_unit))
        unit_ = resolution_unit == RESUNIT_INCH ? "inch" : resolution_unit == RESUNIT_CENTIMETER ? "cm" : "";
    if (unit_.empty() || unit_ == "pixel" || unit_ == "pixels") return;
    auto pixel = [&](ttag_t tag, const char* name) {
        float res = 0;
        if (!TIFFGetField(t, tag, &res)) return 1.0;  // ImageJ's default pixel size
        if (!std::isfinite(res) || res <= 0)
            throw fail(std::string(name) + " " + std::to_string(res) + ": not a positive resolution");
        return 1.0 / double(res);
    };
    spacing_ = {pixel(TIFFTAG_XRESOLUTION, "XResolution"), pixel(TIFFTAG_YRESOLUTION, "YResolution"),
                z_spacing_.value_or(1.0)};
    spacing_known_ = true;
}

void Reader::readStrips(const Page& p, std::uint8_t* out, std::uint64_t row_bytes) const {
    TIFF* t = tif_.get();
    std::uint32_t rows_per_strip = p.height;
    TIFFGetFieldDefaulted(t, TIFFTAG_ROWSPERSTRIP, &rows_per_strip);
    rows_per_strip = std::clamp<std::uint32_t>(rows_per_strip, 1, p.height);
    const std::uint32_t strips = TIFFNumberOfStrips(t);
    for (std::uint32_t row = 0, s = 0; row < p.height; row += rows_per_strip, ++s) {
        const std::uint64_t rows = std::min<std::uint64_t>(rows_per_strip, p.height - row);
        const std::uint64_t want = rows * row_bytes;
        if (s >= strips)
            throw fail(pageName(p.dir) + ": " + std::to_string(strips) + " strips of " +
                       std::to_string(rows_per_strip) + " rows do not cover its " + std::to_string(p.height) + " rows");
        // decoded straight into the volume: `want` bytes, at most
        const tmsize_t got = TIFFReadEncodedStrip(t, s, out + row * row_bytes, static_cast<tmsize_t>(want));
        if (got < 0 || std::uint64_t(got) < want)
            throw fail(pageName(p.dir) + ": strip " + std::to_string(s) + " (rows " + std::to_string(row) + "+" +
                       std::to_string(rows) + ") cannot be read" +
                       (got >= 0 ? ": it holds fewer bytes than its rows" : ""));
    }
}

void Reader::readTiles(const Page& p, std::uint8_t* out, std::size_t voxel) const {
    TIFF* t = tif_.get();
    std::uint32_t tw = 0, th = 0;
    if (!TIFFGetField(t, TIFFTAG_TILEWIDTH, &tw) || !TIFFGetField(t, TIFFTAG_TILELENGTH, &th) || tw == 0 || th == 0)
        throw fail(pageName(p.dir) + ": tiled, with no tile size");
    const std::uint64_t tile_bytes = TIFFTileSize64(t);
    if (tile_bytes != std::uint64_t(tw) * th * voxel || tile_bytes > limitBytes())
        throw fail(pageName(p.dir) + ": tiles of " + std::to_string(tw) + " x " + std::to_string(th) +
                   " pixels cannot be read (" + std::to_string(tile_bytes) + " bytes each)");
    std::vector<std::uint8_t> tile(static_cast<std::size_t>(tile_bytes));
    for (std::uint32_t y = 0; y < p.height; y += th) {
        for (std::uint32_t x = 0; x < p.width; x += tw) {
            const tmsize_t got = TIFFReadTile(t, tile.data(), x, y, 0, 0);
            if (got < 0 || std::uint64_t(got) < tile_bytes)
                throw fail(pageName(p.dir) + ": the tile at " + std::to_string(x) + ", " + std::to_string(y) +
                           " cannot be read");
            const std::uint64_t cols = std::min<std::uint64_t>(tw, p.width - x);
            const std::uint64_t rows = std::min<std::uint64_t>(th, p.height - y);
            for (std::uint64_t r = 0; r < rows; ++r)
                std::memcpy(out + ((y + r) * p.width + x) * voxel, tile.data() + r * tw * voxel, cols * voxel);
        }
    }
}

void Reader::readPage(const Page& p, std::uint8_t* out, std::uint64_t page_bytes, std::size_t voxel) const {
    if (std::uint64_t(TIFFScanlineSize64(tif_.get())) != std::uint64_t(p.width) * voxel)
        throw fail(pageName(p.dir) + ": its rows are not " + std::to_string(p.width) + " samples of " +
                   std::to_string(voxel) + " bytes");
    if (p.tiled)
        readTiles(p, out, voxel);
    else
        readStrips(p, out, page_bytes / p.height);
}

// ImageJ's layout for stacks over 4 GiB: one directory, the images one after another from the
// first strip's offset, uncompressed, in the file's byte order.
void Reader::readContiguous(const Page& p, std::uint8_t* out, std::uint64_t bytes, std::size_t voxel) const {
    TIFF* t = tif_.get();
    const std::string what = "ImageJ's contiguous layout (" + std::to_string(*images_) + " images in one page)";
    if (p.compression != COMPRESSION_NONE || p.tiled) throw fail(what + ": the page is compressed or tiled");
    const std::uint64_t* offsets = nullptr;
    const std::uint64_t* counts = nullptr;
    if (!TIFFGetField(t, TIFFTAG_STRIPOFFSETS, &offsets) || !TIFFGetField(t, TIFFTAG_STRIPBYTECOUNTS, &counts) ||
        !offsets || !counts || TIFFNumberOfStrips(t) == 0)
        throw fail(what + ": the page has no strips");
    const std::uint32_t strips = TIFFNumberOfStrips(t);
    for (std::uint32_t s = 0; s + 1 < strips; ++s)
        if (offsets[s + 1] != offsets[s] + counts[s]) throw fail(what + ": the first page's strips are not contiguous");
    readFileRange(path_, offsets[0], out, bytes);
    if (TIFFIsByteSwapped(t)) swapBytes(out, static_cast<std::size_t>(bytes / voxel), voxel);
}

Volume Reader::read() {
    open();
    TIFF* t = tif_.get();
    parseImageJ();
    readCalibration();
    if (channels_.value_or(1) > 1)
        throw fail("an ImageJ hyperstack of " + std::to_string(*channels_) + " channels: one channel is read");
    if (frames_.value_or(1) > 1)
        throw fail("an ImageJ hyperstack of " + std::to_string(*frames_) + " time points: one volume is read");

    // Pass 1: every page's geometry, checked before anything is allocated.
    std::vector<Page> pages;
    bool skipped = false;
    for (tdir_t dir = 0;; ++dir) {
        if (reduced()) {
            skipped = true;
        } else {
            const Page p = inspect(dir);
            if (!pages.empty()) expectLike(pages.front(), p);
            pages.push_back(p);
        }
        if (TIFFLastDirectory(t)) break;
        if (!TIFFReadDirectory(t))
            throw fail(pageName(dir + 1) + "'s directory cannot be read (a damaged or truncated file)");
    }
    if (pages.empty()) throw fail("no full-resolution page");
    const Page& first = pages.front();

    const bool contiguous = pages.size() == 1 && imagej_ && images_.value_or(1) > 1;
    if (imagej_ && images_ && !contiguous && std::uint64_t(*images_) != pages.size())
        throw fail("the ImageJ description says " + std::to_string(*images_) + " images, the file has " +
                   std::to_string(pages.size()) + " pages");

    VolumeHeader h;
    h.type = typeOf(first);
    h.dims = {first.width, first.height, contiguous ? *images_ : std::int64_t(pages.size())};
    h.files = {path_};
    const std::size_t voxel = voxelBytes(h.type);
    const std::uint64_t page_bytes = std::uint64_t(first.width) * first.height * voxel;
    const std::uint64_t bytes = checkVolumeSize(h, path_, limits_);
    // uncompressed pages cannot hold more than the file: a cut file is refused before allocating
    std::uint64_t uncompressed = contiguous ? bytes : 0;
    for (const Page& p : pages)
        if (!contiguous && p.compression == COMPRESSION_NONE) uncompressed += page_bytes;
    const std::uint64_t file_bytes = fileSize(path_);
    if (uncompressed > file_bytes)
        throw fail("truncated: " + std::to_string(uncompressed / page_bytes) + " uncompressed pages of " +
                   std::to_string(page_bytes) + " bytes, the file has only " + std::to_string(file_bytes));

    h.spacing = spacing_;
    h.spacing_known = spacing_known_;

    std::string format = "TIFF stack (" + std::to_string(h.dims[2]) +
                         (contiguous       ? " images in 1 page"
                          : h.dims[2] == 1 ? " page"
                                           : " pages") +
                         ", " + std::string(voxelTypeName(h.type)) + ", " + (TIFFIsBigEndian(t) ? "big" : "little") +
                         "-endian";
    if (first.compression != COMPRESSION_NONE) {
        const TIFFCodec* codec = TIFFFindCODEC(first.compression);
        format += std::string(", ") + (codec ? codec->name : "compressed");
    }
    if (first.tiled) format += ", tiled";
    if (first.photometric == PHOTOMETRIC_PALETTE) format += ", palette indices";
    if (first.photometric == PHOTOMETRIC_MINISWHITE) format += ", min-is-white (values as stored)";
    if (skipped) format += ", thumbnails skipped";
    if (imagej_) format += contiguous ? ", ImageJ contiguous" : ", ImageJ";
    if (h.spacing_known) format += ", spacing in " + unit_;
    h.format = format + ")";

    // Pass 2: the voxels, page by page in directory order.
    Volume v = allocateVolume(std::move(h), path_, limits_);
    if (contiguous) {
        if (!TIFFSetDirectory(t, first.dir)) throw fail(pageName(first.dir) + " cannot be read again");
        readContiguous(first, v.voxels.data(), bytes, voxel);
        return v;
    }
    if (!TIFFSetDirectory(t, 0)) throw fail(pageName(0) + " cannot be read again");
    tdir_t dir = 0;
    for (std::size_t z = 0; z < pages.size(); ++z) {
        for (; dir < pages[z].dir; ++dir)
            if (!TIFFReadDirectory(t)) throw fail(pageName(dir + 1) + " cannot be read again");
        readPage(pages[z], v.voxels.data() + z * page_bytes, page_bytes, voxel);
    }
    return v;
}

}  // namespace

Volume readTiffStack(const std::filesystem::path& path, const ReadLimits& limits) {
    return Reader(path, limits).read();
}

}  // namespace fracvol::volume
