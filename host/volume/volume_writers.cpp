#include "host/volume/volume_writers.h"

#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>

#include "host/common/atomic_file.h"
#include "host/common/error.h"

namespace fracvol::volume {
namespace {

namespace fs = std::filesystem;

constexpr const char* kUnderstood =
    ".nrrd (NRRD, attached header), .nhdr (NRRD header + NAME.raw), .mha (MetaImage, attached), "
    ".mhd (MetaImage header + NAME.raw), .nii (NIfTI-1), .nii.gz (NIfTI-1, gzip)";

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return s;
}

bool endsWith(const std::string& s, std::string_view suffix) {
    return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// The extension exportFormatFor went by, as many characters as the name has of it.
std::size_t extensionLength(ExportFormat format) {
    switch (format) {
        case ExportFormat::Nrrd:
        case ExportFormat::NrrdDetached: return 5;
        case ExportFormat::MetaImage:
        case ExportFormat::MetaImageDetached: return 4;
        case ExportFormat::Nifti: return 4;
        case ExportFormat::NiftiGzip: return 7;
    }
    return 0;
}

bool detached(ExportFormat format) {
    return format == ExportFormat::NrrdDetached || format == ExportFormat::MetaImageDetached;
}

// The file name without its export extension (its case kept).
std::string stemOf(const fs::path& out, ExportFormat format) {
    const std::string name = out.filename().string();
    return name.substr(0, name.size() - extensionLength(format));
}

// Shortest text that reads back as the same double (std::from_chars, strtod).
std::string number(double v) {
    char buf[64];
    const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v + 0.0);  // + 0.0: -0 as 0
    return ec == std::errc() ? std::string(buf, end) : std::string("nan");
}

std::string numbers(const Vec3& v, const char* separator) {
    return number(v[0]) + separator + number(v[1]) + separator + number(v[2]);
}

std::string oneLine(std::string s) {
    std::replace(s.begin(), s.end(), '\n', ' ');
    std::replace(s.begin(), s.end(), '\r', ' ');
    return s;
}

// ---- NRRD ----

std::string_view nrrdType(VoxelType t) {
    switch (t) {
        case VoxelType::UInt8: return "uchar";
        case VoxelType::Int8: return "signed char";
        case VoxelType::UInt16: return "ushort";
        case VoxelType::Int16: return "short";
        case VoxelType::UInt32: return "uint";
        case VoxelType::Int32: return "int";
        case VoxelType::Float32: return "float";
        case VoxelType::Float64: return "double";
    }
    return "?";
}

std::string nrrdHeader(const ExportHeader& h, bool attached, const std::string& data_file) {
    std::string s = "NRRD0004\n# Complete NRRD file format specification at:\n"
                    "# http://teem.sourceforge.net/nrrd/format.html\n";
    if (!h.description.empty()) s += "# " + oneLine(h.description) + "\n";
    s += "type: " + std::string(nrrdType(h.type)) + "\n";
    s += "dimension: 3\n";
    // the fractal has no patient: a plain 3-D space; a file's world frame is LPS (volume.h)
    s += h.patient_frame ? "space: left-posterior-superior\n" : "space dimension: 3\n";
    s += "sizes: " + std::to_string(h.dims[0]) + " " + std::to_string(h.dims[1]) + " " + std::to_string(h.dims[2]) + "\n";
    s += "space directions:";
    for (int a = 0; a < 3; ++a) {
        const Vec3 v{h.direction[a][0] * h.spacing[a], h.direction[a][1] * h.spacing[a], h.direction[a][2] * h.spacing[a]};
        s += " (" + numbers(v, ",") + ")";
    }
    s += "\nkinds: domain domain domain\n";
    s += "endian: little\nencoding: raw\n";
    s += "space origin: (" + numbers(h.origin, ",") + ")\n";
    if (attached) return s + "\n";  // the blank line; the voxels follow it
    return s + "data file: " + data_file + "\n";
}

// ---- MetaImage ----

std::string_view metaType(VoxelType t) {
    switch (t) {
        case VoxelType::UInt8: return "MET_UCHAR";
        case VoxelType::Int8: return "MET_CHAR";
        case VoxelType::UInt16: return "MET_USHORT";
        case VoxelType::Int16: return "MET_SHORT";
        case VoxelType::UInt32: return "MET_UINT";
        case VoxelType::Int32: return "MET_INT";
        case VoxelType::Float32: return "MET_FLOAT";
        case VoxelType::Float64: return "MET_DOUBLE";
    }
    return "?";
}

// ITK's code for AnatomicalOrientation: per index axis the patient side it comes FROM (LPS world:
// +x is from the right, so the identity is "RAI").
std::string anatomicalOrientation(const Mat3& d) {
    std::string code;
    for (const Vec3& axis : d) {
        int best = 0;
        for (int k = 1; k < 3; ++k)
            if (std::fabs(axis[k]) > std::fabs(axis[best])) best = k;
        static constexpr char kFromPositive[] = {'R', 'A', 'I'}, kFromNegative[] = {'L', 'P', 'S'};
        code += axis[best] >= 0 ? kFromPositive[best] : kFromNegative[best];
    }
    return code;
}

std::string metaHeader(const ExportHeader& h, bool attached, const std::string& data_file) {
    std::string s;
    if (!h.description.empty()) s += "Comment = " + oneLine(h.description) + "\n";
    s += "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\nCompressedData = False\n";
    // row a: the direction of index axis a (ITK's MetaImageIO reads it so)
    s += "TransformMatrix = " + numbers(h.direction[0], " ") + " " + numbers(h.direction[1], " ") + " " +
         numbers(h.direction[2], " ") + "\n";
    s += "Offset = " + numbers(h.origin, " ") + "\n";
    s += "CenterOfRotation = 0 0 0\n";
    s += "AnatomicalOrientation = " + anatomicalOrientation(h.direction) + "\n";
    s += "ElementSpacing = " + numbers(h.spacing, " ") + "\n";
    s += "DimSize = " + std::to_string(h.dims[0]) + " " + std::to_string(h.dims[1]) + " " + std::to_string(h.dims[2]) + "\n";
    s += "ElementType = " + std::string(metaType(h.type)) + "\n";
    // always the last key: LOCAL data starts after its line
    return s + "ElementDataFile = " + (attached ? std::string("LOCAL") : data_file) + "\n";
}

// ---- NIfTI-1 ----

struct NiftiType {
    std::int16_t code;
    std::int16_t bitpix;
};

NiftiType niftiType(VoxelType t) {
    switch (t) {
        case VoxelType::UInt8: return {2, 8};
        case VoxelType::Int8: return {256, 8};
        case VoxelType::UInt16: return {512, 16};
        case VoxelType::Int16: return {4, 16};
        case VoxelType::UInt32: return {768, 32};
        case VoxelType::Int32: return {8, 32};
        case VoxelType::Float32: return {16, 32};
        case VoxelType::Float64: return {64, 64};
    }
    return {0, 0};
}

template <typename T>
void put(std::vector<std::uint8_t>& h, std::size_t at, T v) {
    auto bytes = std::bit_cast<std::array<std::uint8_t, sizeof(T)>>(v);
    if (!hostIsLittleEndian()) std::reverse(bytes.begin(), bytes.end());
    std::memcpy(h.data() + at, bytes.data(), sizeof(T));
}

void putFloat(std::vector<std::uint8_t>& h, std::size_t at, double v) { put<float>(h, at, static_cast<float>(v)); }

// niftilib's nifti_mat44_to_quatern for an orthonormal R (rows i, columns j): the unit quaternion
// (b, c, d; a >= 0) of R, or of R with its third column negated when det R < 0 (qfac = -1).
struct Quaternion {
    double b = 0, c = 0, d = 0, qfac = 1;
};
Quaternion quaternionOf(std::array<std::array<double, 3>, 3> r) {
    Quaternion q;
    const double det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1]) -
                       r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0]) +
                       r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
    if (det < 0) {
        q.qfac = -1;
        for (auto& row : r) row[2] = -row[2];
    }
    double a = r[0][0] + r[1][1] + r[2][2] + 1;
    double b, c, d;
    if (a > 0.5) {
        a = 0.5 * std::sqrt(a);
        b = 0.25 * (r[2][1] - r[1][2]) / a;
        c = 0.25 * (r[0][2] - r[2][0]) / a;
        d = 0.25 * (r[1][0] - r[0][1]) / a;
    } else {
        const double xd = 1 + r[0][0] - (r[1][1] + r[2][2]);
        const double yd = 1 + r[1][1] - (r[0][0] + r[2][2]);
        const double zd = 1 + r[2][2] - (r[0][0] + r[1][1]);
        if (xd > 1) {
            b = 0.5 * std::sqrt(xd);
            c = 0.25 * (r[0][1] + r[1][0]) / b;
            d = 0.25 * (r[0][2] + r[2][0]) / b;
            a = 0.25 * (r[2][1] - r[1][2]) / b;
        } else if (yd > 1) {
            c = 0.5 * std::sqrt(yd);
            b = 0.25 * (r[0][1] + r[1][0]) / c;
            d = 0.25 * (r[1][2] + r[2][1]) / c;
            a = 0.25 * (r[0][2] - r[2][0]) / c;
        } else {
            d = 0.5 * std::sqrt(zd);
            b = 0.25 * (r[0][2] + r[2][0]) / d;
            c = 0.25 * (r[1][2] + r[2][1]) / d;
            a = 0.25 * (r[1][0] - r[0][1]) / d;
        }
        if (a < 0) {
            b = -b;
            c = -c;
            d = -d;
        }
    }
    q.b = b;
    q.c = c;
    q.d = d;
    return q;
}

// The nearest orthonormal frame to the direction columns (Gram-Schmidt in index order), for the
// qform, which holds only rotations; the sform keeps the directions as they are.
Mat3 orthonormalised(const Mat3& d) {
    Mat3 out = d;
    for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < a; ++b) {
            const double p = out[a][0] * out[b][0] + out[a][1] * out[b][1] + out[a][2] * out[b][2];
            for (int k = 0; k < 3; ++k) out[a][k] -= p * out[b][k];
        }
        const double n = std::sqrt(out[a][0] * out[a][0] + out[a][1] * out[a][1] + out[a][2] * out[a][2]);
        if (n > 0)
            for (double& x : out[a]) x /= n;
    }
    return out;
}

// ---- the bytes ----

[[noreturn]] void writeFailed(const fs::path& out, int err) {
    throw RuntimeError("output " + quotedPath(out) + ": writing failed: " + errnoText(err));
}

}  // namespace

ExportFormat exportFormatFor(const fs::path& out) {
    const std::string name = lower(out.filename().string());
    if (endsWith(name, ".nrrd")) return ExportFormat::Nrrd;
    if (endsWith(name, ".nhdr")) return ExportFormat::NrrdDetached;
    if (endsWith(name, ".mha")) return ExportFormat::MetaImage;
    if (endsWith(name, ".mhd")) return ExportFormat::MetaImageDetached;
    if (endsWith(name, ".nii")) return ExportFormat::Nifti;
    if (endsWith(name, ".nii.gz")) return ExportFormat::NiftiGzip;
    const std::string ext = out.extension().string();
    throw InputError("output " + quotedPath(out) + ": " +
                     (ext.empty() ? std::string("no extension") : "unknown extension '" + ext + "'") +
                     " (expected " + kUnderstood + ")");
}

std::string_view exportFormatName(ExportFormat format) {
    switch (format) {
        case ExportFormat::Nrrd: return "NRRD, attached header, raw, little-endian";
        case ExportFormat::NrrdDetached: return "NRRD, detached header + NAME.raw, little-endian";
        case ExportFormat::MetaImage: return "MetaImage, attached, raw, little-endian";
        case ExportFormat::MetaImageDetached: return "MetaImage, header + NAME.raw, little-endian";
        case ExportFormat::Nifti: return "NIfTI-1, little-endian";
        case ExportFormat::NiftiGzip: return "NIfTI-1, gzip, little-endian";
    }
    return "?";
}

std::vector<fs::path> exportFiles(const fs::path& out, ExportFormat format) {
    if (!detached(format)) return {out};
    return {out, out.parent_path() / (stemOf(out, format) + ".raw")};
}

fs::path periodsPathFor(const fs::path& out, ExportFormat format) {
    const std::string name = out.filename().string();
    const std::size_t n = extensionLength(format);
    return out.parent_path() / (name.substr(0, name.size() - n) + "_periods" + name.substr(name.size() - n));
}

std::string headerText(ExportFormat format, const ExportHeader& header, const std::string& data_file) {
    switch (format) {
        case ExportFormat::Nrrd: return nrrdHeader(header, true, data_file);
        case ExportFormat::NrrdDetached: return nrrdHeader(header, false, data_file);
        case ExportFormat::MetaImage: return metaHeader(header, true, data_file);
        case ExportFormat::MetaImageDetached: return metaHeader(header, false, data_file);
        case ExportFormat::Nifti:
        case ExportFormat::NiftiGzip: break;
    }
    return {};
}

std::vector<std::uint8_t> niftiHeader(const ExportHeader& h, const fs::path& out) {
    for (std::int64_t n : h.dims)
        if (n < 1 || n > std::numeric_limits<std::int16_t>::max())
            throw InputError("output " + quotedPath(out) + ": dims " + std::to_string(h.dims[0]) + " x " +
                             std::to_string(h.dims[1]) + " x " + std::to_string(h.dims[2]) +
                             ": NIfTI-1 holds at most 32767 voxels along an axis (write NRRD or MetaImage)");
    std::vector<std::uint8_t> b(352, 0);
    put<std::int32_t>(b, 0, 348);  // sizeof_hdr
    b[38] = 'r';                   // regular
    put<std::int16_t>(b, 40, 3);   // dim[0]
    for (int a = 0; a < 3; ++a) put<std::int16_t>(b, 42 + 2 * std::size_t(a), static_cast<std::int16_t>(h.dims[a]));
    for (int i = 4; i < 8; ++i) put<std::int16_t>(b, 40 + 2 * std::size_t(i), 1);
    const NiftiType t = niftiType(h.type);
    put<std::int16_t>(b, 70, t.code);
    put<std::int16_t>(b, 72, t.bitpix);
    // RAS = diag(-1, -1, 1) LPS, as ITK writes it
    const Vec3 flip{-1, -1, 1};
    std::array<std::array<double, 3>, 3> rotation{};  // rows: RAS x, y, z; columns: index axes
    const Mat3 unit = orthonormalised(h.direction);
    for (int r = 0; r < 3; ++r)
        for (int a = 0; a < 3; ++a) rotation[r][a] = flip[r] * unit[a][r];
    const Quaternion q = quaternionOf(rotation);
    putFloat(b, 76, q.qfac);  // pixdim[0]
    for (int a = 0; a < 3; ++a) putFloat(b, 80 + 4 * std::size_t(a), h.spacing[a]);
    for (int i = 4; i < 8; ++i) putFloat(b, 76 + 4 * std::size_t(i), 1.0);
    putFloat(b, 108, 352.0);  // vox_offset
    putFloat(b, 112, h.rescale_slope);
    putFloat(b, 116, h.rescale_intercept);
    b[123] = h.patient_frame ? 2 : 0;  // xyzt_units: mm for a file's world, unknown for the fractal's
    std::string descrip = oneLine(h.description).substr(0, 79);
    std::memcpy(b.data() + 148, descrip.data(), descrip.size());
    put<std::int16_t>(b, 252, 2);  // qform_code: aligned
    put<std::int16_t>(b, 254, 2);  // sform_code: aligned
    putFloat(b, 256, q.b);
    putFloat(b, 260, q.c);
    putFloat(b, 264, q.d);
    for (int r = 0; r < 3; ++r) putFloat(b, 268 + 4 * std::size_t(r), flip[r] * h.origin[r]);  // qoffset
    for (int r = 0; r < 3; ++r) {
        for (int a = 0; a < 3; ++a)
            putFloat(b, 280 + 16 * std::size_t(r) + 4 * std::size_t(a), flip[r] * h.direction[a][r] * h.spacing[a]);
        putFloat(b, 280 + 16 * std::size_t(r) + 12, flip[r] * h.origin[r]);
    }
    std::memcpy(b.data() + 344, "n+1", 4);
    return b;  // bytes 348..351: no extension
}

// ---- voxel conversions ----

namespace {

// Rounded to nearest, halves away from zero (as quantiseField), then clamped; NaN as 0.
template <typename T>
T roundClamped(double v) {
    if (!(v == v)) return T(0);
    const double lo = double(std::numeric_limits<T>::lowest()), hi = double(std::numeric_limits<T>::max());
    return static_cast<T>(std::clamp(std::round(v), lo, hi));
}

template <typename T>
void store(std::uint8_t* out, std::size_t i, T v) {
    std::memcpy(out + i * sizeof(T), &v, sizeof(T));
}

template <typename S>
double load(const std::uint8_t* in, std::size_t i) {
    S v;
    std::memcpy(&v, in + i * sizeof(S), sizeof(S));
    return static_cast<double>(v);
}

template <typename S>
void convertFrom(const std::uint8_t* in, double slope, double intercept, std::size_t count, VoxelType to,
                 std::uint8_t* out) {
    for (std::size_t i = 0; i < count; ++i) {
        const double v = slope * load<S>(in, i) + intercept;
        switch (to) {
            case VoxelType::UInt8: store(out, i, roundClamped<std::uint8_t>(v)); break;
            case VoxelType::Int8: store(out, i, roundClamped<std::int8_t>(v)); break;
            case VoxelType::UInt16: store(out, i, roundClamped<std::uint16_t>(v)); break;
            case VoxelType::Int16: store(out, i, roundClamped<std::int16_t>(v)); break;
            case VoxelType::UInt32: store(out, i, roundClamped<std::uint32_t>(v)); break;
            case VoxelType::Int32: store(out, i, roundClamped<std::int32_t>(v)); break;
            case VoxelType::Float32: store(out, i, static_cast<float>(v)); break;
            case VoxelType::Float64: store(out, i, v); break;
        }
    }
}

}  // namespace

void quantiseField(const float* values, std::size_t count, VoxelType type, std::uint8_t* out) {
    if (type == VoxelType::Float32) {
        std::memcpy(out, values, count * sizeof(float));
        return;
    }
    // round(clamp(v, 0, 1) * max), in double (exact for a float times 65535), halves away from zero
    const auto quantised = [](float v, double max) {
        const double c = v > 0.0f ? (v < 1.0f ? double(v) : 1.0) : 0.0;  // NaN fails v > 0: 0
        return std::lround(c * max);
    };
    if (type == VoxelType::UInt8) {
        for (std::size_t i = 0; i < count; ++i) out[i] = static_cast<std::uint8_t>(quantised(values[i], 255.0));
        return;
    }
    if (type == VoxelType::UInt16) {
        for (std::size_t i = 0; i < count; ++i) store(out, i, static_cast<std::uint16_t>(quantised(values[i], 65535.0)));
        return;
    }
    throw RuntimeError("quantiseField: the field is exported as float32, uint8 or uint16, not " +
                       std::string(voxelTypeName(type)));
}

void convertVoxels(const std::uint8_t* in, VoxelType from, double slope, double intercept, std::size_t count,
                   VoxelType to, std::uint8_t* out) {
    if (from == to && slope == 1.0 && intercept == 0.0) {
        std::memcpy(out, in, count * voxelBytes(to));
        return;
    }
    switch (from) {
        case VoxelType::UInt8: return convertFrom<std::uint8_t>(in, slope, intercept, count, to, out);
        case VoxelType::Int8: return convertFrom<std::int8_t>(in, slope, intercept, count, to, out);
        case VoxelType::UInt16: return convertFrom<std::uint16_t>(in, slope, intercept, count, to, out);
        case VoxelType::Int16: return convertFrom<std::int16_t>(in, slope, intercept, count, to, out);
        case VoxelType::UInt32: return convertFrom<std::uint32_t>(in, slope, intercept, count, to, out);
        case VoxelType::Int32: return convertFrom<std::int32_t>(in, slope, intercept, count, to, out);
        case VoxelType::Float32: return convertFrom<float>(in, slope, intercept, count, to, out);
        case VoxelType::Float64: return convertFrom<double>(in, slope, intercept, count, to, out);
    }
}

// ---- VolumeWriter ----

VolumeWriter::VolumeWriter(const fs::path& out, ExportFormat format, const ExportHeader& header, std::FILE* main,
                           std::FILE* data)
    : out_(out), format_(format), header_(header), data_(data) {
    if (format == ExportFormat::Nifti || format == ExportFormat::NiftiGzip) {
        const std::vector<std::uint8_t> head = niftiHeader(header, out);
        if (format == ExportFormat::NiftiGzip) {
            // zlib writes through its own descriptor (a duplicate: gzclose closes it, the caller's FILE stays)
            const int fd = ::dup(::fileno(main));
            if (fd < 0) writeFailed(out, errno);
            gzFile gz = gzdopen(fd, "wb1");  // level 1: a streamed export is large, and the field compresses well anyway
            if (gz == nullptr) {
                ::close(fd);
                throw RuntimeError("output " + quotedPath(out) + ": zlib cannot open the stream");
            }
            gzbuffer(gz, 1u << 20);
            gzip_ = gz;
        }
        write(head.data(), head.size());
        return;
    }
    const std::string text = headerText(format, header, exportFiles(out, format).back().filename().string());
    if (std::fwrite(text.data(), 1, text.size(), main) != text.size()) writeFailed(out, errno);
}

VolumeWriter::~VolumeWriter() {
    if (gzip_) gzclose(static_cast<gzFile>(gzip_));  // after a failure: the temporary is removed anyway
}

void VolumeWriter::write(const std::uint8_t* bytes, std::size_t size) {
    if (gzip_) {
        auto* gz = static_cast<gzFile>(gzip_);
        while (size > 0) {
            const unsigned n = static_cast<unsigned>(std::min<std::size_t>(size, 1u << 30));
            if (gzwrite(gz, bytes, n) != int(n)) {
                int err = Z_OK;
                const char* why = gzerror(gz, &err);
                if (err == Z_ERRNO) writeFailed(out_, errno);
                throw RuntimeError("output " + quotedPath(out_) + ": zlib failed: " + (why ? why : "?"));
            }
            bytes += n;
            size -= n;
        }
        return;
    }
    if (size > 0 && std::fwrite(bytes, 1, size, data_) != size) writeFailed(out_, errno);
}

void VolumeWriter::writePlanes(const std::uint8_t* voxels, std::int64_t planes) {
    if (planes < 0 || planes_ + planes > header_.dims[2])
        throw RuntimeError("output " + quotedPath(out_) + ": " + std::to_string(planes_ + planes) + " z-planes for a volume of " +
                           std::to_string(header_.dims[2]));
    const std::size_t per = voxelBytes(header_.type);
    const std::size_t count = std::size_t(header_.dims[0] * header_.dims[1] * planes);
    if (hostIsLittleEndian() || per == 1) {
        write(voxels, count * per);
    } else {
        // swapped a plane at a time, so that a big-endian host needs no copy of the slab
        std::vector<std::uint8_t> plane(std::size_t(header_.dims[0] * header_.dims[1]) * per);
        for (std::int64_t z = 0; z < planes; ++z) {
            std::memcpy(plane.data(), voxels + std::size_t(z) * plane.size(), plane.size());
            swapBytes(plane.data(), plane.size() / per, per);
            write(plane.data(), plane.size());
        }
    }
    planes_ += planes;
}

void VolumeWriter::finish() {
    if (planes_ != header_.dims[2])
        throw RuntimeError("output " + quotedPath(out_) + ": only " + std::to_string(planes_) + " of " +
                           std::to_string(header_.dims[2]) + " z-planes were written");
    if (gzip_) {
        const int done = gzclose(static_cast<gzFile>(gzip_));
        gzip_ = nullptr;
        if (done != Z_OK) {
            if (done == Z_ERRNO) writeFailed(out_, errno);
            throw RuntimeError("output " + quotedPath(out_) + ": zlib failed to end the stream (" + std::to_string(done) + ")");
        }
    }
    // a full disk shows here, before any file of the export is renamed into place
    if (std::fflush(data_) != 0) writeFailed(out_, errno);
}

// ---- a file's volume ----

ExportHeader fileExportHeader(const VolumeHeader& v, ExportFormat format, std::optional<VoxelType> type) {
    ExportHeader h;
    h.dims = v.dims;
    h.spacing = v.spacing;
    h.origin = v.origin;
    h.direction = v.direction;
    h.patient_frame = true;
    const bool rescaled = v.rescale_slope != 1.0 || v.rescale_intercept != 0.0;
    const bool nifti = format == ExportFormat::Nifti || format == ExportFormat::NiftiGzip;
    if (type) {
        h.type = *type;
    } else if (rescaled && !nifti) {
        h.type = VoxelType::Float32;
    } else {
        h.type = v.type;
        h.rescale_slope = v.rescale_slope;
        h.rescale_intercept = v.rescale_intercept;
    }
    return h;
}

void writeFileVolume(const Volume& v, VolumeWriter& writer, const std::function<void(double)>& progress) {
    const VolumeHeader& vh = v.header;
    const ExportHeader& h = writer.header();
    const bool as_stored =
        h.type == vh.type && h.rescale_slope == vh.rescale_slope && h.rescale_intercept == vh.rescale_intercept;
    const std::size_t plane = std::size_t(vh.dims[0] * vh.dims[1]);
    const std::size_t in_bytes = plane * voxelBytes(vh.type), out_bytes = plane * voxelBytes(h.type);
    // 16 MiB of planes at a time: the volume is in memory already, a copy of it need not be
    const std::int64_t chunk = std::max<std::int64_t>(1, std::int64_t((std::size_t(16) << 20) / out_bytes));
    std::vector<std::uint8_t> converted;
    for (std::int64_t z = 0; z < vh.dims[2]; z += chunk) {
        const std::int64_t planes = std::min(chunk, vh.dims[2] - z);
        const std::uint8_t* in = v.voxels.data() + std::size_t(z) * in_bytes;
        if (as_stored) {
            writer.writePlanes(in, planes);
        } else {
            converted.resize(std::size_t(planes) * out_bytes);
            convertVoxels(in, vh.type, vh.rescale_slope, vh.rescale_intercept, std::size_t(planes) * plane, h.type,
                          converted.data());
            writer.writePlanes(converted.data(), planes);
        }
        if (progress) progress(double(z + planes) / double(vh.dims[2]));
    }
}

// ---- the files of an export ----

namespace {

struct ExportFile {
    fs::path path;
    std::size_t output = 0;  // which VolumeOutput
    bool data = false;       // a detached data file (else the output's own file)
};

std::vector<ExportFile> filesOf(const std::vector<VolumeOutput>& outputs) {
    std::vector<ExportFile> files;
    for (std::size_t i = 0; i < outputs.size(); ++i) {
        const auto paths = exportFiles(outputs[i].path, exportFormatFor(outputs[i].path));
        for (std::size_t k = 0; k < paths.size(); ++k) files.push_back({paths[k], i, k > 0});
    }
    return files;
}

// Level `k` of the nest: file k's temporary open, then the levels below it; the innermost runs
// the export. Each level renames its file into place once the levels below have, so files[0]
// (the first output's own file) appears last.
void writeNested(const std::vector<VolumeOutput>& outputs, const std::vector<ExportFile>& files, std::size_t k,
                 std::vector<std::FILE*>& open, const ProduceVolumes& produce) {
    if (k == files.size()) {
        std::vector<std::unique_ptr<VolumeWriter>> writers;
        std::vector<VolumeWriter*> raw;
        std::size_t next = 0;
        for (std::size_t i = 0; i < outputs.size(); ++i) {
            std::FILE* main = open[next];
            std::FILE* data = main;
            if (next + 1 < files.size() && files[next + 1].output == i && files[next + 1].data) data = open[++next];
            ++next;
            writers.push_back(std::make_unique<VolumeWriter>(outputs[i].path, exportFormatFor(outputs[i].path),
                                                             outputs[i].header, main, data));
            raw.push_back(writers.back().get());
        }
        produce(raw);
        for (auto& w : writers) w->finish();
        for (std::FILE* f : open)
            if (std::fflush(f) != 0) writeFailed(files[0].path, errno);
        return;
    }
    const std::string what = files[k].data ? "output data file" : "output";
    writeFileAtomically(files[k].path, what, [&](std::FILE* f, const fs::path&) {
        open.push_back(f);
        writeNested(outputs, files, k + 1, open, produce);
    });
}

}  // namespace

void checkVolumeOutputs(const std::vector<VolumeOutput>& outputs) {
    const std::vector<ExportFile> files = filesOf(outputs);  // refuses unknown extensions first
    for (std::size_t a = 0; a < files.size(); ++a)
        for (std::size_t b = 0; b < a; ++b)
            if (sameOutputFile(files[a].path, files[b].path))
                throw InputError("output " + quotedPath(files[a].path) + ": the same file as " + quotedPath(files[b].path) +
                                 ", which this export also writes");
    for (const ExportFile& f : files) checkCanCreateBeside(f.path, f.data ? "output data file" : "output");
}

void writeVolumes(const std::vector<VolumeOutput>& outputs, const ProduceVolumes& produce) {
    const std::vector<ExportFile> files = filesOf(outputs);
    std::vector<std::FILE*> open;
    writeNested(outputs, files, 0, open, produce);
}

}  // namespace fracvol::volume
