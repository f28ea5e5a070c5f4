// NIfTI-1, MetaImage and legacy VTK through ITK 5.2's ImageIO classes: ITK parses the header and
// orientation (already LPS), then reads straight into our buffer once we have checked the size.
// ITK says nothing when data is short (it zero-fills or leaves the rest unread), so each reader
// first checks that the file holds the voxels its header promises; MetaImage voxels are read here
// (metaio's reader is the least careful). The IO class is chosen by the function called, never by
// ITK's factory guessing from the contents.
#include <itkMacro.h>
#include <itkMetaImageIO.h>
#include <itkNiftiImageIO.h>
#include <itkVTKImageIO.h>
#include <metaImage.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cctype>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <new>
#include <limits>
#include <optional>
#include <type_traits>
#include <vector>

#include "host/common/error.h"
#include "host/volume/file_bytes.h"
#include "host/volume/readers.h"

namespace fracvol::volume {
namespace {

namespace fs = std::filesystem;

// ITK's warnings go to its own output window; the user should see only our messages.
void quietItkOnce() {
    static const bool quiet = [] {
        itk::Object::GlobalWarningDisplayOff();
        return true;
    }();
    (void)quiet;
}

// "ITK ERROR: NiftiImageIO(0x55...): x.nii is not ..." -> "x.nii is not ...", on one line.
std::string itkReason(const itk::ExceptionObject& e) {
    std::string s = e.GetDescription() ? e.GetDescription() : "";
    if (s.rfind("ITK ERROR: ", 0) == 0) s.erase(0, 11);
    if (const auto cut = s.find("): "); cut != std::string::npos && s.find("(0x") < cut) s.erase(0, cut + 3);
    std::replace(s.begin(), s.end(), '\n', ' ');
    while (!s.empty() && s.back() == ' ') s.pop_back();
    return s;
}

// Whatever ITK (or the allocation it asks for) throws becomes an InputError naming the file.
template <class F>
Volume guarded(const fs::path& path, const char* reader, F&& read) {
    try {
        return read();
    } catch (const InputError&) {
        throw;
    } catch (const RuntimeError&) {
        throw;
    } catch (const itk::ExceptionObject& e) {
        throw InputError(path.string() + ": " + reader + " cannot read it: " + itkReason(e));
    } catch (const std::bad_alloc&) {
        throw InputError(path.string() + ": out of memory while " + reader + " read it");
    } catch (const std::exception& e) {
        throw InputError(path.string() + ": " + reader + " failed: " + e.what());
    }
}

std::string joinDims(const itk::ImageIOBase& io) {
    std::string s;
    for (unsigned d = 0; d < io.GetNumberOfDimensions(); ++d)
        s += (d ? " x " : "") + std::to_string(io.GetDimensions(d));
    return s;
}

VoxelType voxelTypeOf(const itk::ImageIOBase& io, const fs::path& path) {
    using C = itk::IOComponentEnum;
    const bool four = io.GetComponentSize() == 4;  // long is 8 bytes on LP64, 4 elsewhere
    switch (io.GetComponentType()) {
        case C::UCHAR: return VoxelType::UInt8;
        case C::CHAR: return VoxelType::Int8;
        case C::USHORT: return VoxelType::UInt16;
        case C::SHORT: return VoxelType::Int16;
        case C::UINT: return VoxelType::UInt32;
        case C::INT: return VoxelType::Int32;
        case C::ULONG: if (four) return VoxelType::UInt32; break;
        case C::LONG: if (four) return VoxelType::Int32; break;
        case C::FLOAT: return VoxelType::Float32;
        case C::DOUBLE: return VoxelType::Float64;
        default: break;
    }
    throw InputError(path.string() + ": voxels of type '" + io.GetComponentTypeAsString(io.GetComponentType()) +
                     "' (" + std::to_string(io.GetComponentSize()) + " bytes); fracvol reads uint8, int8, uint16, "
                     "int16, uint32, int32, float32 and float64");
}

// Dims, type and geometry from ITK; 2-D images become one slice, and a 4th size must be 1.
VolumeHeader headerFrom(const itk::ImageIOBase& io, const fs::path& path) {
    if (io.GetPixelType() != itk::IOPixelEnum::SCALAR || io.GetNumberOfComponents() != 1)
        throw InputError(path.string() + ": " + io.GetPixelTypeAsString(io.GetPixelType()) + " voxels with " +
                         std::to_string(io.GetNumberOfComponents()) + " components; fracvol reads scalar volumes "
                         "(one value per voxel) only");
    const unsigned n = io.GetNumberOfDimensions();
    for (unsigned d = 3; d < n; ++d)
        if (io.GetDimensions(d) != 1)
            throw InputError(path.string() + ": a " + std::to_string(n) + "-D image (" + joinDims(io) +
                             "); fracvol reads 3-D volumes: every size after the third must be 1");
    VolumeHeader h;
    h.type = voxelTypeOf(io, path);
    for (unsigned a = 0; a < 3; ++a) {
        const bool has = a < n;
        const auto size = has ? io.GetDimensions(a) : 1;
        if (size > (std::uint64_t(1) << 40)) throw InputError(path.string() + ": dims " + joinDims(io) + " are absurd");
        h.dims[a] = std::int64_t(size);
        h.spacing[a] = has ? io.GetSpacing(a) : 1.0;
        h.origin[a] = has ? io.GetOrigin(a) : 0.0;
        const auto column = has ? io.GetDirection(a) : std::vector<double>{};
        for (unsigned r = 0; r < 3; ++r) h.direction[a][r] = (has && r < n) ? column[r] : double(a == r);
        if (!std::isfinite(h.spacing[a]) || h.spacing[a] <= 0)
            throw InputError(path.string() + ": spacing " + std::to_string(h.spacing[a]) + " along axis " +
                             std::to_string(a) + " is not a positive number");
        if (!std::isfinite(h.origin[a])) throw InputError(path.string() + ": the origin is not finite");
        for (double v : h.direction[a])
            if (!std::isfinite(v)) throw InputError(path.string() + ": the direction matrix is not finite");
    }
    return h;
}

// Reads the whole image into the volume's buffer (allocated for ITK's dims and type).
void readAll(itk::ImageIOBase& io, Volume& volume, const fs::path& path) {
    if (std::uint64_t(io.GetImageSizeInBytes()) != volume.voxels.size())
        throw InputError(path.string() + ": ITK expects " + std::to_string(io.GetImageSizeInBytes()) +
                         " voxel bytes, the header gives " + std::to_string(volume.voxels.size()));
    itk::ImageIORegion region(io.GetNumberOfDimensions());
    for (unsigned d = 0; d < io.GetNumberOfDimensions(); ++d) {
        region.SetIndex(d, 0);
        region.SetSize(d, io.GetDimensions(d));
    }
    io.SetIORegion(region);
    io.Read(volume.voxels.data());
}

// `path` (the file named in errors) or its data file `data` holds `bytes` from `offset` on.
void checkHolds(const fs::path& path, const fs::path& data, std::uint64_t offset, std::uint64_t bytes) {
    const std::uint64_t size = fileSize(data);
    if (size < offset || size - offset < bytes)
        throw InputError(path.string() + ": truncated: " + std::to_string(bytes) + " bytes of voxel data expected from byte " +
                         std::to_string(offset) + (data == path ? "" : " of " + data.string()) + ", the file has only " +
                         std::to_string(size > offset ? size - offset : 0) + " after it");
}

// Calls `value(i, v)` for the first `count` numbers in `data` after byte `offset`; InputError for
// a token that is not a number or for fewer numbers (ITK's ASCII readers stop silently at either).
template <class F>
void forEachAsciiValue(const fs::path& path, const fs::path& data, std::uint64_t offset, std::uint64_t count, F&& value) {
    std::ifstream in(data, std::ios::binary);
    in.seekg(std::streamoff(offset));
    std::uint64_t found = 0;
    std::string token;
    const auto take = [&] {
        const char* b = token.data() + (token[0] == '+');
        double v = 0;
        const auto [end, ec] = std::from_chars(b, token.data() + token.size(), v);
        if (ec != std::errc{} || end != token.data() + token.size())
            throw InputError(path.string() + ": ASCII voxel value " + std::to_string(found + 1) + " is '" + token + "', not a number");
        value(found++, v);
        token.clear();
    };
    for (int c; found < count && (c = in.get()) != EOF;) {
        if (!std::isspace(c)) {
            if (token.size() < 64) token += char(c);
        } else if (!token.empty()) {
            take();
        }
    }
    if (!token.empty() && found < count) take();
    if (found < count)
        throw InputError(path.string() + ": truncated: the ASCII data holds " + std::to_string(found) + " values, the dims need " + std::to_string(count));
}

template <typename T>
void storeAs(Volume& v, std::uint64_t i, double x, const fs::path& path) {
    if constexpr (std::is_integral_v<T>) {
        if (x != std::floor(x) || x < double(std::numeric_limits<T>::min()) || x > double(std::numeric_limits<T>::max()))
            throw InputError(path.string() + ": ASCII voxel value " + std::to_string(i + 1) + " (" + std::to_string(x) +
                             ") is not a " + std::string(voxelTypeName(v.header.type)));
    }
    const T t = static_cast<T>(x);
    std::memcpy(v.voxels.data() + i * sizeof(T), &t, sizeof(T));
}

void storeValue(Volume& v, std::uint64_t i, double x, const fs::path& path) {
    switch (v.header.type) {
        case VoxelType::UInt8: return storeAs<std::uint8_t>(v, i, x, path);
        case VoxelType::Int8: return storeAs<std::int8_t>(v, i, x, path);
        case VoxelType::UInt16: return storeAs<std::uint16_t>(v, i, x, path);
        case VoxelType::Int16: return storeAs<std::int16_t>(v, i, x, path);
        case VoxelType::UInt32: return storeAs<std::uint32_t>(v, i, x, path);
        case VoxelType::Int32: return storeAs<std::int32_t>(v, i, x, path);
        case VoxelType::Float32: return storeAs<float>(v, i, x, path);
        case VoxelType::Float64: return storeAs<double>(v, i, x, path);
    }
}

// ---- NIfTI ---------------------------------------------------------------------------------

struct NiftiPeek {
    bool gzip = false;
    bool big_endian = false;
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

// Bytes per voxel of a NIfTI datatype fracvol reads; 0 with `what` naming the others.
std::size_t niftiVoxelBytes(int datatype, std::string& what) {
    switch (datatype) {
        case 2: case 256: return 1;
        case 4: case 512: return 2;
        case 8: case 768: case 16: return 4;
        case 64: return 8;
        case 32: case 1792: case 2048: what = "complex"; return 0;
        case 128: case 2304: what = "RGB(A)"; return 0;
        case 1024: case 1280: what = "64-bit integer"; return 0;
        case 1536: what = "float128"; return 0;
        default: what = "unknown (not a NIfTI-1 datatype)"; return 0;
    }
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
    if (niftiVoxelBytes(p.datatype, what) == 0)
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
    return p;
}

// The gzip stream must inflate to at least `needed` bytes. The trailer's length (mod 2^32) answers
// without inflating when it matches exactly; otherwise count by inflating (trailing data, or a cut file).
void checkGzipHolds(const fs::path& path, std::uint64_t needed) {
    const std::uint64_t size = fileSize(path);
    if (size >= 18) {
        std::array<std::uint8_t, 4> t{};
        readFileRange(path, size - 4, t.data(), 4);
        const std::uint32_t isize = std::uint32_t(t[0]) | std::uint32_t(t[1]) << 8 | std::uint32_t(t[2]) << 16 | std::uint32_t(t[3]) << 24;
        if (isize == std::uint32_t(needed)) return;
    }
    gzFile f = gzopen(path.c_str(), "rb");
    if (!f) throw InputError(path.string() + ": cannot be opened for reading");
    std::vector<char> buf(1 << 16);
    std::uint64_t total = 0;
    int n;
    while (total < needed && (n = gzread(f, buf.data(), unsigned(buf.size()))) > 0) total += std::uint64_t(n);
    int err = Z_OK;
    const std::string msg = total < needed ? gzerror(f, &err) : "";
    gzclose(f);
    if (total < needed)
        throw InputError(path.string() + ": truncated: the gzip stream inflates to " + std::to_string(total) + " bytes (" +
                         (err != Z_OK ? msg : "then ends") + "), the header's dims need " + std::to_string(needed));
}

std::string niftiFormat(const NiftiPeek& p, const VolumeHeader& h, bool rescaled) {
    std::string s = std::string("NIfTI-1 (") + (p.gzip ? ".nii.gz" : ".nii") + ", " + (p.big_endian ? "big" : "little") + "-endian";
    if (rescaled) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "; scl_slope %g, scl_inter %g applied by ITK, as %s", p.slope, p.inter,
                      std::string(voxelTypeName(h.type)).c_str());
        s += buf;
    }
    return s + ")";
}

// ---- MetaImage -----------------------------------------------------------------------------

struct MetaHeaderScan {
    bool has_spacing = false;
    std::optional<std::uint64_t> data_offset;  // just after the ElementDataFile line
    std::vector<std::string> ndims;            // every NDims value, as written
    std::vector<std::string> keys;             // in order
};

// The keys of a MetaImage header, up to ElementDataFile (always the last key).
MetaHeaderScan scanMetaHeader(const fs::path& path) {
    const std::uint64_t n = std::min<std::uint64_t>(fileSize(path), 1 << 20);
    std::vector<std::uint8_t> b(n);
    readFileRange(path, 0, b.data(), n);
    MetaHeaderScan scan;
    for (std::size_t at = 0; at < n;) {
        const auto eol = std::find(b.begin() + std::ptrdiff_t(at), b.end(), '\n');
        std::string line(b.begin() + std::ptrdiff_t(at), eol);
        at = std::size_t(eol - b.begin()) + 1;
        std::string key = line.substr(0, line.find('='));
        key.erase(std::remove_if(key.begin(), key.end(), [](unsigned char c) { return std::isspace(c); }), key.end());
        scan.keys.push_back(key);
        if (key == "ElementSpacing" || key == "ElementSize") scan.has_spacing = true;
        if (key == "NDims") scan.ndims.push_back(line.substr(std::min(line.size(), line.find('=') + 1)));
        if (key == "ElementDataFile") {
            if (eol != b.end()) scan.data_offset = at;
            break;
        }
    }
    return scan;
}

// metaio sizes its fixed arrays (10 entries) and its read loops by NDims without checking it:
// a negative NDims loops (practically) forever, a large one overflows.
void checkMetaDims(const MetaHeaderScan& scan, const fs::path& path) {
    // metaio prints its own complaint to stderr for a missing key; say it first, and only once
    for (const char* required : {"NDims", "DimSize", "ElementType", "ElementDataFile"})
        if (std::find(scan.keys.begin(), scan.keys.end(), required) == scan.keys.end())
            throw InputError(path.string() + ": not a MetaImage header: no " + required + " line");
    for (const std::string& value : scan.ndims) {
        const std::size_t from = value.find_first_not_of(" \t");
        const char* b = value.c_str() + (from == std::string::npos ? value.size() : from);
        int n = 0;
        const auto [end, ec] = std::from_chars(b, value.c_str() + value.size(), n);
        const std::string rest(end, value.c_str() + value.size());
        if (ec != std::errc{} || n < 1 || n > 8 || rest.find_first_not_of(" \t\r") != std::string::npos)
            throw InputError(path.string() + ": NDims '" + value + "' is not a dimension count 1..8");
    }
}

Volume readMeta(const fs::path& path, const ReadLimits& limits) {
    const MetaHeaderScan scan = scanMetaHeader(path);
    checkMetaDims(scan, path);
    auto io = itk::MetaImageIO::New();
    if (!io->CanReadFile(path.c_str()))
        throw InputError(path.string() + ": not a MetaImage header (ITK's MetaImageIO finds no NDims, DimSize and ElementType)");
    io->SetFileName(path.string());
    io->ReadImageInformation();
    VolumeHeader h = headerFrom(*io, path);
    const MetaImage& meta = *io->GetMetaImagePointer();
    const std::string data_name = meta.ElementDataFileName();
    const bool local = data_name == "LOCAL" || data_name == "Local" || data_name == "local";
    // metaio sprintf()s a slice-file pattern with the file's own format string, divides by its step
    // and copies list entries into fixed buffers: not for untrusted files, so not read at all
    if (!local && (data_name.rfind("LIST", 0) == 0 || data_name.find('%') != std::string::npos))
        throw InputError(path.string() + ": ElementDataFile '" + data_name + "' is a list or pattern of slice files; " +
                         "fracvol reads MetaImage with LOCAL data or one data file");
    h.spacing_known = scan.has_spacing;
    const std::uint64_t bytes = checkVolumeSize(h, path, limits);
    const bool multi = h.type != VoxelType::UInt8 && h.type != VoxelType::Int8;
    const bool msb = meta.BinaryDataByteOrderMSB();
    h.format = std::string("MetaImage (") + path.extension().string() + (local ? "" : " + " + data_name) +
               (!meta.BinaryData() ? ", ASCII" : meta.CompressedData() ? ", zlib-compressed" : ", raw") +
               (multi ? msb ? ", big-endian" : ", little-endian" : "") + ")";
    // The data file and where its voxels start (LOCAL: after the header's last line)
    const fs::path data_path = local ? path : path.parent_path() / data_name;
    std::error_code ec;
    if (!local && !fs::is_regular_file(data_path, ec))
        throw InputError(path.string() + ": its data file " + data_path.string() + " does not exist");
    if (local && !scan.data_offset)
        throw InputError(path.string() + ": no ElementDataFile line ends the header's first MiB");
    const std::uint64_t size = fileSize(data_path);
    const std::uint64_t base = local ? *scan.data_offset : 0;
    const std::uint64_t offset = meta.HeaderSize() >= 0 ? base + std::uint64_t(meta.HeaderSize())
                                 : size >= bytes        ? size - bytes  // HeaderSize -1: the last bytes
                                                        : base;
    h.files = {path};
    if (!local) h.files.push_back(data_path);
    // The voxels are read here, from where our scan says they start: metaio's own reader only
    // prints to stderr when the data is short or its zlib stream corrupt, and leaves bytes unread.
    if (meta.BinaryData() && !meta.CompressedData()) checkHolds(path, data_path, offset, bytes);  // before allocating
    Volume v = allocateVolume(std::move(h), path, limits);
    try {
        if (!meta.BinaryData())
            forEachAsciiValue(path, data_path, offset, std::uint64_t(v.voxelCount()),
                              [&](std::uint64_t i, double x) { storeValue(v, i, x, path); });
        else if (meta.CompressedData())
            inflateFileRange(data_path, offset, v.voxels.data(), bytes);
        else
            readFileRange(data_path, offset, v.voxels.data(), bytes);
    } catch (const InputError& e) {
        if (local) throw;
        throw InputError(path.string() + ": its data file: " + e.what());
    }
    if (meta.BinaryData() && multi && msb == hostIsLittleEndian())
        swapBytes(v.voxels.data(), std::size_t(v.voxelCount()), voxelBytes(v.header.type));
    return v;
}

Volume readVtk(const fs::path& path, const ReadLimits& limits) {
    // VTKImageIO::CanReadFile goes by the name; the first line tells
    std::array<char, 14> first{};
    readFileRange(path, 0, reinterpret_cast<std::uint8_t*>(first.data()), std::min<std::uint64_t>(first.size(), fileSize(path)));
    std::string start(first.data(), first.size());
    std::transform(start.begin(), start.end(), start.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    if (start != "# vtk datafile")
        throw InputError(path.string() + ": not a legacy VTK file (it does not start with '# vtk DataFile')");
    auto io = itk::VTKImageIO::New();
    io->SetFileName(path.string());
    io->ReadImageInformation();  // says why ITK cannot read it (e.g. "Not structured points")
    VolumeHeader h = headerFrom(*io, path);
    const std::uint64_t bytes = checkVolumeSize(h, path, limits);
    const bool binary = io->GetFileType() == itk::IOFileEnum::Binary;
    h.format = std::string("legacy VTK (STRUCTURED_POINTS, ") + (binary ? "binary, big-endian" : "ASCII") + ")";
    h.files = {path};
    if (binary) checkHolds(path, path, io->GetHeaderSize(), bytes);
    else forEachAsciiValue(path, path, io->GetHeaderSize(), std::uint64_t(h.dims[0] * h.dims[1] * h.dims[2]), [](auto, double) {});
    Volume v = allocateVolume(std::move(h), path, limits);
    readAll(*io, v, path);
    return v;
}

Volume readNii(const fs::path& path, const ReadLimits& limits) {
    const NiftiPeek peek = peekNifti(path);
    auto io = itk::NiftiImageIO::New();
    io->SetFileName(path.string());
    io->ReadImageInformation();
    VolumeHeader h = headerFrom(*io, path);
    // ITK applies scl_slope/scl_inter itself (integers become float32), so the buffer holds physical values
    const bool rescaled = std::abs(peek.slope) > 0 && (peek.slope != 1 || peek.inter != 0);
    h.format = niftiFormat(peek, h, rescaled);
    h.files = {path};
    checkVolumeSize(h, path, limits);
    std::string unused;
    const std::uint64_t stored = std::uint64_t(h.dims[0] * h.dims[1] * h.dims[2]) * niftiVoxelBytes(peek.datatype, unused);
    const auto offset = std::uint64_t(peek.vox_offset);
    if (peek.gzip) checkGzipHolds(path, offset + stored);
    else checkHolds(path, path, offset, stored);
    Volume v = allocateVolume(std::move(h), path, limits);
    readAll(*io, v, path);
    return v;
}

}  // namespace

Volume readNifti(const fs::path& path, const ReadLimits& limits) {
    quietItkOnce();
    return guarded(path, "ITK's NiftiImageIO", [&] { return readNii(path, limits); });
}

Volume readMetaImage(const fs::path& path, const ReadLimits& limits) {
    quietItkOnce();
    return guarded(path, "ITK's MetaImageIO", [&] { return readMeta(path, limits); });
}

Volume readVtkLegacy(const fs::path& path, const ReadLimits& limits) {
    quietItkOnce();
    return guarded(path, "ITK's VTKImageIO", [&] { return readVtk(path, limits); });
}

}  // namespace fracvol::volume
