#include "host/lod/brick_store.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <random>
#include <stdexcept>
#include <system_error>

#include "host/common/atomic_file.h"
#include "host/common/error.h"
#include "host/common/temp_file_registry.h"

namespace fracvol::lod {
namespace fs = std::filesystem;

namespace {

constexpr std::uint32_t kVersion = 1;
constexpr std::size_t kHeaderBytes = 64;
constexpr std::size_t kHeaderCrcAt = 60;
constexpr char kMagic[8] = {'F', 'V', 'B', 'R', 'I', 'C', 'K', '\0'};
using Header = std::array<std::uint8_t, kHeaderBytes>;

// Byte by byte: the format is little endian whatever the host is.
template <class T>
void put(std::uint8_t* p, T v) {
    for (std::size_t i = 0; i < sizeof v; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
template <class T>
T get(const std::uint8_t* p) {
    T v = 0;
    for (std::size_t i = sizeof v; i-- > 0;) v = static_cast<T>((v << 8) | p[i]);
    return v;
}
constexpr auto put32 = put<std::uint32_t>;
constexpr auto put64 = put<std::uint64_t>;
constexpr auto get32 = get<std::uint32_t>;
constexpr auto get64 = get<std::uint64_t>;

// crc32_z: zlib's crc32 takes a 32-bit length.
std::uint32_t crcOf(const std::uint8_t* p, std::size_t n) {
    return static_cast<std::uint32_t>(crc32_z(crc32(0L, Z_NULL, 0), p, n));
}

std::string hex16(std::uint64_t v) {
    char s[17];
    std::snprintf(s, sizeof s, "%016llx", static_cast<unsigned long long>(v));
    return s;
}

std::string brickText(const BrickKey& k) {
    return "L" + std::to_string(k.level) + " (" + std::to_string(k.x) + ", " + std::to_string(k.y) + ", " +
           std::to_string(k.z) + ")";
}

Header makeHeader(std::uint64_t key_hash, const BrickKey& k, const std::uint8_t* payload, std::size_t bytes) {
    Header h{};
    std::memcpy(h.data(), kMagic, sizeof kMagic);
    put32(h.data() + 8, kVersion);
    put32(h.data() + 12, static_cast<std::uint32_t>(k.level));
    put64(h.data() + 16, key_hash);
    put64(h.data() + 24, static_cast<std::uint64_t>(k.x));
    put64(h.data() + 32, static_cast<std::uint64_t>(k.y));
    put64(h.data() + 40, static_cast<std::uint64_t>(k.z));
    put64(h.data() + 48, bytes);
    put32(h.data() + 56, crcOf(payload, bytes));
    put32(h.data() + kHeaderCrcAt, crcOf(h.data(), kHeaderCrcAt));
    return h;
}

// Up to n bytes at `offset`, fewer only at the end of the file; -1 with errno on failure.
long long readAt(int fd, std::uint8_t* p, std::size_t n, off_t offset) {
    std::size_t done = 0;
    while (done < n) {
        const ssize_t got = ::pread(fd, p + done, n - done, offset + static_cast<off_t>(done));
        if (got < 0 && errno == EINTR) continue;
        if (got < 0) return -1;
        if (got == 0) break;
        done += static_cast<std::size_t>(got);
    }
    return static_cast<long long>(done);
}

// 0 or the errno of the failure (ENOSPC, EFBIG, EIO).
int writeAll(int fd, const std::uint8_t* p, std::size_t n) {
    while (n > 0) {
        const ssize_t put = ::write(fd, p, n);
        if (put < 0 && errno == EINTR) continue;
        if (put < 0) return errno;
        p += put;
        n -= static_cast<std::size_t>(put);
    }
    return 0;
}

// So that a synced rename survives a crash too.
int syncDirectory(const fs::path& dir) {
    const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0) return errno;
    const int err = ::fsync(fd) != 0 ? errno : 0;
    ::close(fd);
    return err;
}

struct FdCloser {
    int fd;
    ~FdCloser() { ::close(fd); }
};

}  // namespace

std::uint64_t fnv1a64(std::string_view bytes) {
    std::uint64_t h = 0xcbf29ce484222325ull;
    for (const char c : bytes) {
        h ^= static_cast<unsigned char>(c);
        h *= 0x100000001b3ull;
    }
    return h;
}

BrickStore::BrickStore(fs::path dir, std::string source_key, BrickStoreOptions options)
    : key_hash_(fnv1a64(source_key)), options_(options) {
    if (source_key.empty()) throw std::invalid_argument("brick store " + quotedPath(dir) + ": empty source key");
    std::random_device random;
    salt_ = (static_cast<std::uint64_t>(random()) << 32) ^ random();
    sink_ = [](const std::string& line) { std::fprintf(stderr, "fracvol: %s\n", line.c_str()); };

    std::error_code ec, ec2;
    fs::create_directories(dir, ec);
    if (!fs::is_directory(dir, ec2))
        throw InputError("brick store " + quotedPath(dir) + ": " +
                         (fs::exists(fs::symlink_status(dir, ec2)) ? std::string("is not a directory")
                                                                   : "cannot create the directory: " + ec.message()));
    dir_ = dir / hex16(key_hash_);
    fs::create_directory(dir_, ec);
    if (!fs::is_directory(dir_, ec2))
        throw InputError("brick store " + quotedPath(dir) + ": cannot create the directory " + quotedPath(dir_) + ": " +
                         (ec ? ec.message() : std::string("something else is there")));

    // Written once; read back every time, so that a process writing another key's text at the
    // same moment shows as a collision as well. An existing store must still take new files.
    const fs::path source = dir_ / "source.txt";
    const std::string text = source_key + "\n";
    if (!fs::exists(source, ec2)) {
        writeTextFileAtomically(source, "brick store source key", text);
    } else {
        checkCanCreateBeside(source, "brick store source key");
    }
    std::ifstream in(source, std::ios::binary);
    const std::string found{std::istreambuf_iterator<char>(in), {}};
    if (!in.good() && !in.eof()) throw InputError("brick store: cannot read " + quotedPath(source));
    if (found != text) {
        throw InputError("brick store " + quotedPath(dir) + ": " + quotedPath(source) + " holds another source key (" +
                         std::to_string(found.size()) + " bytes starting \"" + found.substr(0, 80) +
                         "\"): two keys with the FNV-1a hash " + hex16(key_hash_) +
                         ", or a damaged store; use another store directory");
    }
}

fs::path BrickStore::pathOf(const BrickKey& k) const {
    if (k.level < 0 || k.x < 0 || k.y < 0 || k.z < 0)
        throw std::invalid_argument("brick store: negative level or coordinate in brick " + brickText(k));
    std::uint8_t xyz[24];
    put64(xyz, static_cast<std::uint64_t>(k.x));
    put64(xyz + 8, static_cast<std::uint64_t>(k.y));
    put64(xyz + 16, static_cast<std::uint64_t>(k.z));
    std::uint64_t h = fnv1a64(std::string_view(reinterpret_cast<const char*>(xyz), sizeof xyz));
    h ^= h >> 32;
    char aa[3], bb[3];
    std::snprintf(aa, sizeof aa, "%02x", static_cast<unsigned>((h >> 8) & 0xff));
    std::snprintf(bb, sizeof bb, "%02x", static_cast<unsigned>(h & 0xff));
    return dir_ / ("L" + std::to_string(k.level)) / aa / bb /
           (std::to_string(k.x) + "_" + std::to_string(k.y) + "_" + std::to_string(k.z) + ".fvb");
}

std::optional<std::vector<std::uint8_t>> BrickStore::read(const BrickKey& key, std::size_t payload_bytes) {
    const fs::path path = pathOf(key);
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);  // a FIFO there must not hang us
    if (fd < 0) {
        const int err = errno;
        if (err == ENOENT || err == ENOTDIR) {
            ++reads_missing_;
            return std::nullopt;
        }
        throw RuntimeError("brick store: cannot open " + quotedPath(path) + ": " + errnoText(err));
    }
    const FdCloser closer{fd};
    auto failed = [&path](int err) {
        return RuntimeError("brick store: reading " + quotedPath(path) + ": " + errnoText(err));
    };
    struct stat st {};
    if (::fstat(fd, &st) != 0) throw failed(errno);
    if (!S_ISREG(st.st_mode)) return reject(path, "not a regular file", fd);
    const auto size = static_cast<std::uint64_t>(st.st_size);

    Header h{};
    const long long got = readAt(fd, h.data(), kHeaderBytes, 0);
    if (got < 0) throw failed(errno);
    if (static_cast<std::size_t>(got) < kHeaderBytes)
        return reject(path, "truncated: " + std::to_string(size) + " bytes, less than the 64-byte header", fd);
    if (std::memcmp(h.data(), kMagic, sizeof kMagic) != 0)
        return reject(path, "not a brick file (no FVBRICK magic)", fd);
    if (const std::uint32_t version = get32(h.data() + 8); version != kVersion)
        return reject(path, "format version " + std::to_string(version) + ", expected " + std::to_string(kVersion), fd);
    if (get32(h.data() + kHeaderCrcAt) != crcOf(h.data(), kHeaderCrcAt))
        return reject(path, "header checksum mismatch", fd);
    if (const std::uint64_t hash = get64(h.data() + 16); hash != key_hash_)
        return reject(path,
                      "made under another source key (key hash " + hex16(hash) + ", expected " + hex16(key_hash_) + ")",
                      fd);
    const BrickKey held{
        static_cast<std::int32_t>(get32(h.data() + 12)), static_cast<std::int64_t>(get64(h.data() + 24)),
        static_cast<std::int64_t>(get64(h.data() + 32)), static_cast<std::int64_t>(get64(h.data() + 40))};
    if (held != key) return reject(path, "holds brick " + brickText(held) + ", expected " + brickText(key), fd);
    const std::uint64_t stored = get64(h.data() + 48);
    if (stored != payload_bytes)
        return reject(path,
                      "payload of " + std::to_string(stored) + " bytes, expected " + std::to_string(payload_bytes), fd);
    if (size != kHeaderBytes + stored)
        return reject(path,
                      (size < kHeaderBytes + stored ? "truncated: " : "too long: ") + std::to_string(size) +
                          " bytes, the header says " + std::to_string(kHeaderBytes + stored),
                      fd);

    std::vector<std::uint8_t> payload(payload_bytes);
    const long long n = readAt(fd, payload.data(), payload_bytes, static_cast<off_t>(kHeaderBytes));
    if (n < 0) throw failed(errno);
    if (static_cast<std::size_t>(n) != payload_bytes) return reject(path, "truncated while being read", fd);
    if (crcOf(payload.data(), payload_bytes) != get32(h.data() + 56))
        return reject(path, "payload checksum mismatch", fd);
    ++reads_hit_;
    bytes_read_ += payload_bytes;
    return payload;
}

std::nullopt_t BrickStore::reject(const fs::path& path, const std::string& why, int fd) {
    ++rejected_;
    // Only the file judged: a writer may have renamed a good copy over it since it was opened
    // (the window between the check and the unlink stays; best effort).
    struct stat judged = {}, now = {};
    std::string fate = "removed";
    if (::fstat(fd, &judged) != 0 || ::lstat(path.c_str(), &now) != 0 || judged.st_dev != now.st_dev ||
        judged.st_ino != now.st_ino) {
        fate = "already replaced";
    } else if (::unlink(path.c_str()) != 0 && errno != ENOENT) {
        fate = "could not remove it: " + errnoText(errno);
    }
    const std::string identity = path.string() + "|" + std::to_string(judged.st_dev) + ":" +
                                 std::to_string(judged.st_ino) + ":" + std::to_string(judged.st_mtim.tv_sec) + "." +
                                 std::to_string(judged.st_mtim.tv_nsec);
    std::function<void(const std::string&)> sink;
    {
        const std::lock_guard lock(mutex_);
        if (!reported_.insert(identity).second) return std::nullopt;
        sink = sink_;
    }
    if (sink) sink("brick store: rejected " + quotedPath(path) + ": " + why + "; treated as absent (" + fate + ")");
    return std::nullopt;
}

void BrickStore::write(const BrickKey& key, const std::uint8_t* payload, std::size_t bytes) {
    const fs::path path = pathOf(key);
    const fs::path parent = path.parent_path();
    const Header header = makeHeader(key_hash_, key, payload, bytes);

    // pid and a process-wide counter keep this process's writers apart, the salt other hosts'.
    static std::atomic<std::uint64_t> counter{0};
    const std::string stem = "." + path.filename().string() + ".tmp-" + std::to_string(::getpid()) + "-";
    fs::path tmp;
    int fd = -1;
    bool made_parent = false;
    for (int clashes = 0; fd < 0;) {
        tmp = parent / (stem + std::to_string(counter++) + "-" + hex16(salt_));
        fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
        if (fd >= 0) break;
        const int err = errno;
        if (err == ENOENT && !made_parent) {  // the first brick of its fan-out directory
            made_parent = true;
            std::error_code ec;
            fs::create_directories(parent, ec);
            if (ec)
                throw RuntimeError("brick store: writing " + quotedPath(path) + ": cannot create the directory " +
                                   quotedPath(parent) + ": " + ec.message());
            continue;
        }
        if (err == EEXIST && ++clashes < 16) continue;
        throw RuntimeError("brick store: writing " + quotedPath(path) + ": cannot create the temporary " +
                           quotedPath(tmp) + ": " + errnoText(err));
    }
    const int registry = registerTempFile(tmp);  // removed on SIGINT, SIGTERM, SIGHUP

    const char* step = "writing";
    int err = writeAll(fd, header.data(), header.size());
    if (err == 0) err = writeAll(fd, payload, bytes);
    if (err == 0 && options_.sync && ::fsync(fd) != 0) err = errno;
    if (::close(fd) != 0 && err == 0) err = errno;
    if (err == 0 && ::rename(tmp.c_str(), path.c_str()) != 0) {
        err = errno;
        step = "renaming";
    }
    if (err != 0) {
        ::unlink(tmp.c_str());
        unregisterTempFile(registry);
        throw RuntimeError("brick store: writing " + quotedPath(path) + " failed (" + step + " " + quotedPath(tmp) +
                           "): " + errnoText(err));
    }
    unregisterTempFile(registry);
    if (options_.sync) {
        if (const int e = syncDirectory(parent); e != 0)
            throw RuntimeError("brick store: writing " + quotedPath(path) +
                               ": syncing its directory failed: " + errnoText(e));
    }
    ++writes_;
    bytes_written_ += bytes;
}

BrickStore::Stats BrickStore::stats() const {
    return {reads_hit_.load(), reads_missing_.load(), rejected_.load(),
            writes_.load(),    bytes_read_.load(),    bytes_written_.load()};
}

void BrickStore::setWarningSink(std::function<void(const std::string&)> sink) {
    const std::lock_guard lock(mutex_);
    sink_ = std::move(sink);
}

}  // namespace fracvol::lod
