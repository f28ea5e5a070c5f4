// NIfTI-1 and NIfTI-2 (.nii, .nii.gz). NIfTI-1: ITK's NiftiImageIO gives the geometry (its
// qform/sform choice, in LPS); the 348-byte header is checked here first (niftilib prints to stderr
// and then fails vaguely, and VNL abort()s on a non-finite transform), and the voxels are read here
// in their stored type: ITK's own Read goes through a second whole-image buffer (twice the memory, a
// copy, measured 35x slower) and turns scaled integers into float32, where we keep
// scl_slope/scl_inter in the header. niftilib reads a short file without a word; we say "truncated".
//
// NIfTI-2 (ITK 5.2 reads NIfTI-1 only): its fixed 540-byte header is parsed here and the geometry
// computed by NIfTI's rules, rather than through Debian's libnifti2, because that is the smaller and
// more robust choice: the voxels are ours already, so only the header was left, and libnifti2 would
// need every field checked by us first anyway (it prints to stderr, some of its paths exit() or
// abort(), and a NaN transform is the fuzzer's known crash), plus one more library to find and ship.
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
    int version = 1;  // 1 or 2
    bool gzip = false;
    bool big_endian = false;
    VoxelType type = VoxelType::UInt8;
    std::array<std::int64_t, 8> dim{};
    std::int32_t datatype = 0;
    double vox_offset = 0, slope = 0, inter = 0;
    VolumeHeader geometry;  // NIfTI-2 only: dims, spacing, origin, direction (ITK reads NIfTI-1's)
};

template <typename T>
T field(const std::uint8_t* h, std::size_t at, bool swap) {
    std::array<std::uint8_t, sizeof(T)> b;
    std::memcpy(b.data(), h + at, sizeof(T));
    if (swap) std::reverse(b.begin(), b.end());
    return std::bit_cast<T>(b);
}

// The voxel type of a NIfTI datatype fracvol reads; nullopt with `what` naming the others.
std::optional<VoxelType> niftiType(int datatype, int version, std::string& what) {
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
        default: what = "unknown (not a NIfTI-" + std::to_string(version) + " datatype)"; break;
    }
    return std::nullopt;
}

// The checks both versions share: a 3-D (or 1-, 2-D) image of a type we read.
void checkDimsAndType(const fs::path& path, NiftiPeek& p) {
    if (p.dim[0] < 1 || p.dim[0] > 7)
        throw InputError(path.string() + ": dim[0] is " + std::to_string(p.dim[0]) + ", not a dimension count 1..7");
    std::string dims;
    for (int i = 1; i <= p.dim[0]; ++i) dims += (i > 1 ? " x " : "") + std::to_string(p.dim[i]);
    for (int i = 1; i <= p.dim[0]; ++i) {
        if (p.dim[i] < 1) throw InputError(path.string() + ": dims " + dims + ": every size must be at least 1");
        if (i > 3 && p.dim[i] != 1)
            throw InputError(path.string() + ": a " + std::to_string(p.dim[0]) + "-D image (" + dims +
                             "); fracvol reads 3-D volumes: every size after the third must be 1");
        if (p.dim[i] > (std::int64_t(1) << 40)) throw InputError(path.string() + ": dims " + dims + " are absurd");
    }
    std::string what;
    const auto type = niftiType(p.datatype, p.version, what);
    if (!type)
        throw InputError(path.string() + ": NIfTI datatype " + std::to_string(p.datatype) + " is " + what +
                         "; fracvol reads uint8, int8, uint16, int16, uint32, int32, float32 and float64");
    p.type = *type;
}

// `count` header numbers of type T from byte `at`, refused unless finite and of a sane size (ITK
// hands the transforms in use to VNL, which abort()s on a non-finite matrix).
template <typename T>
void checkFloats(const fs::path& path, const std::uint8_t* h, bool swap, std::size_t at, int count, const char* name) {
    for (int i = 0; i < count; ++i) {
        const T v = field<T>(h, at + sizeof(T) * std::size_t(i), swap);
        if (!std::isfinite(v) || std::abs(v) > T(1e12))
            throw InputError(path.string() + ": " + name + " holds " + std::to_string(v) + ", not a usable number");
    }
}

// The NIfTI-1 header fields we check ourselves (ITK's niftilib prints to stderr and then fails vaguely).
void peekNifti1(const fs::path& path, std::uint64_t size, NiftiPeek& p) {
    std::array<std::uint8_t, 348> h{};
    if (!p.gzip && size < h.size())
        throw InputError(path.string() + ": not a NIfTI-1 file: " + std::to_string(size) + " bytes, fewer than its 348-byte header");
    if (p.gzip) inflateFileRange(path, 0, h.data(), h.size());
    else readFileRange(path, 0, h.data(), h.size());
    const auto size_le = field<std::int32_t>(h.data(), 0, !hostIsLittleEndian());
    const auto size_be = field<std::int32_t>(h.data(), 0, hostIsLittleEndian());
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
    checkDimsAndType(path, p);
    checkFloats<float>(path, h.data(), swap, 76, 4, "pixdim[0..3]");
    if (field<std::int16_t>(h.data(), 252, swap) != 0) checkFloats<float>(path, h.data(), swap, 256, 6, "the qform (quatern_*, qoffset_*)");
    if (field<std::int16_t>(h.data(), 254, swap) != 0) checkFloats<float>(path, h.data(), swap, 280, 12, "the sform (srow_x, srow_y, srow_z)");
    if (!(p.vox_offset >= 348) || p.vox_offset != std::floor(p.vox_offset) || p.vox_offset > 1e15)
        throw InputError(path.string() + ": vox_offset " + std::to_string(p.vox_offset) + " is not a byte offset after the 348-byte header");
}

// ---- NIfTI-2: struct nifti_2_header (nifti2.h), 540 bytes, no padding ----
namespace n2 {
constexpr std::size_t kMagic = 4, kDatatype = 12, kDim = 16, kPixdim = 104, kVoxOffset = 168, kSclSlope = 176,
                      kSclInter = 184, kQformCode = 344, kSformCode = 348, kQuatern = 352, kQoffset = 376, kSrow = 400;
constexpr std::size_t kSize = 540;
}  // namespace n2

using Affine = std::array<std::array<double, 4>, 3>;  // rows x, y, z (RAS) of index (i, j, k, 1) -> world

// The qform's rotation (nifti1.h, "METHOD 2"), its k column flipped when qfac (pixdim[0]) is negative.
Affine quaternionAffine(const std::uint8_t* h, bool swap) {
    const auto at = [&](std::size_t off) { return field<double>(h, off, swap); };
    double b = at(n2::kQuatern), c = at(n2::kQuatern + 8), d = at(n2::kQuatern + 16);
    double a = 1 - (b * b + c * c + d * d);
    if (a < 1e-7) {  // as niftilib does: a 180-degree turn, (b, c, d) normalized
        const double n = std::sqrt(b * b + c * c + d * d);
        if (n > 0) b /= n, c /= n, d /= n;
        a = 0;
    } else {
        a = std::sqrt(a);
    }
    const double qfac = at(n2::kPixdim) < 0 ? -1 : 1;
    return {{{a * a + b * b - c * c - d * d, 2 * (b * c - a * d), 2 * (b * d + a * c) * qfac, at(n2::kQoffset)},
             {2 * (b * c + a * d), a * a + c * c - b * b - d * d, 2 * (c * d - a * b) * qfac, at(n2::kQoffset + 8)},
             {2 * (b * d - a * c), 2 * (c * d + a * b), (a * a + d * d - c * c - b * b) * qfac, at(n2::kQoffset + 16)}}};
}

Affine sformAffine(const std::uint8_t* h, bool swap) {
    Affine m{};
    for (std::size_t r = 0; r < 3; ++r)
        for (std::size_t c = 0; c < 4; ++c) m[r][c] = field<double>(h, n2::kSrow + 32 * r + 8 * c, swap);
    return m;
}

// Dims and geometry in LPS: spacing from pixdim (as ITK reads NIfTI-1; 0 means 1, as niftilib
// says), direction from the transform's columns (sform if sform_code > 0, else the qform if
// qform_code > 0), RAS -> LPS by negating x and y; without either the identity in LPS and origin
// 0, and axes past dim[0] as ITK leaves them, so that NIfTI-2 reads as its NIfTI-1 twin.
VolumeHeader nifti2Geometry(const fs::path& path, const std::uint8_t* h, bool swap, const NiftiPeek& p) {
    const bool sform = field<std::int32_t>(h, n2::kSformCode, swap) > 0;
    const bool qform = field<std::int32_t>(h, n2::kQformCode, swap) > 0;
    Affine m{{{-1, 0, 0, 0}, {0, -1, 0, 0}, {0, 0, 1, 0}}};  // RAS of LPS's identity
    if (sform) m = sformAffine(h, swap);
    else if (qform) m = quaternionAffine(h, swap);
    const auto n = std::size_t(p.dim[0]);
    VolumeHeader g;
    for (std::size_t a = 0; a < 3; ++a) {
        g.dims[a] = a < n ? p.dim[a + 1] : 1;
        const double pixdim = field<double>(h, n2::kPixdim + 8 * (a + 1), swap);
        g.spacing[a] = a >= n || pixdim == 0 ? 1.0 : pixdim;
        if (g.spacing[a] < 0)
            throw InputError(path.string() + ": pixdim[" + std::to_string(a + 1) + "] is " + std::to_string(pixdim) +
                             ", not a positive spacing");
        const double norm = std::hypot(m[0][a], m[1][a], m[2][a]);
        if (!(norm > 0)) throw InputError(path.string() + ": column " + std::to_string(a) + " of the sform is zero");
        for (std::size_t r = 0; r < 3; ++r) {
            const double lps = r < 2 ? -1.0 : 1.0;
            g.direction[a][r] = a >= n ? double(a == r) : r >= n ? 0.0 : lps * m[r][a] / norm;
            if (a == 0) g.origin[r] = r >= n ? 0.0 : lps * m[r][3];
        }
    }
    return g;
}

// The NIfTI-2 header, checked as peekNifti1 checks NIfTI-1's.
void peekNifti2(const fs::path& path, std::uint64_t size, NiftiPeek& p) {
    std::array<std::uint8_t, n2::kSize> h{};
    if (!p.gzip && size < h.size())
        throw InputError(path.string() + ": not a NIfTI-2 file: " + std::to_string(size) + " bytes, fewer than its 540-byte header");
    if (p.gzip) inflateFileRange(path, 0, h.data(), h.size());
    else readFileRange(path, 0, h.data(), h.size());
    p.version = 2;
    p.big_endian = field<std::int32_t>(h.data(), 0, hostIsLittleEndian()) == 540;
    const bool swap = p.big_endian == hostIsLittleEndian();
    if (std::memcmp(h.data() + n2::kMagic, "n+2\0\r\n\032\n", 8) != 0)
        throw InputError(path.string() + (std::memcmp(h.data() + n2::kMagic, "ni2", 4) == 0
                                              ? ": the header of a NIfTI-2 .hdr/.img pair (magic 'ni2'), not a single-file .nii"
                                              : ": a 540-byte header without the NIfTI-2 magic 'n+2'"));
    for (std::size_t i = 0; i < 8; ++i) p.dim[i] = field<std::int64_t>(h.data(), n2::kDim + 8 * i, swap);
    p.datatype = field<std::int16_t>(h.data(), n2::kDatatype, swap);
    checkDimsAndType(path, p);
    checkFloats<double>(path, h.data(), swap, n2::kPixdim, 4, "pixdim[0..3]");
    if (field<std::int32_t>(h.data(), n2::kQformCode, swap) > 0)
        checkFloats<double>(path, h.data(), swap, n2::kQuatern, 6, "the qform (quatern_*, qoffset_*)");
    if (field<std::int32_t>(h.data(), n2::kSformCode, swap) > 0)
        checkFloats<double>(path, h.data(), swap, n2::kSrow, 12, "the sform (srow_x, srow_y, srow_z)");
    const auto offset = field<std::int64_t>(h.data(), n2::kVoxOffset, swap);
    if (offset < std::int64_t(n2::kSize) || offset > std::int64_t(1e15))
        throw InputError(path.string() + ": vox_offset " + std::to_string(offset) + " is not a byte offset after the 540-byte header");
    p.vox_offset = double(offset);
    p.slope = field<double>(h.data(), n2::kSclSlope, swap);
    p.inter = field<double>(h.data(), n2::kSclInter, swap);
    if (!std::isfinite(p.slope)) p.slope = 0;  // as niftilib does: no scaling
    if (!std::isfinite(p.inter)) p.inter = 0;
    p.geometry = nifti2Geometry(path, h.data(), swap, p);
}

// The header of either version, told apart by sizeof_hdr (348 or 540, in either byte order).
NiftiPeek peekNifti(const fs::path& path) {
    NiftiPeek p;
    std::array<std::uint8_t, 4> first{};
    const std::uint64_t size = fileSize(path);
    readFileRange(path, 0, first.data(), std::min<std::uint64_t>(2, size));
    // niftilib goes by the name: .gz through zlib (which passes plain bytes through), else raw
    const bool gzip_bytes = first[0] == 0x1f && first[1] == 0x8b;
    p.gzip = path.extension() == ".gz" && gzip_bytes;
    if (gzip_bytes && !p.gzip)
        throw InputError(path.string() + ": gzip-compressed, but not named .nii.gz (niftilib would read it as raw bytes)");
    if (p.gzip) inflateFileRange(path, 0, first.data(), first.size());
    else if (size >= first.size()) readFileRange(path, 0, first.data(), first.size());
    const auto size_le = field<std::int32_t>(first.data(), 0, !hostIsLittleEndian());
    const auto size_be = field<std::int32_t>(first.data(), 0, hostIsLittleEndian());
    if (size_le == 540 || size_be == 540) peekNifti2(path, size, p);
    else peekNifti1(path, size, p);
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
    return "NIfTI-" + std::to_string(p.version) + " (" + (p.gzip ? ".nii.gz" : ".nii") + ", " + (p.big_endian ? "big" : "little") + "-endian)";
}

// NIfTI-1's dims and geometry as ITK reads them (after peekNifti's checks).
VolumeHeader itkGeometry(const fs::path& path) {
    auto io = itk::NiftiImageIO::New();
    io->SetFileName(path.string());
    io->ReadImageInformation();
    return headerFrom(*io, path);
}

Volume readNii(const fs::path& path, const ReadLimits& limits) {
    const NiftiPeek peek = peekNifti(path);
    VolumeHeader h = peek.version == 2 ? peek.geometry : itkGeometry(path);
    h.type = peek.type;
    if (peek.slope != 0) {  // 0: no scaling (NIfTI-1 and -2)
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
