#include "host/volume/volume.h"

#include <sys/mman.h>

#include <algorithm>
#include <cstring>
#include <limits>

#include "host/common/error.h"
#include "host/common/host_memory.h"

namespace fracvol::volume {

std::size_t voxelBytes(VoxelType type) {
    switch (type) {
        case VoxelType::UInt8:
        case VoxelType::Int8: return 1;
        case VoxelType::UInt16:
        case VoxelType::Int16: return 2;
        case VoxelType::UInt32:
        case VoxelType::Int32:
        case VoxelType::Float32: return 4;
        case VoxelType::Float64: return 8;
    }
    return 1;
}

std::string_view voxelTypeName(VoxelType type) {
    switch (type) {
        case VoxelType::UInt8: return "uint8";
        case VoxelType::Int8: return "int8";
        case VoxelType::UInt16: return "uint16";
        case VoxelType::Int16: return "int16";
        case VoxelType::UInt32: return "uint32";
        case VoxelType::Int32: return "int32";
        case VoxelType::Float32: return "float32";
        case VoxelType::Float64: return "float64";
    }
    return "?";
}

std::optional<VoxelType> voxelTypeFromName(std::string_view name) {
    for (VoxelType t : kVoxelTypes)
        if (voxelTypeName(t) == name) return t;
    return std::nullopt;
}

VoxelBuffer::VoxelBuffer(std::size_t bytes) : data_(new std::uint8_t[bytes]), size_(bytes) {
    // A fresh buffer is faulted in 2 MiB pages: with 4 KiB pages the page faults, not the copy
    // from the page cache, bound a read (0.39 against 7.3 GB/s for a 512^3 uint16 NRRD, bench/README.md).
#ifdef MADV_HUGEPAGE
    constexpr std::uintptr_t kPage = 4096;
    const auto at = reinterpret_cast<std::uintptr_t>(data_.get());
    const std::uintptr_t begin = (at + kPage - 1) & ~(kPage - 1), end = (at + bytes) & ~(kPage - 1);
    if (bytes >= (8u << 20) && end > begin)
        madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);  // advice: failure is harmless
#endif
}

std::string_view byteOrderName(ByteOrder order) { return order == ByteOrder::Little ? "little" : "big"; }

namespace {
template <typename T>
double at(const std::uint8_t* data, std::int64_t index) {
    T v;
    std::memcpy(&v, data + std::size_t(index) * sizeof(T), sizeof(T));
    return static_cast<double>(v);
}
}  // namespace

double Volume::value(std::int64_t index) const {
    const double v = withVoxelType(header.type, [&](auto t) { return at<decltype(t)>(voxels.data(), index); });
    return header.rescale_slope * v + header.rescale_intercept;
}

std::uint64_t voxelByteLimit(const ReadLimits& limits) {
    return limits.max_bytes ? limits.max_bytes : hostMemoryBytes() / 2;
}

std::uint64_t checkVolumeSize(const VolumeHeader& header, const std::filesystem::path& path, const ReadLimits& limits) {
    const auto& d = header.dims;
    const std::string dims = std::to_string(d[0]) + " x " + std::to_string(d[1]) + " x " + std::to_string(d[2]);
    for (std::int64_t n : d)
        if (n < 1) throw InputError(path.string() + ": dims " + dims + ": every size must be at least 1");
    const std::uint64_t bytes_per = voxelBytes(header.type);
    constexpr std::uint64_t kMax = std::numeric_limits<std::uint64_t>::max();
    std::uint64_t bytes = bytes_per;
    for (std::int64_t n : d) {
        if (bytes > kMax / std::uint64_t(n))
            throw InputError(path.string() + ": dims " + dims + " of " + std::string(voxelTypeName(header.type)) +
                             ": the voxel count overflows 64 bits");
        bytes *= std::uint64_t(n);
    }
    const std::uint64_t limit = voxelByteLimit(limits);
    if (bytes > limit) {
        const auto amount = [](std::uint64_t b) {
            return b >= (std::uint64_t(1) << 20) ? std::to_string(b >> 20) + " MiB" : std::to_string(b) + " bytes";
        };
        throw InputError(path.string() + ": dims " + dims + " of " + std::string(voxelTypeName(header.type)) +
                         " need " + amount(bytes) + ", more than the " + amount(limit) + " allowed" +
                         (limits.max_bytes ? "" : " (half of this machine's memory)"));
    }
    return bytes;
}

Volume allocateVolume(VolumeHeader header, const std::filesystem::path& path, const ReadLimits& limits) {
    const std::uint64_t bytes = checkVolumeSize(header, path, limits);
    Volume v;
    v.header = std::move(header);
    v.voxels = VoxelBuffer(static_cast<std::size_t>(bytes));
    return v;
}

namespace {
template <typename U>
void swapWords(std::uint8_t* data, std::size_t count) {
    for (std::size_t i = 0; i < count; ++i) {
        U w;
        std::memcpy(&w, data + i * sizeof(U), sizeof(U));
        if constexpr (sizeof(U) == 2) w = __builtin_bswap16(w);
        if constexpr (sizeof(U) == 4) w = __builtin_bswap32(w);
        if constexpr (sizeof(U) == 8) w = __builtin_bswap64(w);
        std::memcpy(data + i * sizeof(U), &w, sizeof(U));
    }
}
}  // namespace

void swapBytes(std::uint8_t* data, std::size_t count, std::size_t voxel_bytes) {
    switch (voxel_bytes) {
        case 1: return;
        case 2: return swapWords<std::uint16_t>(data, count);
        case 4: return swapWords<std::uint32_t>(data, count);
        case 8: return swapWords<std::uint64_t>(data, count);
        default:
            for (std::size_t i = 0; i < count; ++i) std::reverse(data + i * voxel_bytes, data + (i + 1) * voxel_bytes);
    }
}

}  // namespace fracvol::volume
