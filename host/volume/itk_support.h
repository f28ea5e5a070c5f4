#pragma once
// What the readers that go through ITK's ImageIO share (host/volume/itk_reader.cpp,
// nifti_reader.cpp): ITK kept quiet, its exceptions turned into InputError, the header from an
// ImageIO, the checks ITK does not make (data present, ASCII values complete). Internal to
// host/volume; ITK's headers stay out of it.
#include <cstdint>
#include <filesystem>
#include <functional>

#include "host/volume/volume.h"

namespace itk {
class ImageIOBase;
}

namespace fracvol::volume::itk_support {

// ITK's warnings go to its own output window; the user should see only our messages. Once.
void quietItk();

// `read()`, with whatever ITK (or an allocation it asks for) throws turned into an InputError
// "PATH: READER cannot read it: ITK's reason" (InputError and RuntimeError pass through).
Volume guarded(const std::filesystem::path& path, const char* reader, const std::function<Volume()>& read);

// Dims, voxel type and geometry of `io` after ReadImageInformation: scalar voxels only, a 2-D
// image is one slice, sizes after the third must be 1; finite geometry, positive spacing.
VolumeHeader headerFrom(const itk::ImageIOBase& io, const std::filesystem::path& path);

// The whole image read by ITK into the volume's buffer (allocated for ITK's dims and type).
void readAll(itk::ImageIOBase& io, Volume& volume, const std::filesystem::path& path);

// `data` (the file itself, or the data file of `path`, which errors name) holds `bytes` from `offset` on.
void checkHolds(const std::filesystem::path& path, const std::filesystem::path& data, std::uint64_t offset,
                std::uint64_t bytes);

// Calls `value(i, v)` for the first `count` numbers in `data` after byte `offset`; InputError for a
// token that is not a number or for fewer numbers (ITK's ASCII readers stop silently at either).
void forEachAsciiValue(const std::filesystem::path& path, const std::filesystem::path& data, std::uint64_t offset,
                       std::uint64_t count, const std::function<void(std::uint64_t, double)>& value);

// Stores `x` as voxel `i` of the volume's type; InputError when an integer type cannot hold it.
void storeValue(Volume& v, std::uint64_t i, double x, const std::filesystem::path& path);

}  // namespace fracvol::volume::itk_support
