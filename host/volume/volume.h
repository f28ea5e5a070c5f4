#pragma once
// A scientific volume read from a file: its voxels in their stored type, in
// host byte order, and the geometry that places them in the world. Readers
// (one file per format, host/volume/*_reader.cpp) produce it; the file brick
// source (host/volume/file_source.h) turns it into bricks. No OpenCL here.
//
// World frame: LPS (x towards the patient's left, y posterior, z superior),
// the frame of DICOM and ITK. Formats without a patient frame (TIFF, VTK, raw,
// SLC, VolPack) get the identity direction, and origin 0 unless they store one (VTK's ORIGIN).
#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace fracvol::volume {

enum class VoxelType : std::uint8_t { UInt8, Int8, UInt16, Int16, UInt32, Int32, Float32, Float64 };
inline constexpr VoxelType kVoxelTypes[] = {VoxelType::UInt8,  VoxelType::Int8,   VoxelType::UInt16,
                                            VoxelType::Int16,  VoxelType::UInt32, VoxelType::Int32,
                                            VoxelType::Float32, VoxelType::Float64};
std::size_t voxelBytes(VoxelType type);
// "uint8", "int8", "uint16", "int16", "uint32", "int32", "float32", "float64"
std::string_view voxelTypeName(VoxelType type);
// The names above, nullopt for anything else.
std::optional<VoxelType> voxelTypeFromName(std::string_view name);

// f(T{}) with T the C++ type of `type` (std::uint16_t for UInt16, ...): the one switch over the
// voxel types that typed loops go through. Every f(T{}) must return the same type.
template <typename F>
decltype(auto) withVoxelType(VoxelType type, F&& f) {
    switch (type) {
        case VoxelType::UInt8: return f(std::uint8_t{});
        case VoxelType::Int8: return f(std::int8_t{});
        case VoxelType::UInt16: return f(std::uint16_t{});
        case VoxelType::Int16: return f(std::int16_t{});
        case VoxelType::UInt32: return f(std::uint32_t{});
        case VoxelType::Int32: return f(std::int32_t{});
        case VoxelType::Float32: return f(float{});
        case VoxelType::Float64: break;
    }
    return f(double{});
}

enum class ByteOrder : std::uint8_t { Little, Big };
std::string_view byteOrderName(ByteOrder order);  // "little", "big"

using Vec3 = std::array<double, 3>;
// Columns: the world direction (unit vector) of index axes i, j, k.
using Mat3 = std::array<Vec3, 3>;
inline constexpr Mat3 kIdentity{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};

// Everything but the voxels; what `fracvol info` prints before the statistics.
struct VolumeHeader {
    std::string format;  // what was read, for people: "NRRD (detached header, raw, big-endian)"
    std::array<std::int64_t, 3> dims{0, 0, 0};  // x fastest
    VoxelType type = VoxelType::UInt8;
    Vec3 spacing{1, 1, 1};        // world units (usually mm) between voxel centres, per index axis
    bool spacing_known = true;    // false: the file stores none and 1 was assumed
    Vec3 origin{0, 0, 0};         // world position of voxel (0, 0, 0)
    Mat3 direction = kIdentity;   // world direction of each index axis
    // The physical value of a stored voxel is slope * stored + intercept (DICOM rescale, NIfTI scl_*).
    double rescale_slope = 1.0;
    double rescale_intercept = 0.0;
    std::string modality;         // "CT", "MR", ... where the file says; empty when unknown
    std::string units;            // value units where the file says ("HU"), else empty
    std::vector<std::filesystem::path> files;  // the files the voxels came from, in order
};

// Voxel bytes without zero-filling them first (they are read over at once), in 2 MiB pages where
// the kernel allows (volume.cpp says why).
class VoxelBuffer {
public:
    VoxelBuffer() = default;
    explicit VoxelBuffer(std::size_t bytes);
    std::uint8_t* data() { return data_.get(); }
    const std::uint8_t* data() const { return data_.get(); }
    std::size_t size() const { return size_; }

private:
    std::unique_ptr<std::uint8_t[]> data_;
    std::size_t size_ = 0;
};

struct Volume {
    VolumeHeader header;
    VoxelBuffer voxels;  // dims product x voxelBytes(type), host byte order, x fastest

    std::int64_t voxelCount() const { return header.dims[0] * header.dims[1] * header.dims[2]; }
    // The physical value of voxel `index` (rescale applied).
    double value(std::int64_t index) const;
};

// Limits a reader checks before it allocates.
struct ReadLimits {
    std::uint64_t max_bytes = 0;  // voxel bytes allowed; 0: half of this machine's memory
};

// The voxel bytes `limits` allow: max_bytes, or half of this machine's memory.
std::uint64_t voxelByteLimit(const ReadLimits& limits);

// Checks dims (each >= 1, the product without overflow, at least 2 voxels along every axis
// for rendering is NOT checked here) and the bytes against the limits; returns the voxel bytes.
// InputError "PATH: ..." naming the dims and the bytes otherwise.
std::uint64_t checkVolumeSize(const VolumeHeader& header, const std::filesystem::path& path,
                              const ReadLimits& limits);
// A Volume with its buffer allocated for `header` (after checkVolumeSize).
Volume allocateVolume(VolumeHeader header, const std::filesystem::path& path, const ReadLimits& limits);

// Swaps every voxel's bytes in place (for data stored in the other byte order).
void swapBytes(std::uint8_t* data, std::size_t count, std::size_t voxel_bytes);
// Whether this host is little-endian (x86: yes).
constexpr bool hostIsLittleEndian() { return std::endian::native == std::endian::little; }

// Raw files: what the scene says (or the name pattern name_WxHxD_type.raw).
struct RawLayout {
    std::array<std::int64_t, 3> dims{0, 0, 0};
    VoxelType type = VoxelType::UInt8;
    ByteOrder byte_order = ByteOrder::Little;
    Vec3 spacing{1, 1, 1};
    std::uint64_t header_bytes = 0;  // bytes to skip before the voxels
};

}  // namespace fracvol::volume
