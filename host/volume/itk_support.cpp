// What the ITK readers share (itk_support.h).
#include "host/volume/itk_support.h"

#include "host/volume/itk_headers.h"  // ITK, readable by clang too (the fuzz build)

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <new>
#include <string>
#include <type_traits>
#include <vector>

#include "host/common/error.h"
#include "host/volume/file_bytes.h"

namespace fracvol::volume::itk_support {
namespace {

namespace fs = std::filesystem;

// "ITK ERROR: NiftiImageIO(0x55...): x.nii is not ..." -> "x.nii is not ...", on one line.
std::string itkReason(const itk::ExceptionObject& e) {
    std::string s = e.GetDescription() ? e.GetDescription() : "";
    if (s.rfind("ITK ERROR: ", 0) == 0) s.erase(0, 11);
    if (const auto cut = s.find("): "); cut != std::string::npos && s.find("(0x") < cut) s.erase(0, cut + 3);
    std::replace(s.begin(), s.end(), '\n', ' ');
    while (!s.empty() && s.back() == ' ') s.pop_back();
    return s;
}

}  // namespace

void quietItk() {
    static const bool quiet = [] {
        itk::Object::GlobalWarningDisplayOff();
        return true;
    }();
    (void)quiet;
}

Volume guarded(const fs::path& path, const char* reader, const std::function<Volume()>& read) {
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

namespace {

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

}  // namespace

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

void checkHolds(const fs::path& path, const fs::path& data, std::uint64_t offset, std::uint64_t bytes) {
    const std::uint64_t size = fileSize(data);
    if (size < offset || size - offset < bytes)
        throw InputError(path.string() + ": truncated: " + std::to_string(bytes) + " bytes of voxel data expected from byte " +
                         std::to_string(offset) + (data == path ? "" : " of " + data.string()) + ", the file has only " +
                         std::to_string(size > offset ? size - offset : 0) + " after it");
}

void forEachAsciiValue(const fs::path& path, const fs::path& data, std::uint64_t offset, std::uint64_t count,
                       const std::function<void(std::uint64_t, double)>& value) {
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

namespace {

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

}  // namespace

void storeValue(Volume& v, std::uint64_t i, double x, const fs::path& path) {
    withVoxelType(v.header.type, [&](auto t) { storeAs<decltype(t)>(v, i, x, path); });
}

}  // namespace fracvol::volume::itk_support
