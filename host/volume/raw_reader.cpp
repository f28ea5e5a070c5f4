// Raw voxel files: the layout comes from the scene (or the name pattern NAME_WxHxD_TYPE.raw);
// the file holds exactly the header bytes and the voxels, nothing more.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>

#include "host/common/error.h"
#include "host/volume/file_bytes.h"
#include "host/volume/readers.h"

namespace fracvol::volume {
namespace {

std::string dimsText(const std::array<std::int64_t, 3>& d) {
    return std::to_string(d[0]) + "x" + std::to_string(d[1]) + "x" + std::to_string(d[2]);
}

// A whole positive number, nothing else (no sign, no spaces).
std::optional<std::int64_t> positiveNumber(std::string_view s) {
    if (s.empty() || !std::isdigit(static_cast<unsigned char>(s.front()))) return std::nullopt;
    std::int64_t v = 0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc() || end != s.data() + s.size() || v < 1) return std::nullopt;
    return v;
}

std::optional<VoxelType> typeFromName(std::string_view name) {
    if (auto t = voxelTypeFromName(name)) return t;
    // the C spellings some writers use in names
    if (name == "float") return VoxelType::Float32;
    if (name == "double") return VoxelType::Float64;
    return std::nullopt;
}

}  // namespace

std::optional<RawLayout> rawLayoutFromName(const std::filesystem::path& path) {
    std::string name = path.filename().string();
    constexpr std::string_view kExt = ".raw";
    if (name.size() <= kExt.size()) return std::nullopt;
    std::string ext = name.substr(name.size() - kExt.size());
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    if (ext != kExt) return std::nullopt;
    const std::string_view stem = std::string_view(name).substr(0, name.size() - kExt.size());

    const auto type_sep = stem.rfind('_');
    if (type_sep == std::string_view::npos) return std::nullopt;
    const auto type = typeFromName(stem.substr(type_sep + 1));
    if (!type) return std::nullopt;
    const auto dims_sep = stem.rfind('_', type_sep == 0 ? 0 : type_sep - 1);
    if (dims_sep == std::string_view::npos || dims_sep == 0 || dims_sep >= type_sep) return std::nullopt;
    std::string_view dims = stem.substr(dims_sep + 1, type_sep - dims_sep - 1);

    RawLayout layout;
    layout.type = *type;
    for (int axis = 0; axis < 3; ++axis) {
        const auto x = dims.find('x');
        if ((axis < 2) != (x != std::string_view::npos)) return std::nullopt;  // exactly two 'x'
        const auto n = positiveNumber(dims.substr(0, x));
        if (!n) return std::nullopt;
        layout.dims[std::size_t(axis)] = *n;
        if (axis < 2) dims.remove_prefix(x + 1);
    }
    return layout;
}

Volume readRaw(const std::filesystem::path& path, const RawLayout& layout, const ReadLimits& limits) {
    const std::string where = path.string() + ": ";
    for (double s : layout.spacing)
        if (!std::isfinite(s) || s <= 0)
            throw InputError(where + "raw layout spacing " + std::to_string(s) + ": must be positive and finite");

    VolumeHeader header;
    header.dims = layout.dims;
    header.type = layout.type;
    header.spacing = layout.spacing;
    header.format = "raw (" + std::string(voxelTypeName(layout.type));
    if (voxelBytes(layout.type) > 1) header.format += ", " + std::string(byteOrderName(layout.byte_order)) + "-endian";
    header.format += ")";
    header.files = {path};

    const std::uint64_t voxel_bytes = checkVolumeSize(header, path, limits);
    const std::string layout_text =
        dimsText(layout.dims) + " " + std::string(voxelTypeName(layout.type)) +
        (layout.header_bytes ? " after " + std::to_string(layout.header_bytes) + " header bytes" : "");
    if (layout.header_bytes > std::numeric_limits<std::uint64_t>::max() - voxel_bytes)
        throw InputError(where + "raw layout " + layout_text + ": the header bytes overflow 64 bits");
    const std::uint64_t expected = layout.header_bytes + voxel_bytes;
    const std::uint64_t size = fileSize(path);
    if (size < expected)
        throw InputError(where + "truncated: the raw layout " + layout_text + " needs " + std::to_string(expected) +
                         " bytes, the file has only " + std::to_string(size));
    if (size > expected)
        throw InputError(where + "the file has " + std::to_string(size) + " bytes but the raw layout " + layout_text +
                         " gives " + std::to_string(expected) +
                         ": the sizes do not match (wrong dims, type or header bytes?)");

    Volume volume = allocateVolume(std::move(header), path, limits);
    readFileRange(path, layout.header_bytes, volume.voxels.data(), voxel_bytes);
    if ((layout.byte_order == ByteOrder::Little) != hostIsLittleEndian())
        swapBytes(volume.voxels.data(), volume.voxels.size() / voxelBytes(layout.type), voxelBytes(layout.type));
    return volume;
}

}  // namespace fracvol::volume
