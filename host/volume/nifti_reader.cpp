// NIfTI-1 (.nii, .nii.gz). ITK's NiftiImageIO gives the geometry (its qform/sform choice, in
// LPS); the 348-byte header is checked here first (niftilib prints to stderr and then fails
// vaguely, and VNL abort()s on a non-finite transform), and the voxels are read here in their
// stored type: ITK's own Read goes through a second whole-image buffer (twice the memory, a copy,
// measured 35x slower) and turns scaled integers into float32, where we keep scl_slope/scl_inter
// in the header. niftilib reads a short file without a word; we say "truncated".
#include <zlib.h>

#include "host/volume/itk_headers.h"  // ITK, readable by clang too (the fuzz build)

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include "host/common/error.h"
#include "host/volume/file_bytes.h"
#include "host/volume/itk_support.h"
#include "host/volume/readers.h"

namespace fracvol::volume {
namespace {

namespace fs = std::filesystem;
using namespace itk_support;

struct NiftiPeek {
    bool gzip = false;
    bool big_endian = false;
    VoxelType type = VoxelType::UInt8;
    std::array<std::int16_t, 8> dim{};
    std::int16_t datatype = 0;
    double vox_offset = 0, slope = 0, inter = 0;
};

template <typename T>
T field(const std::uint8_t* h, std::size_t at, bool swap) {
    std::array<std::uint8_t, sizeof(T)> b;
    std::memcpy(b.data(), h + at, sizeof(T));
    if (swap) std::reverse(b.begin(), b.end());
    return std::bit_cast<T>(b);
}

// The voxel type of a NIfTI datatype fracvol reads; nullopt with `what` naming the others.
std::optional<VoxelType> niftiType(int datatype, std::string& what) {
    switch (datatype) {
        case 2: return VoxelType::UInt8;
        case 256: return VoxelType::Int8;
        case 4: return VoxelType::Int16;
        case 512: return VoxelType::UInt16;
        case 8: return VoxelType::Int32;
        case 768: return VoxelType::UInt32;
        case 16: return VoxelType::Float32;
        case 64: return VoxelType::Float64;
        case 32: case 1792: case 2048: what = "complex"; break;
        case 128: case 2304: what = "RGB(A)"; break;
        case 1024: case 1280: what = "64-bit integer"; break;
        case 1536: what = "float128"; break;
        default: what = "unknown (not a NIfTI-1 datatype)"; break;
    }
    return std::nullopt;
}

// The header fields we check ourselves (ITK's niftilib prints to stderr and then fails vaguely).
NiftiPeek peekNifti(const fs::path& path) {
    NiftiPeek p;
    std::array<std::uint8_t, 348> h{};
    std::array<std::uint8_t, 2> magic{};
    const std::uint64_t size = fileSize(path);
    readFileRange(path, 0, magic.data(), std::min<std::uint64_t>(2, size));
    // niftilib goes by the name: .gz through zlib (which passes plain bytes through), else raw
    const bool gzip_bytes = magic[0] == 0x1f && magic[1] == 0x8b;
    p.gzip = path.extension() == ".gz" && gzip_bytes;
    if (gzip_bytes && !p.gzip)
        throw InputError(path.string() + ": gzip-compressed, but not named .nii.gz (niftilib would read it as raw bytes)");
    if (!p.gzip && size < h.size())
        throw InputError(path.string() + ": not a NIfTI-1 file: " + std::to_string(size) + " bytes, fewer than its 348-byte header");
    if (p.gzip) inflateFileRange(path, 0, h.data(), h.size());
    else readFileRange(path, 0, h.data(), h.size());
    const auto size_le = field<std::int32_t>(h.data(), 0, !hostIsLittleEndian());
    const auto size_be = field<std::int32_t>(h.data(), 0, hostIsLittleEndian());
    if (size_le == 540 || size_be == 540)
        throw InputError(path.string() + ": a NIfTI-2 file (540-byte header); ITK 5.2 reads NIfTI-1 only");
    if (size_le != 348 && size_be != 348)
        throw InputError(path.string() + ": not a NIfTI-1 file (its first 4 bytes give a header size of " +
                         std::to_string(size_le) + ", not 348)");
    p.big_endian = size_be == 348;
    const bool swap = p.big_endian == hostIsLittleEndian();
    for (int i = 0; i < 8; ++i) p.dim[i] = field<std::int16_t>(h.data(), 40 + 2 * i, swap);
    p.datatype = field<std::int16_t>(h.data(), 70, swap);
    p.vox_offset = field<float>(h.data(), 108, swap);
    p.slope = field<float>(h.data(), 112, swap);
    p.inter = field<float>(h.data(), 116, swap);
    if (!std::isfinite(p.slope)) p.slope = 0;  // as niftilib does: no scaling
    if (!std::isfinite(p.inter)) p.inter = 0;
    if (std::memcmp(h.data() + 344, "n+1", 4) != 0)
        throw InputError(path.string() + (std::memcmp(h.data() + 344, "ni1", 4) == 0
                                              ? ": the header of a .hdr/.img pair (magic 'ni1'), not a single-file .nii"
                                              : ": no NIfTI magic 'n+1' (an Analyze 7.5 file?)"));
    if (p.dim[0] < 1 || p.dim[0] > 7)
        throw InputError(path.string() + ": dim[0] is " + std::to_string(p.dim[0]) + ", not a dimension count 1..7");
    std::string dims;
    for (int i = 1; i <= p.dim[0]; ++i) dims += (i > 1 ? " x " : "") + std::to_string(p.dim[i]);
    for (int i = 1; i <= p.dim[0]; ++i) {
        if (p.dim[i] < 1) throw InputError(path.string() + ": dims " + dims + ": every size must be at least 1");
        if (i > 3 && p.dim[i] != 1)
            throw InputError(path.string() + ": a " + std::to_string(p.dim[0]) + "-D image (" + dims +
                             "); fracvol reads 3-D volumes: every size after the third must be 1");
    }
    std::string what;
    const auto type = niftiType(p.datatype, what);
    if (!type)
        throw InputError(path.string() + ": NIfTI datatype " + std::to_string(p.datatype) + " is " + what +
                         "; fracvol reads uint8, int8, uint16, int16, uint32, int32, float32 and float64");
    // ITK hands the transforms in use to VNL, which abort()s on a non-finite matrix; refuse first
    const auto checkFloats = [&](std::size_t at, int count, const char* name) {
        for (int i = 0; i < count; ++i) {
            const float v = field<float>(h.data(), at + 4 * std::size_t(i), swap);
            if (!std::isfinite(v) || std::abs(v) > 1e12f)
                throw InputError(path.string() + ": " + name + " holds " + std::to_string(v) + ", not a usable number");
        }
    };
    checkFloats(76, 4, "pixdim[0..3]");
    if (field<std::int16_t>(h.data(), 252, swap) != 0) checkFloats(256, 6, "the qform (quatern_*, qoffset_*)");
    if (field<std::int16_t>(h.data(), 254, swap) != 0) checkFloats(280, 12, "the sform (srow_x, srow_y, srow_z)");
    if (!(p.vox_offset >= 348) || p.vox_offset != std::floor(p.vox_offset) || p.vox_offset > 1e15)
        throw InputError(path.string() + ": vox_offset " + std::to_string(p.vox_offset) + " is not a byte offset after the 348-byte header");
    p.type = *type;
    return p;
}

// The `count` bytes after the first `offset` of the gzip stream in `path`, inflated straight into
// `out` (zlib, as niftilib reads .nii.gz; plain bytes pass through). InputError when it ends early.
void inflateNifti(const fs::path& path, std::uint64_t offset, std::uint8_t* out, std::uint64_t count) {
    gzFile f = gzopen(path.c_str(), "rb");
    if (!f) throw InputError(path.string() + ": cannot be opened for reading");
    struct Close {
        gzFile f;
        ~Close() { gzclose(f); }
    } close{f};
    gzbuffer(f, 1 << 18);
    std::vector<std::uint8_t> skip(std::size_t(std::min<std::uint64_t>(offset, 1 << 16)));
    std::uint64_t done = 0;
    const auto read = [&](std::uint8_t* to, std::uint64_t n) {
        const int got = gzread(f, to, unsigned(n));
        if (got <= 0) {
            int err = Z_OK;
            const char* msg = gzerror(f, &err);
            throw InputError(path.string() + ": truncated: the gzip stream ends after " + std::to_string(done) +
                             " of the " + std::to_string(offset + count) + " bytes the header needs" +
                             (err != Z_OK && err != Z_BUF_ERROR ? std::string(" (zlib: ") + msg + ")" : ""));
        }
        done += std::uint64_t(got);
        return std::uint64_t(got);
    };
    while (done < offset) read(skip.data(), std::min<std::uint64_t>(offset - done, skip.size()));
    for (std::uint64_t at = 0; at < count;) at += read(out + at, std::min<std::uint64_t>(count - at, 1u << 30));
}

std::string niftiFormat(const NiftiPeek& p) {
    return std::string("NIfTI-1 (") + (p.gzip ? ".nii.gz" : ".nii") + ", " + (p.big_endian ? "big" : "little") + "-endian)";
}

Volume readNii(const fs::path& path, const ReadLimits& limits) {
    const NiftiPeek peek = peekNifti(path);
    auto io = itk::NiftiImageIO::New();
    io->SetFileName(path.string());
    io->ReadImageInformation();
    VolumeHeader h = headerFrom(*io, path);
    h.type = peek.type;
    if (peek.slope != 0) {  // 0: no scaling (NIfTI-1)
        h.rescale_slope = peek.slope;
        h.rescale_intercept = peek.inter;
    }
    h.format = niftiFormat(peek);
    h.files = {path};
    const std::uint64_t bytes = checkVolumeSize(h, path, limits);
    const auto offset = std::uint64_t(peek.vox_offset);
    if (!peek.gzip) checkHolds(path, path, offset, bytes);  // before allocating
    Volume v = allocateVolume(std::move(h), path, limits);
    if (peek.gzip) inflateNifti(path, offset, v.voxels.data(), bytes);
    else readFileRange(path, offset, v.voxels.data(), bytes);
    if (peek.big_endian == hostIsLittleEndian()) swapBytes(v.voxels.data(), std::size_t(v.voxelCount()), voxelBytes(v.header.type));
    return v;
}

}  // namespace

Volume readNifti(const fs::path& path, const ReadLimits& limits) {
    quietItk();
    return guarded(path, "ITK's NiftiImageIO", [&] { return readNii(path, limits); });
}

}  // namespace fracvol::volume
