#pragma once
// Reading a file's bytes with errors that say which file and how much was missing.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace fracvol::volume {

// The bytes [offset, offset + count) of `path` into `out`. InputError "PATH: ..." when the file
// cannot be opened or holds fewer bytes ("truncated: N bytes of voxel data expected from byte
// OFFSET, the file has only M after it").
void readFileRange(const std::filesystem::path& path, std::uint64_t offset, std::uint8_t* out, std::uint64_t count);
// A whole (small) file, e.g. a header; at most max_bytes, else InputError.
std::vector<std::uint8_t> readWholeFile(const std::filesystem::path& path, std::uint64_t max_bytes);
// The size of a regular file; InputError when it does not exist, is not a regular file or
// cannot be read.
std::uint64_t fileSize(const std::filesystem::path& path);
// gzip (or zlib) data from `path` starting at byte `offset` inflated into exactly `count` bytes at
// `out`. InputError for a corrupt stream, or one that ends before `count` bytes.
void inflateFileRange(const std::filesystem::path& path, std::uint64_t offset, std::uint8_t* out, std::uint64_t count);

}  // namespace fracvol::volume
