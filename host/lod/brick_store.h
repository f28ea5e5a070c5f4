#pragma once
// The brick store: bricks of multi-resolution volumes kept on disk between runs and shared by the
// processes of a render (the "central storage" of the Fractal Volumes paper). A brick is made
// once, written here, and read back by any later process whose source makes the same bytes.
//
// Layout under the store directory DIR:
//   DIR/<K>/source.txt                  the source key text followed by "\n", written once
//   DIR/<K>/L<level>/<aa>/<bb>/<x>_<y>_<z>.fvb   one brick
// K is the FNV-1a 64 hash of the source key as 16 lowercase hex digits, so bricks made under
// another key are never even looked at; source.txt tells a collision (same K, other text) apart.
// level, x, y and z are decimal without leading zeros. aa and bb spread a level's bricks over
// 65536 directories, so that none grows past what file systems list quickly (a level of 10^8
// bricks puts about 1500 in each): h = FNV-1a 64 of the 24 bytes x, y, z (each an int64, little
// endian), h ^= h >> 32, aa = (h >> 8) & 0xff and bb = h & 0xff as 2 lowercase hex digits each.
// A hash, not coordinate ranges: the bricks a fractal keeps hug its surface, so any split by
// coordinates leaves some directories crowded and most empty.
// Temporaries are ".<x>_<y>_<z>.fvb.tmp-<pid>-<counter>-<16 hex random>" beside their brick (the
// random part because processes on two hosts sharing the store can have the same pid).
//
// A brick file (version 1): a 64-byte header, every integer little endian, then the payload.
//   offset  size  field
//        0     8  magic "FVBRICK" and a NUL byte
//        8     4  format version, uint32 (1)
//       12     4  level, int32
//       16     8  key hash, uint64: K above
//       24     8  x, int64
//       32     8  y, int64
//       40     8  z, int64
//       48     8  payload size in bytes, uint64
//       56     4  CRC-32 (zlib's crc32) of the payload, uint32
//       60     4  CRC-32 of header bytes 0..59, uint32
//       64     -  the payload, exactly `payload size` bytes, nothing after it
// The version comes before the header checksum so that a later version may have another header
// size. A reader takes a file only when every field matches the brick it asked for (key hash,
// level, coordinates, the payload size it expects) and both checksums hold; anything else is
// reported once, removed and treated as absent, so a damaged store heals by making the brick again.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

namespace fracvol::lod {

// A brick of a multi-resolution volume: level 0 finest. Coordinates are brick indices within the
// level, non-negative (up to about 2^40 in deep zooms).
struct BrickKey {
    int level = 0;
    std::int64_t x = 0, y = 0, z = 0;
    bool operator==(const BrickKey&) const = default;
};

// FNV-1a 64: portable and fixed for good (std::hash may change between builds), since its values
// name directories on disk.
std::uint64_t fnv1a64(std::string_view bytes);

struct BrickStoreOptions {
    // fsync each brick before its rename and its directory after: survives a machine crash, costs
    // disk flushes per brick. Off by default: a lost brick is only made again.
    bool sync = false;
};

// read and write may be called concurrently from several threads, and several processes may
// share one store directory.
class BrickStore {
public:
    // dir: created if missing (InputError naming it when it cannot be, or is not a directory, or
    // does not take a new file). source_key: text naming EVERYTHING a brick's bytes depend on
    // (source kind and all its parameters, brick size, payload format version); bricks made under
    // another key are never returned. InputError when DIR/<K>/source.txt holds other text (a hash
    // collision); std::invalid_argument when the key is empty.
    BrickStore(std::filesystem::path dir, std::string source_key, BrickStoreOptions options = {});

    // The payload of the brick, or std::nullopt when absent. payload_bytes: the size the caller
    // expects. A file that is corrupt, truncated, of another key, brick, version or size is
    // reported once per file (one line to the warning sink naming the file and what is wrong),
    // counted, removed (best effort) and treated as absent: never returned. RuntimeError when a
    // file that is there cannot be read (EIO, permissions). std::invalid_argument for a negative
    // level or coordinate.
    std::optional<std::vector<std::uint8_t>> read(const BrickKey& key, std::size_t payload_bytes);

    // Atomic: written to a unique temporary beside the brick and renamed over it, so readers see
    // the old file or the new one, and two processes writing the same brick both succeed, leaving
    // one complete copy. RuntimeError naming the path when writing fails (disk full, permissions);
    // the temporary is removed. std::invalid_argument for a negative level or coordinate.
    void write(const BrickKey& key, const std::uint8_t* payload, std::size_t bytes);

    // Every read counts in exactly one of reads_hit, reads_missing and rejected (a bad file found,
    // treated as absent). Bytes are payload bytes.
    struct Stats {
        std::uint64_t reads_hit = 0, reads_missing = 0, rejected = 0, writes = 0, bytes_read = 0, bytes_written = 0;
    };
    Stats stats() const;

    // Where the store's warnings go; default: one line to stderr prefixed "fracvol: ". Called
    // without the store's locks held, possibly from several threads at once.
    void setWarningSink(std::function<void(const std::string&)> sink);

    // DIR/<K>: this key's subdirectory.
    const std::filesystem::path& directory() const { return dir_; }
    // Where the brick's file is (whether or not it exists).
    std::filesystem::path pathOf(const BrickKey& key) const;

private:
    std::nullopt_t reject(const std::filesystem::path& path, const std::string& why, int fd);

    std::filesystem::path dir_;
    std::uint64_t key_hash_;
    BrickStoreOptions options_;
    std::uint64_t salt_;  // the random part of temporary names

    mutable std::mutex mutex_;  // guards sink_ and reported_
    std::function<void(const std::string&)> sink_;
    // Bad files already warned about, by path and identity (device, inode, modification time):
    // one that could not be removed is not reported again, a new bad file at the path is.
    std::set<std::string> reported_;

    std::atomic<std::uint64_t> reads_hit_{0}, reads_missing_{0}, rejected_{0}, writes_{0}, bytes_read_{0},
        bytes_written_{0};
};

}  // namespace fracvol::lod
