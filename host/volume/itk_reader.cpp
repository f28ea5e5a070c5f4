// MetaImage (.mhd + data file, .mha) and legacy VTK (.vtk) through ITK 5.2's ImageIO classes, which
// parse the header and the geometry (MetaImage already LPS). ITK says nothing when data is short
// (it zero-fills or leaves the rest unread), so the size is checked first. VTK voxels are read by
// ITK straight into our buffer; MetaImage voxels here, from where our own header scan says they
// start (metaio only prints when data is short or its zlib stream corrupt). The IO class is chosen
// by the function called, never by ITK's factory guessing from the contents.
#include "host/volume/itk_headers.h"  // ITK, readable by clang too (the fuzz build)

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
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

// The keys metaio needs (it prints its own complaint to stderr; say it first, once) and an NDims
// it survives: metaio sizes its fixed arrays (10 entries) and its read loops by NDims unchecked,
// so a negative one loops (practically) forever and a large one overflows.
void checkMetaHeader(const MetaHeaderScan& scan, const fs::path& path) {
    for (const char* required : {"NDims", "DimSize", "ElementType", "ElementDataFile"})
        if (std::find(scan.keys.begin(), scan.keys.end(), required) == scan.keys.end())
            throw InputError(path.string() + ": not a MetaImage header: no " + required + " line");
    // metaio copies each key into a fixed 255-byte name unchecked (strcpy: a long key overflowed
    // it in tests/fuzz/metaimage_fuzz), so keys are held to what MetaImage keys are
    for (std::size_t i = 0; i < scan.keys.size(); ++i) {
        const std::string& key = scan.keys[i];
        const bool word = !key.empty() && key.size() <= 64 &&
                          std::all_of(key.begin(), key.end(), [](unsigned char c) { return std::isalnum(c) || c == '_'; });
        if (!word && !key.empty())
            throw InputError(path.string() + ": not a MetaImage header: line " + std::to_string(i + 1) +
                             " does not start with a key (letters, digits, _; at most 64) and =");
    }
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
    checkMetaHeader(scan, path);
    auto io = itk::MetaImageIO::New();
    if (!io->CanReadFile(path.c_str()))
        throw InputError(path.string() + ": not a MetaImage header (ITK's MetaImageIO does not recognise it)");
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

}  // namespace

Volume readMetaImage(const fs::path& path, const ReadLimits& limits) {
    quietItk();
    return guarded(path, "ITK's MetaImageIO", [&] { return readMeta(path, limits); });
}

Volume readVtkLegacy(const fs::path& path, const ReadLimits& limits) {
    quietItk();
    return guarded(path, "ITK's VTKImageIO", [&] { return readVtk(path, limits); });
}

}  // namespace fracvol::volume
