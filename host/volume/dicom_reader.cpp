// A DICOM series through GDCM (the library under ITK's GDCMImageIO). GDCM directly rather than
// GDCMImageIO: GDCMImageIO applies RescaleSlope/Intercept itself and changes the voxel type per
// slice, while we keep the stored values and record the rescale in the header. gdcm::Scanner
// reads only the tags we ask for (it stops before the pixel data), so the series is found, sorted
// and checked before any voxel is read; then each slice is decoded into its place in our buffer.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gdcmImageReader.h>
#include <gdcmScanner.h>
#include <gdcmTrace.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <new>
#include <optional>
#include <string>
#include <vector>

#include "host/common/error.h"
#include "host/volume/readers.h"

namespace fracvol::volume {
namespace {

namespace fs = std::filesystem;

const gdcm::Tag kSeriesUid(0x0020, 0x000e), kPosition(0x0020, 0x0032), kOrientation(0x0020, 0x0037),
    kRows(0x0028, 0x0010), kColumns(0x0028, 0x0011), kPixelSpacing(0x0028, 0x0030), kSamples(0x0028, 0x0002),
    kPhotometric(0x0028, 0x0004), kFrames(0x0028, 0x0008), kBitsAllocated(0x0028, 0x0100),
    kPixelRepresentation(0x0028, 0x0103), kIntercept(0x0028, 0x1052), kSlope(0x0028, 0x1053),
    kModality(0x0008, 0x0060), kSliceThickness(0x0018, 0x0050);

// GDCM warns about private tags it has no dictionary entry for; the user sees only our messages.
void quietGdcmOnce() {
    static const bool quiet = [] {
        gdcm::Trace::WarningOff();
        gdcm::Trace::DebugOff();
        gdcm::Trace::ErrorOff();
        return true;
    }();
    (void)quiet;
}

std::string trimmed(const char* value) {
    std::string s = value ? value : "";
    const auto keep = [](unsigned char c) { return c != ' ' && c != '\0'; };
    s.erase(std::find_if(s.rbegin(), s.rend(), keep).base(), s.end());
    s.erase(s.begin(), std::find_if(s.begin(), s.end(), keep));
    return s;
}

// A DS/IS multi-value ("-250\-250\12"); nullopt when absent or not numbers.
std::optional<std::vector<double>> numbers(const char* value) {
    const std::string s = trimmed(value);
    if (s.empty()) return std::nullopt;
    std::vector<double> out;
    for (std::size_t at = 0; at <= s.size();) {
        std::size_t end = s.find('\\', at);
        if (end == std::string::npos) end = s.size();
        std::string part = trimmed(s.substr(at, end - at).c_str());
        if (!part.empty() && part[0] == '+') part.erase(0, 1);
        double v = 0;
        const auto [p, ec] = std::from_chars(part.data(), part.data() + part.size(), v);
        if (part.empty() || ec != std::errc{} || p != part.data() + part.size() || !std::isfinite(v)) return std::nullopt;
        out.push_back(v);
        at = end + 1;
    }
    return out;
}

double number(const gdcm::Scanner& s, const std::string& file, const gdcm::Tag& tag, double fallback) {
    const auto v = numbers(s.GetValue(file.c_str(), tag));
    return v && v->size() == 1 ? (*v)[0] : fallback;
}

Vec3 cross(const Vec3& a, const Vec3& b) { return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}; }
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

struct Slice {
    std::string file;
    Vec3 position{0, 0, 0};
    double along = 0;  // position . slice normal
    double slope = 1, intercept = 0;
};

std::string name(const std::string& file) { return fs::path(file).filename().string(); }

std::string mm(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g mm", v);
    return buf;
}

VoxelType storedType(const gdcm::Scanner& s, const std::string& file) {
    const double bits = number(s, file, kBitsAllocated, 0);
    const bool is_signed = number(s, file, kPixelRepresentation, 0) == 1;
    if (bits == 8) return is_signed ? VoxelType::Int8 : VoxelType::UInt8;
    if (bits == 16) return is_signed ? VoxelType::Int16 : VoxelType::UInt16;
    if (bits == 32) return is_signed ? VoxelType::Int32 : VoxelType::UInt32;
    throw InputError(file + ": BitsAllocated " + trimmed(s.GetValue(file.c_str(), kBitsAllocated)) +
                     "; fracvol reads 8, 16 and 32-bit DICOM voxels");
}

std::optional<VoxelType> typeOf(const gdcm::PixelFormat& pf) {
    switch (pf.GetScalarType()) {
        case gdcm::PixelFormat::UINT8: return VoxelType::UInt8;
        case gdcm::PixelFormat::INT8: return VoxelType::Int8;
        case gdcm::PixelFormat::UINT16: return VoxelType::UInt16;
        case gdcm::PixelFormat::INT16: return VoxelType::Int16;
        case gdcm::PixelFormat::UINT32: return VoxelType::UInt32;
        case gdcm::PixelFormat::INT32: return VoxelType::Int32;
        case gdcm::PixelFormat::FLOAT32: return VoxelType::Float32;
        case gdcm::PixelFormat::FLOAT64: return VoxelType::Float64;
        default: return std::nullopt;
    }
}

// Decodes one slice (any transfer syntax GDCM knows) into `out`, which holds exactly one slice.
void readSlice(const std::string& file, const VolumeHeader& h, VoxelType stored, std::uint8_t* out, std::size_t bytes) {
    gdcm::ImageReader reader;
    reader.SetFileName(file.c_str());
    if (!reader.Read()) throw InputError(file + ": GDCM cannot read it as a DICOM image");
    const gdcm::Image& image = reader.GetImage();
    const unsigned* d = image.GetDimensions();
    const bool one = image.GetNumberOfDimensions() == 2 || (image.GetNumberOfDimensions() == 3 && d[2] == 1);
    if (!one || d[0] != h.dims[0] || d[1] != h.dims[1])
        throw InputError(file + ": its image is " + std::to_string(d[0]) + " x " + std::to_string(d[1]) +
                         (one ? "" : " x " + std::to_string(d[2])) + ", not one " + std::to_string(h.dims[0]) + " x " +
                         std::to_string(h.dims[1]) + " slice like the rest of the series");
    const auto type = typeOf(image.GetPixelFormat());
    if (!type || *type != stored || image.GetPixelFormat().GetSamplesPerPixel() != 1)
        throw InputError(file + ": pixels of " + image.GetPixelFormat().GetScalarTypeAsString() + " with " +
                         std::to_string(image.GetPixelFormat().GetSamplesPerPixel()) + " samples, not " +
                         std::string(voxelTypeName(stored)) + " like the first slice");
    if (image.GetBufferLength() != bytes)
        throw InputError(file + ": its pixel data decodes to " + std::to_string(image.GetBufferLength()) + " bytes, not " +
                         std::to_string(bytes));
    if (!image.GetBuffer(reinterpret_cast<char*>(out))) throw InputError(file + ": GDCM cannot decode its pixel data");
}

template <typename T>
void rescaleInto(const std::uint8_t* in, std::uint8_t* out, std::size_t count, double slope, double intercept) {
    for (std::size_t i = 0; i < count; ++i) {
        T v;
        std::memcpy(&v, in + i * sizeof(T), sizeof(T));
        const float f = float(slope * double(v) + intercept);
        std::memcpy(out + i * sizeof(float), &f, sizeof(float));
    }
}

void rescaleSlice(VoxelType stored, const std::uint8_t* in, std::uint8_t* out, std::size_t count, const Slice& s) {
    switch (stored) {
        case VoxelType::UInt8: return rescaleInto<std::uint8_t>(in, out, count, s.slope, s.intercept);
        case VoxelType::Int8: return rescaleInto<std::int8_t>(in, out, count, s.slope, s.intercept);
        case VoxelType::UInt16: return rescaleInto<std::uint16_t>(in, out, count, s.slope, s.intercept);
        case VoxelType::Int16: return rescaleInto<std::int16_t>(in, out, count, s.slope, s.intercept);
        case VoxelType::UInt32: return rescaleInto<std::uint32_t>(in, out, count, s.slope, s.intercept);
        case VoxelType::Int32: return rescaleInto<std::int32_t>(in, out, count, s.slope, s.intercept);
        default: return;  // storedType gives integers only
    }
}

std::vector<std::string> regularFiles(const fs::path& dir) {
    std::vector<std::string> files;
    std::error_code ec;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
        if (it->is_regular_file(ec)) files.push_back(it->path().string());
    if (ec) throw InputError(dir.string() + ": cannot list the directory (" + ec.message() + ")");
    std::sort(files.begin(), files.end());
    return files;
}

// The files of the one series in the directory, or of the series `path` (a file) belongs to.
std::vector<std::string> chooseSeries(const fs::path& path, bool is_dir, const std::vector<std::string>& files,
                                      const gdcm::Scanner& scanner) {
    const auto uid = [&](const std::string& f) { return trimmed(scanner.GetValue(f.c_str(), kSeriesUid)); };
    // DICOM images: files GDCM parsed that carry a series UID and image dims (README.md etc. are not)
    std::map<std::string, std::vector<std::string>> series;
    for (const std::string& f : files)
        if (scanner.IsKey(f.c_str()) && !uid(f).empty() && number(scanner, f, kRows, 0) > 0 && number(scanner, f, kColumns, 0) > 0)
            series[uid(f)].push_back(f);
    if (!is_dir) {
        const fs::path self = (path.parent_path().empty() ? fs::path(".") : path.parent_path()) / path.filename();
        const auto f = std::find(files.begin(), files.end(), self.string());
        if (f == files.end() || !series.count(uid(*f)))
            throw InputError(path.string() + ": not a DICOM image file (GDCM finds no image with a SeriesInstanceUID)");
        return series[uid(*f)];
    }
    if (series.empty())
        throw InputError(path.string() + ": no DICOM image files in this directory (" + std::to_string(files.size()) +
                         " files looked at)");
    if (series.size() > 1) {
        std::string list;
        for (const auto& [id, members] : series)
            list += (list.empty() ? "" : ", ") + id + " (" + std::to_string(members.size()) + (members.size() == 1 ? " file)" : " files)");
        throw InputError(path.string() + ": mixed series: " + std::to_string(series.size()) + " series in one directory: " +
                         list + "; give one file of the series wanted, or a directory of one series");
    }
    return series.begin()->second;
}

// One entry per file, after checking that every file is a single greyscale slice like the first.
std::vector<Slice> slicesOf(const std::vector<std::string>& chosen, const gdcm::Scanner& scanner, const VolumeHeader& h,
                            VoxelType stored) {
    const auto text = [&](const std::string& f, const gdcm::Tag& t) { return trimmed(scanner.GetValue(f.c_str(), t)); };
    const std::string& first = chosen.front();
    const auto orientation = numbers(scanner.GetValue(first.c_str(), kOrientation));
    std::vector<Slice> slices;
    for (const std::string& f : chosen) {
        if (number(scanner, f, kFrames, 1) > 1)
            throw InputError(f + ": a multi-frame DICOM file (" + text(f, kFrames) + " frames); fracvol reads series of single-frame files");
        const std::string photometric = text(f, kPhotometric);
        if (number(scanner, f, kSamples, 1) != 1 || (!photometric.empty() && photometric.rfind("MONOCHROME", 0) != 0))
            throw InputError(f + ": " + photometric + " pixels with " + text(f, kSamples) +
                             " samples; fracvol reads greyscale (MONOCHROME1/2) DICOM only");
        if (number(scanner, f, kColumns, 0) != double(h.dims[0]) || number(scanner, f, kRows, 0) != double(h.dims[1]) ||
            storedType(scanner, f) != stored)
            throw InputError(f + ": its slice is " + text(f, kColumns) + " x " + text(f, kRows) + " " +
                             std::string(voxelTypeName(storedType(scanner, f))) + ", unlike " + name(first) + " (" +
                             std::to_string(h.dims[0]) + " x " + std::to_string(h.dims[1]) + " " +
                             std::string(voxelTypeName(stored)) + ")");
        Slice s;
        s.file = f;
        s.slope = number(scanner, f, kSlope, 1);
        s.intercept = number(scanner, f, kIntercept, 0);
        const auto o = numbers(scanner.GetValue(f.c_str(), kOrientation));
        const auto p = numbers(scanner.GetValue(f.c_str(), kPosition));
        const bool placed = o && o->size() == 6 && p && p->size() == 3;
        if (chosen.size() > 1 && !placed)
            throw InputError(f + ": no valid ImagePositionPatient/ImageOrientationPatient, so the slices cannot be ordered");
        if (placed && orientation && orientation->size() == 6)
            for (int i = 0; i < 6; ++i)
                if (std::abs((*o)[i] - (*orientation)[i]) > 1e-4)
                    throw InputError(f + ": its ImageOrientationPatient differs from " + name(first) + "'s: the slices are not one stack");
        if (placed) s.position = {(*p)[0], (*p)[1], (*p)[2]};
        slices.push_back(s);
    }
    return slices;
}

// Sorts the slices along the normal and returns their spacing, after checking that they are one
// evenly spaced stack: no duplicate positions, no gap (a missing file), no sideways shift.
double orderSlices(std::vector<Slice>& slices, const Vec3& normal, const fs::path& path) {
    for (Slice& s : slices) s.along = dot(s.position, normal);
    std::sort(slices.begin(), slices.end(), [](const Slice& a, const Slice& b) { return a.along < b.along; });
    if (slices.size() < 2) return 0;
    double smallest = slices[1].along - slices[0].along;
    for (std::size_t i = 1; i < slices.size(); ++i) {
        const double d = slices[i].along - slices[i - 1].along;
        if (d < 1e-3)
            throw InputError(path.string() + ": duplicate slices: " + name(slices[i - 1].file) + " and " + name(slices[i].file) +
                             " are both at " + mm(slices[i].along) + " along the slice normal");
        smallest = std::min(smallest, d);
    }
    for (std::size_t i = 1; i < slices.size(); ++i) {
        const double d = slices[i].along - slices[i - 1].along;
        if (d > smallest * 1.01 + 1e-4)
            throw InputError(path.string() + ": uneven slice spacing, a missing slice? " + name(slices[i - 1].file) + " (at " +
                             mm(slices[i - 1].along) + ") and " + name(slices[i].file) + " (at " + mm(slices[i].along) +
                             ") are " + mm(d) + " apart, the closest slices " + mm(smallest));
    }
    const double step = (slices.back().along - slices.front().along) / double(slices.size() - 1);
    for (const Slice& s : slices) {
        const double t = s.along - slices.front().along;
        Vec3 off{};
        for (int a = 0; a < 3; ++a) off[a] = s.position[a] - slices.front().position[a] - t * normal[a];
        if (std::sqrt(dot(off, off)) > 0.01 * step + 1e-3)
            throw InputError(s.file + ": the slice is " + mm(std::sqrt(dot(off, off))) +
                             " off the stack's axis (a tilted gantry?); fracvol reads stacks along the slice normal only");
    }
    return step;
}

// Debian's GDCM is built with assertions, and its reader of the File Meta Information (group
// 0002) asserts, killing the process, where it should fail: at the end of the file, on a 32-bit
// length it cannot read, on a sequence or an undefined length, on a value past the end (found by
// tests/fuzz/dicom_fuzz). So each file's group 0002 is walked here first, as GDCM will walk it
// (explicit VR little-endian after the preamble, or implicit without one), and a file GDCM would
// stumble on is refused. A file without group 0002 at its start is left to GDCM, which refuses it.
void checkFileMetaInformation(const std::string& file) {
    std::FILE* f = std::fopen(file.c_str(), "rb");
    if (!f) return;  // the scanner reports what it cannot open
    std::vector<std::uint8_t> head(1 << 16);
    const std::size_t n = std::fread(head.data(), 1, head.size(), f);
    std::fseek(f, 0, SEEK_END);
    const long file_size = std::ftell(f);
    std::fclose(f);
    head.resize(n);
    const auto u16 = [&](std::size_t at) { return std::uint32_t(head[at]) | std::uint32_t(head[at + 1]) << 8; };
    const auto u32 = [&](std::size_t at) { return u16(at) | u16(at + 2) << 16; };
    const bool preamble = n >= 132 && std::memcmp(head.data() + 128, "DICM", 4) == 0;
    std::size_t at = preamble ? 132 : 0;
    if (!preamble && (n < 4 || u16(0) != 0x0002)) return;
    const auto bad = [&](const std::string& what) {
        throw InputError(file + ": a broken DICOM file meta information header (group 0002): " + what);
    };
    static constexpr const char* kVrs[] = {"AE", "AS", "AT", "CS", "DA", "DS", "DT", "FL", "FD", "IS", "LO", "LT", "OB",
                                           "OD", "OF", "OL", "OV", "OW", "PN", "SH", "SL", "SQ", "SS", "ST", "SV", "TM",
                                           "UC", "UI", "UL", "UN", "UR", "US", "UT", "UV"};
    const auto vrAt = [&](std::size_t p) -> const char* {
        for (const char* vr : kVrs)
            if (head[p] == std::uint8_t(vr[0]) && head[p + 1] == std::uint8_t(vr[1])) return vr;
        return nullptr;
    };
    // explicit VR unless the first element's VR is not one (GDCM's ReadCompat reads it implicit)
    const bool explicit_vr = preamble || (n >= 6 && vrAt(4));
    for (int elements = 0;; ++elements) {
        if (at + 4 > std::size_t(file_size)) bad("the file ends inside it");
        if (at + 4 > n) bad("longer than the first 64 KiB");
        if (u16(at) != 0x0002) return;  // the dataset begins
        std::uint64_t length = 0;
        std::size_t value = 0;
        if (explicit_vr) {
            if (at + 6 > n) bad("the file ends inside an element");
            const char* vr = vrAt(at + 4);
            if (!vr) bad("an element with no valid value representation");  // GDCM would read on with a guessed length
            const std::string v(vr);
            if (v == "SQ") bad("a sequence in group 0002");
            const bool long_length = v == "OB" || v == "OD" || v == "OF" || v == "OL" || v == "OV" || v == "OW" ||
                                     v == "UC" || v == "UN" || v == "UR" || v == "UT" || v == "SV" || v == "UV";
            if (long_length) {
                if (at + 12 > n) bad("the file ends inside an element's length");
                length = u32(at + 8);
                value = at + 12;
            } else {
                length = u16(at + 6);
                value = at + 8;
            }
        } else {
            if (at + 8 > n) bad("the file ends inside an element");
            length = u32(at + 4);
            value = at + 8;
        }
        if (length == 0xffffffffu) bad("an element of undefined length");
        if (value + length > std::uint64_t(file_size)) bad("an element runs past the end of the file");
        at = value + std::size_t(length);
        if (elements > 4096) bad("more than 4096 elements");
    }
}

// Debian's GDCM asserts on more malformed input than the meta header (checkFileMetaInformation):
// the fuzzer found its ReadCompat asserting on a stream gone bad, and an assertion ends the
// process. So every file is first parsed (the tags the scan reads, then the whole file with
// its pixels) in a child process, which reports each file's index before it starts on it; a
// child killed by a signal names the file GDCM could not survive, as an InputError, and the
// parent never parses that file. It costs a second parse of each file, which is read from the
// page cache; nothing of the child's is kept.
void parseInChild(const std::vector<std::string>& files, const std::vector<gdcm::Tag>& tags) {
    int fds[2];
    if (::pipe(fds) != 0) return;  // no isolation possible: parse in this process, as without it
    const pid_t pid = ::fork();
    if (pid < 0) {
        ::close(fds[0]);
        ::close(fds[1]);
        return;
    }
    if (pid == 0) {
        ::close(fds[0]);
        // the child dies of what GDCM does to it, reported by the parent alone: handlers it
        // inherited (a fuzzer's, a sanitizer's) would report it as a crash of their own
        for (int sig : {SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL}) std::signal(sig, SIG_DFL);
        for (std::size_t i = 0; i < files.size(); ++i) {
            const std::uint32_t index = std::uint32_t(i);
            if (::write(fds[1], &index, sizeof index) != sizeof index) ::_exit(0);
            try {
                gdcm::Scanner scanner;
                for (const gdcm::Tag& t : tags) scanner.AddTag(t);
                scanner.Scan({files[i]});
                if (scanner.IsKey(files[i].c_str())) {
                    gdcm::ImageReader reader;
                    reader.SetFileName(files[i].c_str());
                    if (reader.Read()) {
                        const gdcm::Image& image = reader.GetImage();
                        const unsigned long long length = image.GetBufferLength();
                        if (length > 0 && length < (1ull << 31)) {
                            std::vector<char> pixels(static_cast<std::size_t>(length));
                            image.GetBuffer(pixels.data());
                        }
                    }
                }
            } catch (...) {
                // exceptions are the parent's to report, from its own parse
            }
        }
        ::_exit(0);
    }
    ::close(fds[1]);
    std::uint32_t index = 0, last = 0;
    bool any = false;
    while (::read(fds[0], &index, sizeof index) == sizeof index) {
        last = index;
        any = true;
    }
    ::close(fds[0]);
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    // killed by a signal (an assertion's abort), or ended by a handler of one (a sanitizer's)
    const bool failed = WIFSIGNALED(status) || (WIFEXITED(status) && WEXITSTATUS(status) != 0);
    if (failed && any && last < files.size())
        throw InputError(files[last] + ": not a DICOM file fracvol can read: GDCM, the DICOM library, ended on it (" +
                         (WIFSIGNALED(status) ? std::string(::strsignal(WTERMSIG(status)))
                                              : "exit code " + std::to_string(WEXITSTATUS(status))) +
                         ")");
}

// GDCM allocates what a corrupt 32-bit length claims before it finds the data missing (an
// 814-byte file took 3.5 GB and 25 s in tests/fuzz/dicom_fuzz): while it parses, the process's
// address space is held to what it uses now plus `extra`, so such an allocation fails at once
// (std::bad_alloc, refused as bad input). What is mapped already (AddressSanitizer's shadow
// memory too) is counted in, so the bound holds only what comes next.
class AddressSpaceBound {
public:
    explicit AddressSpaceBound(std::uint64_t extra) {
        std::FILE* f = std::fopen("/proc/self/statm", "r");
        unsigned long long pages = 0;
        const bool read = f && std::fscanf(f, "%llu", &pages) == 1;
        if (f) std::fclose(f);
        if (!read || ::getrlimit(RLIMIT_AS, &old_) != 0) return;
        const rlim_t want = rlim_t(pages * std::uint64_t(::sysconf(_SC_PAGESIZE)) + extra);
        if (old_.rlim_cur != RLIM_INFINITY && old_.rlim_cur <= want) return;
        const rlimit bound{want, old_.rlim_max};
        set_ = ::setrlimit(RLIMIT_AS, &bound) == 0;
    }
    ~AddressSpaceBound() {
        if (set_) ::setrlimit(RLIMIT_AS, &old_);
    }
    AddressSpaceBound(const AddressSpaceBound&) = delete;
    AddressSpaceBound& operator=(const AddressSpaceBound&) = delete;

private:
    rlimit old_{};
    bool set_ = false;
};

// What parsing one of these files may take: its size many times over (decoded pixels, copies)
// and a margin.
std::uint64_t parseMemory(const std::vector<std::string>& files) {
    std::uint64_t largest = 0;
    for (const std::string& file : files) {
        std::error_code ec;
        const auto size = fs::file_size(file, ec);
        if (!ec) largest = std::max<std::uint64_t>(largest, size);
    }
    return (std::uint64_t(512) << 20) + 32 * largest;
}

Volume readSeries(const fs::path& path, const ReadLimits& limits) {
    std::error_code ec;
    if (!fs::exists(path, ec)) throw InputError(path.string() + ": no such file or directory");
    const bool is_dir = fs::is_directory(path, ec);
    const std::vector<std::string> files =
        regularFiles(is_dir ? path : path.parent_path().empty() ? fs::path(".") : path.parent_path());
    gdcm::Scanner scanner;
    for (const gdcm::Tag& t : {kSeriesUid, kPosition, kOrientation, kRows, kColumns, kPixelSpacing, kSamples,
                               kPhotometric, kFrames, kBitsAllocated, kPixelRepresentation, kIntercept, kSlope,
                               kModality, kSliceThickness})
        scanner.AddTag(t);
    for (const std::string& file : files) checkFileMetaInformation(file);
    const std::uint64_t parse_memory = parseMemory(files);
    {
        const AddressSpaceBound bound(parse_memory);  // the child inherits it
        parseInChild(files, {kSeriesUid, kPosition, kOrientation, kRows, kColumns, kPixelSpacing, kSamples,
                             kPhotometric, kFrames, kBitsAllocated, kPixelRepresentation, kIntercept, kSlope,
                             kModality, kSliceThickness});
        scanner.Scan(files);
    }
    const std::vector<std::string> chosen = chooseSeries(path, is_dir, files, scanner);
    const std::string& first = chosen.front();

    VolumeHeader h;
    h.dims = {std::int64_t(number(scanner, first, kColumns, 0)), std::int64_t(number(scanner, first, kRows, 0)),
              std::int64_t(chosen.size())};
    const VoxelType stored = storedType(scanner, first);
    std::vector<Slice> slices = slicesOf(chosen, scanner, h, stored);
    Vec3 row{1, 0, 0}, col{0, 1, 0};
    if (const auto o = numbers(scanner.GetValue(first.c_str(), kOrientation)); o && o->size() == 6) {
        row = {(*o)[0], (*o)[1], (*o)[2]};
        col = {(*o)[3], (*o)[4], (*o)[5]};
        if (std::abs(std::sqrt(dot(row, row)) - 1) > 1e-3 || std::abs(std::sqrt(dot(col, col)) - 1) > 1e-3 || std::abs(dot(row, col)) > 1e-3)
            throw InputError(first + ": ImageOrientationPatient is not two orthogonal unit vectors");
    }
    const Vec3 normal = cross(row, col);
    const double step = orderSlices(slices, normal, path);

    const auto spacing = numbers(scanner.GetValue(first.c_str(), kPixelSpacing));
    h.spacing_known = spacing && spacing->size() == 2 && (*spacing)[0] > 0 && (*spacing)[1] > 0;
    // PixelSpacing is (between rows, between columns): y first; z from the positions, not SliceThickness
    h.spacing = {h.spacing_known ? (*spacing)[1] : 1.0, h.spacing_known ? (*spacing)[0] : 1.0,
                 slices.size() > 1 ? step : number(scanner, first, kSliceThickness, 1)};
    if (!(h.spacing[2] > 0)) h.spacing[2] = 1;
    h.origin = slices.front().position;
    h.direction = {row, col, normal};
    h.modality = trimmed(scanner.GetValue(first.c_str(), kModality));
    if (h.modality == "CT") h.units = "HU";
    const bool uniform = std::all_of(slices.begin(), slices.end(), [&](const Slice& s) {
        return s.slope == slices.front().slope && s.intercept == slices.front().intercept;
    });
    h.type = uniform ? stored : VoxelType::Float32;
    h.rescale_slope = uniform ? slices.front().slope : 1.0;
    h.rescale_intercept = uniform ? slices.front().intercept : 0.0;
    h.format = "DICOM series (" + std::to_string(slices.size()) + (slices.size() == 1 ? " file" : " files") +
               (h.modality.empty() ? "" : ", " + h.modality) + (uniform ? "" : ", per-slice rescale applied as float32") + ")";
    for (const Slice& s : slices) h.files.push_back(s.file);

    Volume v = allocateVolume(std::move(h), path, limits);
    const std::size_t count = std::size_t(v.header.dims[0] * v.header.dims[1]);
    const std::size_t stored_bytes = count * voxelBytes(stored);
    std::vector<std::uint8_t> scratch(uniform ? 0 : stored_bytes);
    const AddressSpaceBound bound(parse_memory);  // the volume is allocated: GDCM's decoding bounded
    for (std::size_t i = 0; i < slices.size(); ++i) {
        if (uniform) {
            readSlice(slices[i].file, v.header, stored, v.voxels.data() + i * stored_bytes, stored_bytes);
        } else {
            readSlice(slices[i].file, v.header, stored, scratch.data(), stored_bytes);
            rescaleSlice(stored, scratch.data(), v.voxels.data() + i * count * sizeof(float), count, slices[i]);
        }
    }
    return v;
}

}  // namespace

Volume readDicomSeries(const fs::path& path, const ReadLimits& limits) {
    quietGdcmOnce();
    try {
        return readSeries(path, limits);
    } catch (const InputError&) {
        throw;
    } catch (const RuntimeError&) {
        throw;
    } catch (const std::bad_alloc&) {
        throw InputError(path.string() + ": out of memory while reading the DICOM series");
    } catch (const std::exception& e) {
        throw InputError(path.string() + ": GDCM failed: " + e.what());
    }
}

}  // namespace fracvol::volume
