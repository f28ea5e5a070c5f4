// VolPack density files (.den), as VolPack's examples (denfile.c) write them: a 62-byte header of
// 16-bit integers, one 32-bit length, in the writer's byte order, then the uint8 voxels x fastest.
//
//   offset  field                         (shorts unless noted)
//        0  map_version                   1; read as 0x0100 the header is in the other byte order
//        2  orig_min[3], orig_max[3], orig_len[3]   the scan the map was cut from
//       20  extr_min[3], extr_max[3], extr_len[3]   the extracted region
//       38  map_min[3],  map_max[3],  map_len[3]    this map; map_len are the dims
//       56  map_warps
//       58  map_length (int32)            map_len product: the voxel bytes that follow
//       62  voxels
// No spacing is stored.
#include <array>
#include <cstdint>
#include <string>

#include "host/common/error.h"
#include "host/volume/file_bytes.h"
#include "host/volume/readers.h"

namespace fracvol::volume {
namespace {

constexpr std::uint64_t kHeaderBytes = 62;
constexpr std::size_t kMapLenOffset = 50;
constexpr std::size_t kMapLengthOffset = 58;

struct Fields {
    const std::uint8_t* bytes;
    bool big_endian;

    std::int64_t i16(std::size_t at) const {
        const unsigned v =
            big_endian ? (unsigned(bytes[at]) << 8) | bytes[at + 1] : (unsigned(bytes[at + 1]) << 8) | bytes[at];
        return static_cast<std::int16_t>(static_cast<std::uint16_t>(v));
    }
    std::int64_t i32(std::size_t at) const {
        std::uint32_t v = 0;
        for (int k = 0; k < 4; ++k) v = (v << 8) | bytes[at + std::size_t(big_endian ? k : 3 - k)];
        return static_cast<std::int32_t>(v);
    }
};

}  // namespace

Volume readVolPackDen(const std::filesystem::path& path, const ReadLimits& limits) {
    const std::string where = path.string() + ": ";
    const std::uint64_t size = fileSize(path);
    if (size < kHeaderBytes)
        throw InputError(where + "truncated: a VolPack .den file starts with a 62-byte header, the file has only " +
                         std::to_string(size) + " bytes");
    std::array<std::uint8_t, kHeaderBytes> header{};
    readFileRange(path, 0, header.data(), kHeaderBytes);

    // map_version is 1; which byte holds it tells the writer's byte order
    Fields f{header.data(), false};
    if (f.i16(0) != 1) {
        f.big_endian = true;
        if (f.i16(0) != 1)
            throw InputError(where + "not a VolPack .den file: the header's map_version reads " +
                             std::to_string(header[0]) + "," + std::to_string(header[1]) +
                             " (bytes), 1 in either byte order expected");
    }

    VolumeHeader h;
    h.format = std::string("VolPack .den (") + (f.big_endian ? "big" : "little") + "-endian header)";
    h.type = VoxelType::UInt8;
    h.spacing_known = false;  // the format stores none
    h.files = {path};
    for (std::size_t a = 0; a < 3; ++a) h.dims[a] = f.i16(kMapLenOffset + 2 * a);
    const std::string dims =
        std::to_string(h.dims[0]) + " x " + std::to_string(h.dims[1]) + " x " + std::to_string(h.dims[2]);
    for (std::int64_t n : h.dims)
        if (n < 1)
            throw InputError(where + "the header's map_len " + dims + " is not a size (each must be at least 1)");
    const std::uint64_t bytes = checkVolumeSize(h, path, limits);

    // map_length repeats the product; a mismatch means a damaged header or another format
    const std::int64_t map_length = f.i32(kMapLengthOffset);
    if (map_length < 0 || std::uint64_t(map_length) != bytes)
        throw InputError(where + "the header's map_length " + std::to_string(map_length) +
                         " does not match its map_len " + dims + " (" + std::to_string(bytes) + " voxels)");
    if (size - kHeaderBytes != bytes)
        throw InputError(where + (size - kHeaderBytes < bytes ? "truncated: " : "") + "the header's dims " + dims +
                         " need " + std::to_string(bytes) + " bytes of voxels after the 62-byte header, the file has " +
                         std::to_string(size - kHeaderBytes));

    Volume v = allocateVolume(std::move(h), path, limits);
    readFileRange(path, kHeaderBytes, v.voxels.data(), bytes);
    return v;
}

}  // namespace fracvol::volume
