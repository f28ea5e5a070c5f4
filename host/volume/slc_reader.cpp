// VolVis SLC (.slc), as VolVis writes it and VTK's vtkSLCReader reads it:
//
//   11111                          magic
//   X Y Z BITS                     dims and bits per voxel (8)
//   SX SY SZ                       spacing (floats)
//   UNIT SOURCE MODIFIED COMPRESS  unit type, data source, data modification; COMPRESS 0 none, 1 RLE
//   W H X<icon>                    an RGB icon: right after the 'X', three planes of W*H bytes
//   per slice, z = 0 .. Z-1:
//     COMPRESS 0: X*Y bytes
//     COMPRESS 1: N X<N bytes>     ASCII size, 'X', then N bytes of RLE data
//
// RLE: a byte c, n = c & 0x7f; n = 0 ends the slice; c & 0x80: n literal bytes follow, else one
// byte follows, repeated n times. Whitespace separates the ASCII fields (VTK reads them with
// fscanf); the binary parts follow their 'X' at once.
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "host/common/error.h"
#include "host/volume/file_bytes.h"
#include "host/volume/readers.h"

namespace fracvol::volume {
namespace {

// An RLE slice record takes at most twice the voxels it holds (literal runs of one byte cost two)
// plus its ASCII size and end code; a file larger than that is not an SLC of its dims, and is
// refused before it is read into memory.
constexpr std::uint64_t kSliceRecordSlack = 32;
constexpr std::uint64_t kHeaderSlack = 4096;

class Cursor {
public:
    Cursor(const std::filesystem::path& path, const std::vector<std::uint8_t>& bytes) : path_(path), bytes_(bytes) {}

    std::size_t at() const { return at_; }
    std::size_t left() const { return bytes_.size() - at_; }
    const std::uint8_t* here() const { return bytes_.data() + at_; }
    void skip(std::size_t n) { at_ += n; }

    // The next whitespace-separated token (empty at the end of the file).
    std::string_view token() {
        while (at_ < bytes_.size() && isSpace(bytes_[at_])) ++at_;
        const std::size_t start = at_;
        while (at_ < bytes_.size() && !isSpace(bytes_[at_]) && bytes_[at_] != 'X') ++at_;
        if (at_ == start && at_ < bytes_.size()) ++at_;  // the 'X' before binary data is a token of its own
        return {reinterpret_cast<const char*>(bytes_.data() + start), at_ - start};
    }

    std::int64_t integer(const char* what) {
        const std::string_view t = token();
        std::int64_t v = 0;
        const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
        if (t.empty() || ec != std::errc() || end != t.data() + t.size())
            throw fail(std::string(what) + ": an integer expected, found " + shown(t));
        return v;
    }

    double real(const char* what) {
        const std::string_view t = token();
        double v = 0;
        const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
        if (t.empty() || ec != std::errc() || end != t.data() + t.size() || !std::isfinite(v))
            throw fail(std::string(what) + ": a number expected, found " + shown(t));
        return v;
    }

    void expectX(const char* what) {
        const std::string_view t = token();
        if (t != "X") throw fail(std::string(what) + ": 'X' expected before the binary data, found " + shown(t));
    }

    InputError fail(const std::string& what) const {
        return InputError(path_.string() + ": " + what + " (byte " + std::to_string(at_) + ")");
    }

private:
    static bool isSpace(std::uint8_t c) {
        return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
    }
    static std::string shown(std::string_view t) {
        if (t.empty()) return "the end of the file (truncated)";
        std::string s;
        for (char c : t.substr(0, 24)) s += (c >= 0x20 && c < 0x7f) ? c : '?';
        return "\"" + s + (t.size() > 24 ? "...\"" : "\"");
    }

    const std::filesystem::path& path_;
    const std::vector<std::uint8_t>& bytes_;
    std::size_t at_ = 0;
};

// Decodes one slice's RLE record into exactly `plane` bytes at `out`.
void decodeRle(const Cursor& c, std::int64_t z, const std::uint8_t* in, std::size_t size, std::uint8_t* out,
               std::size_t plane) {
    std::size_t i = 0;
    std::size_t done = 0;
    const std::string slice = "slice " + std::to_string(z) + ": ";
    while (i < size) {
        const std::uint8_t code = in[i++];
        const std::size_t n = code & 0x7f;
        if (n == 0) break;  // the end of the slice; bytes after it are padding
        if (n > plane - done)
            throw c.fail(slice + "the RLE data runs past the slice: a run of " + std::to_string(n) + " after " +
                         std::to_string(done) + " of its " + std::to_string(plane) + " voxels");
        if (code & 0x80) {
            if (n > size - i)
                throw c.fail(slice + "a literal run of " + std::to_string(n) + " bytes runs past the slice's " +
                             std::to_string(size) + " bytes of RLE data");
            std::memcpy(out + done, in + i, n);
            i += n;
        } else {
            if (i >= size) throw c.fail(slice + "a repeated run has no value: the slice's RLE data ends");
            std::memset(out + done, in[i++], n);
        }
        done += n;
    }
    if (done != plane)
        throw c.fail(slice + "the RLE data holds " + std::to_string(done) + " voxels, the slice has " +
                     std::to_string(plane));
}

}  // namespace

Volume readSlc(const std::filesystem::path& path, const ReadLimits& limits) {
    const std::uint64_t size = fileSize(path);
    // the ASCII header is small; read it first to learn how large the file may be
    std::vector<std::uint8_t> bytes(static_cast<std::size_t>(std::min<std::uint64_t>(size, kHeaderSlack)));
    if (!bytes.empty()) readFileRange(path, 0, bytes.data(), bytes.size());
    Cursor head(path, bytes);
    if (head.integer("the magic number") != 11111)
        throw head.fail("not a VolVis SLC file: the magic number 11111 expected");

    VolumeHeader h;
    h.type = VoxelType::UInt8;
    h.files = {path};
    for (std::int64_t& n : h.dims) n = head.integer("dims");
    const std::int64_t bits = head.integer("bits per voxel");
    if (bits != 8) throw head.fail(std::to_string(bits) + " bits per voxel: only 8 are read (as VTK does)");
    for (double& s : h.spacing) {
        s = head.real("spacing");
        if (!(s > 0)) throw head.fail("spacing " + std::to_string(s) + ": must be positive");
    }
    head.integer("unit type");
    head.integer("data source");
    head.integer("data modification");
    const std::int64_t compression = head.integer("compression");
    if (compression != 0 && compression != 1)
        throw head.fail("compression " + std::to_string(compression) + ": 0 (none) or 1 (RLE) expected");
    h.format = compression ? "VolVis SLC (RLE)" : "VolVis SLC (uncompressed)";
    const std::uint64_t voxel_bytes = checkVolumeSize(h, path, limits);

    const std::int64_t icon_w = head.integer("icon width");
    const std::int64_t icon_h = head.integer("icon height");
    head.expectX("icon");
    constexpr std::int64_t kMaxIconSide = 1 << 15;  // an icon, not an image; keeps 3*w*h in range
    if (icon_w < 0 || icon_h < 0 || icon_w > kMaxIconSide || icon_h > kMaxIconSide)
        throw head.fail("icon " + std::to_string(icon_w) + " x " + std::to_string(icon_h) + ": not an icon size");
    const std::uint64_t icon_bytes = 3 * std::uint64_t(icon_w) * std::uint64_t(icon_h);
    const std::uint64_t data_start = head.at() + icon_bytes;

    const std::uint64_t plane = std::uint64_t(h.dims[0]) * std::uint64_t(h.dims[1]);
    const std::uint64_t slices = std::uint64_t(h.dims[2]);
    // voxel_bytes <= the read limit, so these sums stay far from overflow
    const std::uint64_t most = data_start + (compression ? 2 * voxel_bytes + slices * kSliceRecordSlack : voxel_bytes);
    if (size > most)
        throw InputError(path.string() + ": " + std::to_string(size) + " bytes, more than an SLC of " +
                         std::to_string(h.dims[0]) + " x " + std::to_string(h.dims[1]) + " x " +
                         std::to_string(h.dims[2]) + " voxels can take (" + std::to_string(most) + ")");
    const std::uint64_t least = data_start + (compression ? 3 * slices : voxel_bytes);  // "0 X" a slice at least
    if (size < least)
        throw InputError(path.string() + ": truncated: " + std::to_string(size) + " bytes, its header, icon and " +
                         std::to_string(slices) + " slices need at least " + std::to_string(least));
    bytes.resize(static_cast<std::size_t>(size));
    if (size > kHeaderSlack) readFileRange(path, kHeaderSlack, bytes.data() + kHeaderSlack, size - kHeaderSlack);

    Cursor c(path, bytes);
    c.skip(static_cast<std::size_t>(data_start));
    Volume v = allocateVolume(std::move(h), path, limits);
    for (std::uint64_t z = 0; z < slices; ++z) {
        std::uint8_t* out = v.voxels.data() + z * plane;
        if (compression == 0) {
            if (c.left() < plane)
                throw c.fail("truncated: slice " + std::to_string(z) + " needs " + std::to_string(plane) +
                             " bytes, the file has " + std::to_string(c.left()) + " left");
            std::memcpy(out, c.here(), plane);
            c.skip(plane);
            continue;
        }
        const std::string what = "slice " + std::to_string(z) + "'s RLE size";
        const std::int64_t n = c.integer(what.c_str());
        c.expectX(what.c_str());
        if (n < 0 || std::uint64_t(n) > c.left())
            throw c.fail(std::string(n < 0 ? "" : "truncated: ") + "slice " + std::to_string(z) + " has " +
                         std::to_string(n) + " bytes of RLE data, the file has " + std::to_string(c.left()) + " left");
        decodeRle(c, std::int64_t(z), c.here(), std::size_t(n), out, plane);
        c.skip(std::size_t(n));
    }
    return v;
}

}  // namespace fracvol::volume
