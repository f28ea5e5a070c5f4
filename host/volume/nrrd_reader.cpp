// NRRD, hand-written: ITK's NrrdIO refuses headers that give both `space` and `spacings` (the
// shared headsq data), which are harmless. The header is parsed into fields first, then checked
// and interpreted as a whole, then every data file is checked before the volume is allocated.
// Reference: https://teem.sourceforge.net/nrrd/format.html
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "host/common/error.h"
#include "host/common/host_memory.h"
#include "host/volume/file_bytes.h"
#include "host/volume/readers.h"

namespace fracvol::volume {
namespace {

namespace fs = std::filesystem;

constexpr std::uint64_t kMaxHeaderBytes = 16u << 20;  // a LIST of many thousand file names fits

[[noreturn]] void fail(const fs::path& path, const std::string& what) { throw InputError(path.string() + ": " + what); }

bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f'; }

std::string_view trim(std::string_view s) {
    while (!s.empty() && isSpace(s.front())) s.remove_prefix(1);
    while (!s.empty() && isSpace(s.back())) s.remove_suffix(1);
    return s;
}

std::string lower(std::string_view s) {
    std::string out(s);
    std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return out;
}

std::vector<std::string_view> words(std::string_view s) {
    std::vector<std::string_view> out;
    while (true) {
        s = trim(s);
        if (s.empty()) return out;
        std::size_t n = 0;
        while (n < s.size() && !isSpace(s[n])) ++n;
        out.push_back(s.substr(0, n));
        s.remove_prefix(n);
    }
}

std::optional<std::int64_t> wholeNumber(std::string_view s) {
    if (!s.empty() && s.front() == '+') s.remove_prefix(1);
    std::int64_t v = 0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (s.empty() || ec != std::errc() || end != s.data() + s.size()) return std::nullopt;
    return v;
}

// Any double from_chars reads whole, "nan" and "inf" included (the callers decide).
std::optional<double> realNumber(std::string_view s) {
    if (!s.empty() && s.front() == '+') s.remove_prefix(1);
    double v = 0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (s.empty() || ec != std::errc() || end != s.data() + s.size()) return std::nullopt;
    return v;
}

std::string shown(std::string_view s) {
    constexpr std::size_t kMax = 80;  // a runaway value stays readable
    return "\"" + std::string(s.substr(0, kMax)) + (s.size() > kMax ? "...\"" : "\"");
}

// ---- the header text ----

struct HeaderText {
    std::string text;               // from the magic line to the blank line (or the end of the file)
    std::uint64_t data_offset = 0;  // the first byte after the blank line: where attached data starts
};

// Where the header ends in `bytes` (the byte after the blank line), nullopt when no blank line is
// complete in it.
std::optional<std::size_t> headerEnd(std::string_view bytes) {
    std::size_t line_start = 0;
    bool first = true;
    while (true) {
        const std::size_t nl = bytes.find('\n', line_start);
        if (nl == std::string_view::npos) return std::nullopt;
        std::string_view line = bytes.substr(line_start, nl - line_start);
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        if (line.empty() && !first) return nl + 1;
        first = false;
        line_start = nl + 1;
    }
}

HeaderText readHeaderText(const fs::path& path) {
    const std::uint64_t size = fileSize(path);
    std::uint64_t want = std::min<std::uint64_t>(size, 64u << 10);
    std::string bytes;
    while (true) {
        bytes.resize(static_cast<std::size_t>(want));
        if (want) readFileRange(path, 0, reinterpret_cast<std::uint8_t*>(bytes.data()), want);
        if (bytes.size() < 4 || bytes.compare(0, 4, "NRRD") != 0)
            fail(path, "not a NRRD file (it does not begin with the magic NRRD0001 ... NRRD0005)");
        if (const auto end = headerEnd(bytes)) {
            bytes.resize(*end);
            return {std::move(bytes), *end};
        }
        if (want == size) return {std::move(bytes), size};  // no blank line: a detached header ends with the file
        if (want >= kMaxHeaderBytes)
            fail(path, "no blank line ends the header in its first " + std::to_string(kMaxHeaderBytes >> 20) +
                           " MiB (is it a NRRD file?)");
        want = std::min<std::uint64_t>({size, want * 4, kMaxHeaderBytes});
    }
}

// ---- the fields ----

struct Field {
    std::string value;
    int line = 0;  // 1-based, for messages
};

struct NrrdFields {
    int version = 0;
    std::map<std::string, Field> fields;    // the ones the reader uses, by their canonical name
    std::vector<std::string> listed_files;  // after `data file: LIST`
};

// Canonical names (spaces removed, lower case) of the fields the reader interprets; everything else
// is accepted and ignored, as the format asks of readers.
bool isUsedField(std::string_view name) {
    static constexpr std::string_view kUsed[] = {
        "type",           "encoding",        "endian",      "dimension", "sizes",    "spacings", "space",
        "spacedimension", "spacedirections", "spaceorigin", "lineskip",  "byteskip", "datafile"};
    return std::find(std::begin(kUsed), std::end(kUsed), name) != std::end(kUsed);
}

NrrdFields parseFields(const fs::path& path, std::string_view text) {
    NrrdFields out;
    int line_number = 0;
    bool listing = false;
    while (!text.empty()) {
        const std::size_t nl = text.find('\n');
        std::string_view line = text.substr(0, nl);
        text.remove_prefix(nl == std::string_view::npos ? text.size() : nl + 1);
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        ++line_number;
        if (line_number == 1) {
            const std::string_view magic = trim(line);
            if (magic.size() != 8 || magic.substr(0, 7) != "NRRD000" || magic[7] < '1' || magic[7] > '9')
                fail(path, "not a NRRD file (the first line is " + shown(magic) + ", not NRRD0001 ... NRRD0005)");
            out.version = magic[7] - '0';
            if (out.version > 5)
                fail(path, "NRRD version " + std::string(magic) + " is newer than the NRRD0005 this reader knows");
            continue;
        }
        if (line.empty()) break;           // the blank line ends the header
        if (trim(line).empty()) continue;  // white space alone is no field
        if (line.find('\0') != std::string_view::npos)
            fail(path, "header line " + std::to_string(line_number) + " holds a NUL byte");
        if (listing) {  // every line after `data file: LIST` names a data file
            out.listed_files.emplace_back(trim(line));
            continue;
        }
        if (line.front() == '#') continue;
        const std::size_t colon = line.find(':');
        if (colon == std::string_view::npos)
            fail(path, "header line " + std::to_string(line_number) + " " + shown(line) +
                           " is neither a field (NAME: VALUE), a key/value pair (KEY:=VALUE) nor a comment (#)");
        if (colon + 1 < line.size() && line[colon + 1] == '=') continue;  // key:=value, not ours to interpret
        std::string name;
        for (char c : line.substr(0, colon))
            if (!isSpace(c)) name += char(std::tolower(static_cast<unsigned char>(c)));
        if (!isUsedField(name)) continue;
        const std::string_view value = trim(line.substr(colon + 1));
        if (out.fields.count(name))
            fail(path, "header line " + std::to_string(line_number) + ": the field " +
                           shown(trim(line.substr(0, colon))) + " is given twice (first on line " +
                           std::to_string(out.fields[name].line) + ")");
        out.fields[name] = Field{std::string(value), line_number};
        if (name == "datafile" && !value.empty()) {
            const auto w = words(value);
            listing = w[0] == "LIST";
        }
    }
    if (out.version == 0) fail(path, "not a NRRD file (it is empty)");
    return out;
}

// ---- interpreting the fields ----

struct TypeSpelling {
    std::string_view name;
    std::optional<VoxelType> type;  // nullopt: a NRRD type this reader refuses
};

// Every spelling NRRD allows (format.html, "type:"), and the names of voxelTypeName.
constexpr TypeSpelling kTypeSpellings[] = {
    {"signed char", VoxelType::Int8},
    {"int8", VoxelType::Int8},
    {"int8_t", VoxelType::Int8},
    {"uchar", VoxelType::UInt8},
    {"unsigned char", VoxelType::UInt8},
    {"uint8", VoxelType::UInt8},
    {"uint8_t", VoxelType::UInt8},
    {"short", VoxelType::Int16},
    {"short int", VoxelType::Int16},
    {"signed short", VoxelType::Int16},
    {"signed short int", VoxelType::Int16},
    {"int16", VoxelType::Int16},
    {"int16_t", VoxelType::Int16},
    {"ushort", VoxelType::UInt16},
    {"unsigned short", VoxelType::UInt16},
    {"unsigned short int", VoxelType::UInt16},
    {"uint16", VoxelType::UInt16},
    {"uint16_t", VoxelType::UInt16},
    {"int", VoxelType::Int32},
    {"signed int", VoxelType::Int32},
    {"int32", VoxelType::Int32},
    {"int32_t", VoxelType::Int32},
    {"uint", VoxelType::UInt32},
    {"unsigned int", VoxelType::UInt32},
    {"uint32", VoxelType::UInt32},
    {"uint32_t", VoxelType::UInt32},
    {"float", VoxelType::Float32},
    {"float32", VoxelType::Float32},
    {"double", VoxelType::Float64},
    {"float64", VoxelType::Float64},
    {"longlong", std::nullopt},
    {"long long", std::nullopt},
    {"long long int", std::nullopt},
    {"signed long long", std::nullopt},
    {"signed long long int", std::nullopt},
    {"int64", std::nullopt},
    {"int64_t", std::nullopt},
    {"ulonglong", std::nullopt},
    {"unsigned long long", std::nullopt},
    {"unsigned long long int", std::nullopt},
    {"uint64", std::nullopt},
    {"uint64_t", std::nullopt},
    {"block", std::nullopt},
};

VoxelType parseType(const fs::path& path, std::string_view value) {
    std::string spelled;  // words joined by one space: "unsigned   short" is "unsigned short"
    for (std::string_view w : words(value)) spelled += (spelled.empty() ? "" : " ") + lower(w);
    for (const TypeSpelling& t : kTypeSpellings) {
        if (t.name != spelled) continue;
        if (!t.type)
            fail(path, "type " + shown(value) +
                           " is not supported (voxels must be 8, 16 or 32-bit integers, float or double)");
        return *t.type;
    }
    fail(path, "type " + shown(value) + " is not a NRRD type");
}

enum class Encoding { Raw, Gzip, Ascii };

Encoding parseEncoding(const fs::path& path, std::string_view value) {
    const std::string e = lower(value);
    if (e == "raw") return Encoding::Raw;
    if (e == "gzip" || e == "gz") return Encoding::Gzip;
    if (e == "ascii" || e == "text" || e == "txt") return Encoding::Ascii;
    if (e == "hex" || e == "bzip2" || e == "bz2")
        fail(path, "encoding " + shown(value) + " is not supported (raw, gzip and ascii are); convert it, e.g. " +
                       "unu save -e gzip");
    fail(path, "encoding " + shown(value) + " is not a NRRD encoding");
}

// What `space:` says about the world frame.
enum class Space { None, Lps, Ras, Las, Other3D, LeftHanded3D };

Space parseSpace(const fs::path& path, std::string_view value) {
    const std::string s = lower(value);
    if (s == "left-posterior-superior" || s == "lps") return Space::Lps;
    if (s == "right-anterior-superior" || s == "ras") return Space::Ras;
    if (s == "left-anterior-superior" || s == "las") return Space::Las;
    if (s == "scanner-xyz" || s == "3d-right-handed") return Space::Other3D;
    if (s == "3d-left-handed") return Space::LeftHanded3D;
    if (s == "right-anterior-superior-time" || s == "rast" || s == "left-anterior-superior-time" || s == "last" ||
        s == "left-posterior-superior-time" || s == "lpst" || s == "scanner-xyz-time" || s == "3d-right-handed-time" ||
        s == "3d-left-handed-time")
        fail(path, "space " + shown(value) + " has a time axis: only 3D volumes are read");
    fail(path, "space " + shown(value) + " is not a NRRD space");
}

// "(x,y,z)", nullopt for "none".
std::optional<Vec3> parseVector(const fs::path& path, std::string_view field, std::string_view text) {
    text = trim(text);
    if (text == "none") return std::nullopt;
    const std::string bad = std::string(field) + ": " + shown(text) + " is not a vector (x,y,z) of 3 finite numbers";
    if (text.size() < 2 || text.front() != '(' || text.back() != ')') fail(path, bad);
    text = text.substr(1, text.size() - 2);
    Vec3 v{};
    for (std::size_t i = 0; i < 3; ++i) {
        const std::size_t comma = text.find(',');
        if ((i < 2) != (comma != std::string_view::npos)) fail(path, bad);
        const auto x = realNumber(trim(text.substr(0, comma)));
        if (!x || !std::isfinite(*x)) fail(path, bad);
        v[i] = *x;
        if (i < 2) text.remove_prefix(comma + 1);
    }
    return v;
}

// The vectors of `space directions`: "(..) (..) none", split at the closing parentheses.
std::vector<std::optional<Vec3>> parseDirections(const fs::path& path, std::string_view text) {
    std::vector<std::optional<Vec3>> out;
    while (!(text = trim(text)).empty()) {
        std::size_t n = 0;
        if (text.front() == '(') {
            n = text.find(')');
            if (n == std::string_view::npos) fail(path, "space directions: " + shown(text) + " misses a ')'");
            ++n;
        } else {
            while (n < text.size() && !isSpace(text[n])) ++n;
        }
        out.push_back(parseVector(path, "space directions", text.substr(0, n)));
        text.remove_prefix(n);
    }
    return out;
}

const Field* find(const NrrdFields& f, const std::string& name) {
    const auto it = f.fields.find(name);
    return it == f.fields.end() ? nullptr : &it->second;
}

const Field& require(const fs::path& path, const NrrdFields& f, const std::string& name, std::string_view spelled) {
    if (const Field* field = find(f, name)) return *field;
    fail(path, "the header has no " + std::string(spelled) + ": field, which NRRD requires");
}

std::int64_t parseSkip(const fs::path& path, const NrrdFields& f, const std::string& name, std::string_view spelled,
                       std::int64_t min) {
    const Field* field = find(f, name);
    if (!field) return 0;
    const auto v = wholeNumber(field->value);
    if (!v || *v < min)
        fail(path, std::string(spelled) + ": " + shown(field->value) + " is not a whole number" +
                       (min < 0 ? " >= -1" : " >= 0"));
    return *v;
}

// ---- data files ----

// One printf conversion (%d, %i, %u with flags and width) in `pattern`, expanded for `n`.
std::string formatFileName(const fs::path& path, std::string_view pattern, std::int64_t n) {
    const std::string bad =
        "data file: the pattern " + shown(pattern) + " needs exactly one %d (or %i, %u, e.g. %03d) conversion";
    std::string out;
    int conversions = 0;
    for (std::size_t i = 0; i < pattern.size(); ++i) {
        if (pattern[i] != '%') {
            out += pattern[i];
            continue;
        }
        if (++i < pattern.size() && pattern[i] == '%') {
            out += '%';
            continue;
        }
        bool left = false, zero = false, plus = false, space = false;
        for (; i < pattern.size() && std::strchr("-0+ ", pattern[i]); ++i) {
            left |= pattern[i] == '-';
            zero |= pattern[i] == '0';
            plus |= pattern[i] == '+';
            space |= pattern[i] == ' ';
        }
        std::size_t width = 0;
        for (; i < pattern.size() && std::isdigit(static_cast<unsigned char>(pattern[i])); ++i) {
            width = width * 10 + std::size_t(pattern[i] - '0');
            if (width > 64) fail(path, "data file: the pattern " + shown(pattern) + " has a field width over 64");
        }
        if (i >= pattern.size() || !std::strchr("diu", pattern[i])) fail(path, bad);
        if (pattern[i] == 'u' && n < 0)
            fail(path, "data file: the pattern " + shown(pattern) + " prints " + std::to_string(n) + " unsigned");
        ++conversions;
        std::string digits = std::to_string(n < 0 ? -n : n);  // |n| < 2^31: no overflow
        const std::string sign = n < 0 ? "-" : plus ? "+" : space ? " " : "";
        std::string number;
        if (zero && !left && digits.size() + sign.size() < width)
            number = sign + std::string(width - digits.size() - sign.size(), '0') + digits;
        else
            number = sign + digits;
        if (number.size() < width)
            number = left ? number + std::string(width - number.size(), ' ')
                          : std::string(width - number.size(), ' ') + number;
        out += number;
    }
    if (conversions != 1) fail(path, bad);
    return out;
}

struct DataFiles {
    std::vector<fs::path> files;
    bool attached = false;  // the voxels follow the header in `path` itself
    std::uint64_t attached_offset = 0;
};

fs::path besideHeader(const fs::path& header, std::string_view name) {
    const fs::path p(name);
    // "./tooth.raw" is named "tooth.raw"; the header's own path is kept as given
    return p.is_absolute() ? p.lexically_normal() : header.parent_path() / p.lexically_normal();
}

// The files `data file:` names, checked against the number the sizes need (one per slab of the
// first `subdim` axes; subdim defaults to dimension - 1 for LIST and patterns).
DataFiles listDataFiles(const fs::path& path, const NrrdFields& f, const HeaderText& header,
                        const std::vector<std::int64_t>& sizes, std::uint64_t& bytes_per_file,
                        std::uint64_t voxel_bytes) {
    DataFiles out;
    const Field* field = find(f, "datafile");
    if (!field) {
        out.attached = true;
        out.attached_offset = header.data_offset;
        out.files = {path};
        bytes_per_file = voxel_bytes;
        for (std::int64_t s : sizes) bytes_per_file *= std::uint64_t(s);
        return out;
    }
    const auto w = words(field->value);
    if (w.empty()) fail(path, "data file: no file named");
    const std::size_t dim = sizes.size();
    std::size_t subdim = dim;
    const auto parseSubdim = [&](std::string_view text) {
        const auto s = wholeNumber(text);
        if (!s || *s < 1 || *s > std::int64_t(dim))
            fail(path, "data file: the file dimension " + shown(text) + " is not between 1 and " + std::to_string(dim));
        return std::size_t(*s);
    };
    const bool pattern = w.size() >= 2 && w[0].find('%') != std::string_view::npos;
    if (w[0] == "LIST") {
        if (w.size() > 2) fail(path, "data file: " + shown(field->value) + ": LIST takes at most a file dimension");
        subdim = w.size() == 2 ? parseSubdim(w[1]) : dim - 1;
    } else if (pattern) {
        if (w.size() < 4 || w.size() > 5)
            fail(path, "data file: " + shown(field->value) + ": a pattern takes MIN MAX STEP [DIM]");
        subdim = w.size() == 5 ? parseSubdim(w[4]) : dim - 1;
    }
    std::uint64_t files_needed = 1;
    bytes_per_file = voxel_bytes;
    for (std::size_t a = 0; a < dim; ++a) (a < subdim ? bytes_per_file : files_needed) *= std::uint64_t(sizes[a]);
    const std::string needed =
        "the sizes need " + std::to_string(files_needed) + " (one per " + std::to_string(subdim) + "D slab)";

    if (w[0] == "LIST") {
        for (const std::string& name : f.listed_files) out.files.push_back(besideHeader(path, name));
        if (out.files.size() != files_needed)
            fail(path, "data file: LIST names " + std::to_string(out.files.size()) + " files, " + needed);
    } else if (pattern) {
        std::int64_t n[3];
        for (int i = 0; i < 3; ++i) {
            const auto v = wholeNumber(w[std::size_t(i) + 1]);
            if (!v || *v < std::numeric_limits<int>::min() || *v > std::numeric_limits<int>::max())
                fail(path, "data file: " + shown(field->value) + ": MIN MAX STEP must be whole numbers");
            n[i] = *v;
        }
        const auto [first, last, step] = n;
        if (step == 0) fail(path, "data file: " + shown(field->value) + ": the step is 0");
        if ((last > first && step < 0) || (last < first && step > 0))
            fail(path, "data file: " + shown(field->value) + ": the step " + std::to_string(step) +
                           " does not go from " + std::to_string(first) + " to " + std::to_string(last));
        const std::uint64_t count = std::uint64_t((last - first) / step) + 1;
        if (count != files_needed)
            fail(path, "data file: " + shown(field->value) + " gives " + std::to_string(count) + " files, " + needed);
        for (std::uint64_t i = 0; i < count; ++i)
            out.files.push_back(besideHeader(path, formatFileName(path, w[0], first + std::int64_t(i) * step)));
    } else {
        out.files = {besideHeader(path, field->value)};
    }
    return out;
}

// The offset after `lines` more newlines from `offset` in `file` (`line skip`).
std::uint64_t skipLines(const fs::path& file, std::uint64_t offset, std::int64_t lines, std::uint64_t size) {
    std::vector<std::uint8_t> chunk(64u << 10);
    std::int64_t seen = 0;
    while (seen < lines) {
        if (offset >= size)
            fail(file,
                 "line skip " + std::to_string(lines) + ": the file ends after " + std::to_string(seen) + " lines");
        const std::uint64_t n = std::min<std::uint64_t>(chunk.size(), size - offset);
        readFileRange(file, offset, chunk.data(), n);
        for (std::uint64_t i = 0; i < n && seen < lines; ++i, ++offset)
            if (chunk[i] == '\n') ++seen;
    }
    return offset;
}

// Where one file's data starts, after checking the file holds exactly the bytes the sizes need
// (raw), or that it exists (compressed and text data are measured as they are read).
struct FileData {
    fs::path file;
    std::uint64_t offset = 0;
    std::uint64_t size = 0;
};

FileData locateData(const fs::path& header_path, const fs::path& file, std::uint64_t base, std::int64_t line_skip,
                    std::int64_t byte_skip, Encoding encoding, std::uint64_t bytes) {
    const std::string of_header = file == header_path ? "" : " (data file of " + header_path.string() + ")";
    FileData d{file, base, 0};
    try {
        d.size = fileSize(file);
    } catch (const InputError& e) {
        throw InputError(e.what() + of_header);
    }
    if (d.offset > d.size) d.offset = d.size;
    if (line_skip) d.offset = skipLines(file, d.offset, line_skip, d.size);
    if (byte_skip == -1) {
        if (encoding != Encoding::Raw)
            fail(header_path, "byte skip: -1 (the data at the end of the file) works only with encoding raw");
        if (d.size - d.offset < bytes)
            fail(file, "truncated: " + std::to_string(bytes) +
                           " bytes of data expected at the end of the file, "
                           "it has only " +
                           std::to_string(d.size - d.offset) + " after the header" + of_header);
        d.offset = d.size - bytes;
        return d;
    }
    if (encoding != Encoding::Raw) return d;  // gzip: the skip applies to the inflated bytes
    if (std::uint64_t(byte_skip) > d.size - d.offset)
        fail(file, "truncated: byte skip " + std::to_string(byte_skip) + " goes past the end of the file" + of_header);
    d.offset += std::uint64_t(byte_skip);
    const std::uint64_t available = d.size - d.offset;
    if (available < bytes)
        fail(file, "truncated: " + std::to_string(bytes) + " bytes of data expected from byte " +
                       std::to_string(d.offset) + ", the file has only " + std::to_string(available) + " after it" +
                       of_header);
    if (available > bytes)
        fail(file, "the file has " + std::to_string(available) + " bytes of data from byte " +
                       std::to_string(d.offset) + " but the sizes need " + std::to_string(bytes) +
                       ": the sizes do not match the data" + of_header);
    return d;
}

template <typename T>
bool storeInteger(std::int64_t v, std::uint8_t* out) {
    if (v < std::int64_t(std::numeric_limits<T>::min()) || v > std::int64_t(std::numeric_limits<T>::max()))
        return false;
    const T t = static_cast<T>(v);
    std::memcpy(out, &t, sizeof t);
    return true;
}

// One text value stored as `type`; false when it is not a number of that type.
bool storeText(std::string_view token, VoxelType type, std::uint8_t* out) {
    if (type == VoxelType::Float32 || type == VoxelType::Float64) {
        const auto v = realNumber(token);
        if (!v) return false;
        if (type == VoxelType::Float64) {
            std::memcpy(out, &*v, sizeof(double));
            return true;
        }
        if (std::isfinite(*v) && std::abs(*v) > double(std::numeric_limits<float>::max())) return false;
        const float f = static_cast<float>(*v);
        std::memcpy(out, &f, sizeof f);
        return true;
    }
    const auto v = wholeNumber(token);
    if (!v) return false;
    switch (type) {
        case VoxelType::UInt8:
            return storeInteger<std::uint8_t>(*v, out);
        case VoxelType::Int8:
            return storeInteger<std::int8_t>(*v, out);
        case VoxelType::UInt16:
            return storeInteger<std::uint16_t>(*v, out);
        case VoxelType::Int16:
            return storeInteger<std::int16_t>(*v, out);
        case VoxelType::UInt32:
            return storeInteger<std::uint32_t>(*v, out);
        case VoxelType::Int32:
            return storeInteger<std::int32_t>(*v, out);
        default:
            return false;
    }
}

// encoding ascii: numbers separated by white space or commas, read in chunks.
void readText(const FileData& d, std::int64_t byte_skip, VoxelType type, std::uint8_t* out, std::uint64_t bytes) {
    const std::size_t vb = voxelBytes(type);
    const std::uint64_t count = bytes / vb;
    std::uint64_t offset = d.offset;
    if (std::uint64_t(byte_skip) > d.size - offset)
        fail(d.file, "truncated: byte skip " + std::to_string(byte_skip) + " goes past the end of the file");
    offset += std::uint64_t(byte_skip);
    constexpr std::size_t kMaxToken = 256;
    std::string text;  // the unread part of the last chunk (a number cut by the chunk end) and the next chunk
    std::uint64_t values = 0;
    while (true) {
        const bool last = offset == d.size;
        std::size_t pos = 0;
        while (true) {
            while (pos < text.size() && (isSpace(text[pos]) || text[pos] == ',')) ++pos;
            std::size_t end = pos;
            while (end < text.size() && !isSpace(text[end]) && text[end] != ',') ++end;
            if (end == pos || (end == text.size() && !last)) break;  // nothing left, or maybe cut
            const std::string_view token(text.data() + pos, end - pos);
            if (values == count)
                fail(d.file, "more text values than the sizes give (" + std::to_string(count) +
                                 "): the sizes do not match the data");
            if (!storeText(token, type, out + values * vb))
                fail(d.file, "text value " + std::to_string(values + 1) + " " + shown(token) +
                                 " is not a number of type " + std::string(voxelTypeName(type)));
            ++values;
            pos = end;
        }
        text.erase(0, pos);
        if (last) break;
        if (text.size() > kMaxToken) fail(d.file, "text value " + shown(text) + " is not a number");
        const std::uint64_t n = std::min<std::uint64_t>(1u << 20, d.size - offset);
        const std::size_t old = text.size();
        text.resize(old + std::size_t(n));
        readFileRange(d.file, offset, reinterpret_cast<std::uint8_t*>(text.data() + old), n);
        offset += n;
    }
    if (values < count)
        fail(d.file, "truncated: " + std::to_string(values) + " text values, the sizes need " + std::to_string(count));
}

void readOneFile(const FileData& d, Encoding encoding, std::int64_t byte_skip, VoxelType type, std::uint8_t* out,
                 std::uint64_t bytes) {
    switch (encoding) {
        case Encoding::Raw:
            readFileRange(d.file, d.offset, out, bytes);
            return;
        case Encoding::Ascii:
            readText(d, byte_skip, type, out, bytes);
            return;
        case Encoding::Gzip:
            if (byte_skip == 0) {
                inflateFileRange(d.file, d.offset, out, bytes);
            } else {  // the skipped bytes are inflated too, and dropped
                std::vector<std::uint8_t> both(std::size_t(byte_skip) + bytes);
                inflateFileRange(d.file, d.offset, both.data(), both.size());
                std::memcpy(out, both.data() + byte_skip, bytes);
            }
            return;
    }
}

std::string dimsText(const std::vector<std::int64_t>& sizes) {
    std::string s;
    for (std::int64_t n : sizes) s += (s.empty() ? "" : " ") + std::to_string(n);
    return s;
}

}  // namespace

Volume readNrrd(const fs::path& path, const ReadLimits& limits) {
    const HeaderText text = readHeaderText(path);
    const NrrdFields f = parseFields(path, text.text);

    // dimension and sizes: 3D, or 4D whose first axis has one sample (a scalar per voxel)
    const Field& dim_field = require(path, f, "dimension", "dimension");
    const auto dim = wholeNumber(dim_field.value);
    if (!dim) fail(path, "dimension: " + shown(dim_field.value) + " is not a whole number");
    if (*dim != 3 && *dim != 4)
        fail(path, "dimension " + std::to_string(*dim) +
                       ": only 3D volumes are read (dimension 3, or 4 with a first size of 1)");
    const Field& sizes_field = require(path, f, "sizes", "sizes");
    const auto size_words = words(sizes_field.value);
    if (size_words.size() != std::size_t(*dim))
        fail(path, "sizes: " + shown(sizes_field.value) + " gives " + std::to_string(size_words.size()) +
                       " sizes for dimension " + std::to_string(*dim));
    std::vector<std::int64_t> sizes;
    for (std::string_view w : size_words) {
        const auto n = wholeNumber(w);
        if (!n || *n < 1) fail(path, "sizes: " + shown(w) + " is not a whole number >= 1");
        sizes.push_back(*n);
    }
    const std::size_t first_axis = sizes.size() - 3;  // the axes that become x, y, z
    if (first_axis == 1 && sizes[0] != 1)
        fail(path, "dimension 4 with sizes " + dimsText(sizes) + ": a vector or multi-channel volume (first size " +
                       std::to_string(sizes[0]) +
                       "); only scalar volumes are read (a 4D NRRD needs a first size of 1)");

    VolumeHeader header;
    header.type = parseType(path, require(path, f, "type", "type").value);
    const Encoding encoding = parseEncoding(path, require(path, f, "encoding", "encoding").value);
    const std::size_t vb = voxelBytes(header.type);
    ByteOrder order = ByteOrder::Little;
    if (const Field* e = find(f, "endian")) {
        const std::string v = lower(e->value);
        if (v == "big")
            order = ByteOrder::Big;
        else if (v != "little")
            fail(path, "endian: " + shown(e->value) + " is neither little nor big");
    } else if (vb > 1 && encoding != Encoding::Ascii) {
        fail(path, "the header has no endian: field, which NRRD requires for " +
                       std::string(voxelTypeName(header.type)) + " data");
    }
    for (std::size_t a = 0; a < 3; ++a) header.dims[a] = sizes[first_axis + a];

    // geometry: space directions (with the space's frame converted to LPS) or spacings
    Space space = Space::None;
    if (const Field* s = find(f, "space")) space = parseSpace(path, s->value);
    if (const Field* sd = find(f, "spacedimension")) {
        const auto n = wholeNumber(sd->value);
        if (!n || *n != 3) fail(path, "space dimension " + shown(sd->value) + ": only 3D spaces are read");
        if (space != Space::None) fail(path, "space dimension and space are both given; NRRD allows one");
        space = Space::Other3D;
    }
    // RAS and LAS to LPS: negate the axes that point the other way; a left-handed space is made
    // right-handed by mirroring its z (VTK's headsq head then stands upright, face forward)
    const Vec3 to_lps = space == Space::Ras            ? Vec3{-1, -1, 1}
                        : space == Space::Las          ? Vec3{1, -1, 1}
                        : space == Space::LeftHanded3D ? Vec3{1, 1, -1}
                                                       : Vec3{1, 1, 1};
    if (const Field* d = find(f, "spacedirections")) {
        if (space == Space::None) fail(path, "space directions without space: (or space dimension:)");
        const auto dirs = parseDirections(path, d->value);
        if (dirs.size() != sizes.size())
            fail(path, "space directions: " + std::to_string(dirs.size()) + " vectors for dimension " +
                           std::to_string(sizes.size()));
        for (std::size_t a = 0; a < 3; ++a) {
            const auto& v = dirs[first_axis + a];
            if (!v)
                fail(path, "space directions: axis " + std::to_string(first_axis + a) +
                               " is none; every axis of a 3D volume needs a direction");
            const double length = std::hypot((*v)[0], (*v)[1], (*v)[2]);
            if (!std::isfinite(length) || length <= 0)
                fail(path, "space directions: axis " + std::to_string(first_axis + a) + " has length " +
                               std::to_string(length));
            header.spacing[a] = length;
            for (std::size_t c = 0; c < 3; ++c) header.direction[a][c] = to_lps[c] * (*v)[c] / length;
        }
        const Mat3& m = header.direction;
        const double det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
                           m[1][0] * (m[0][1] * m[2][2] - m[0][2] * m[2][1]) +
                           m[2][0] * (m[0][1] * m[1][2] - m[0][2] * m[1][1]);
        if (std::abs(det) < 1e-6) fail(path, "space directions: the three axes are not independent");
    } else if (const Field* s = find(f, "spacings")) {
        const auto w = words(s->value);
        if (w.size() != sizes.size())
            fail(path, "spacings: " + shown(s->value) + " gives " + std::to_string(w.size()) +
                           " spacings for dimension " + std::to_string(sizes.size()));
        for (std::size_t a = 0; a < 3; ++a) {
            const auto v = realNumber(w[first_axis + a]);
            if (!v || std::isinf(*v) || *v == 0)
                fail(path, "spacings: " + shown(w[first_axis + a]) + " is not a finite non-zero number (or nan)");
            if (std::isnan(*v)) {
                header.spacing_known = false;  // nan: unknown, 1 assumed
                continue;
            }
            header.spacing[a] = std::abs(*v);
            if (*v < 0) header.direction[a][a] = -1;  // a negative spacing runs the axis backwards
        }
        for (std::size_t a = 0; a < 3; ++a)
            for (std::size_t c = 0; c < 3; ++c)
                if (to_lps[c] < 0 && header.direction[a][c] != 0) header.direction[a][c] = -header.direction[a][c];
    } else {
        header.spacing_known = false;
    }
    if (const Field* o = find(f, "spaceorigin")) {
        if (space == Space::None) fail(path, "space origin without space: (or space dimension:)");
        const auto v = parseVector(path, "space origin", o->value);
        if (!v) fail(path, "space origin: none is not an origin");
        for (std::size_t c = 0; c < 3; ++c) header.origin[c] = to_lps[c] * (*v)[c];
    }

    const std::int64_t line_skip = parseSkip(path, f, "lineskip", "line skip", 0);
    const std::int64_t byte_skip = parseSkip(path, f, "byteskip", "byte skip", -1);

    // sizes before anything else is read or allocated
    const std::uint64_t total = checkVolumeSize(header, path, limits);
    // gzip's skipped bytes are inflated into memory beside the volume
    const std::uint64_t limit = voxelByteLimit(limits);
    if (encoding == Encoding::Gzip && byte_skip > 0 && std::uint64_t(byte_skip) > limit - total)
        fail(path, "byte skip " + std::to_string(byte_skip) + " of gzip data: the skipped bytes and the volume need " +
                       "more than the " + std::to_string(limit >> 20) + " MiB allowed");
    std::uint64_t bytes_per_file = 0;
    const DataFiles data = listDataFiles(path, f, text, sizes, bytes_per_file, vb);
    std::vector<FileData> located;
    located.reserve(data.files.size());
    for (const fs::path& file : data.files)
        located.push_back(locateData(path, file, data.attached ? data.attached_offset : 0, line_skip, byte_skip,
                                     encoding, bytes_per_file));

    const char* encoding_name = encoding == Encoding::Raw ? "raw" : encoding == Encoding::Gzip ? "gzip" : "ascii";
    header.format = std::string("NRRD (") + (data.attached ? "attached" : "detached header");
    if (data.files.size() > 1) header.format += ", " + std::to_string(data.files.size()) + " data files";
    header.format += std::string(", ") + encoding_name;
    if (vb > 1 && encoding != Encoding::Ascii) header.format += ", " + std::string(byteOrderName(order)) + "-endian";
    header.format += ")";
    header.files = data.files;

    Volume volume = allocateVolume(std::move(header), path, limits);
    for (std::size_t i = 0; i < located.size(); ++i)
        readOneFile(located[i], encoding, byte_skip, volume.header.type, volume.voxels.data() + i * bytes_per_file,
                    bytes_per_file);
    if (encoding != Encoding::Ascii && (order == ByteOrder::Little) != hostIsLittleEndian())
        swapBytes(volume.voxels.data(), volume.voxels.size() / vb, vb);
    return volume;
}

}  // namespace fracvol::volume
