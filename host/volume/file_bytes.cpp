#include "host/volume/file_bytes.h"

#include <zlib.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>
#include <system_error>

#include "host/common/error.h"

namespace fracvol::volume {
namespace {

struct FileCloser {
    void operator()(std::FILE* f) const { std::fclose(f); }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

File openForReading(const std::filesystem::path& path) {
    std::error_code ec;
    const auto status = std::filesystem::status(path, ec);
    if (ec || !std::filesystem::exists(status)) throw InputError(path.string() + ": no such file");
    if (std::filesystem::is_directory(status)) throw InputError(path.string() + ": is a directory, not a file");
    File f(std::fopen(path.c_str(), "rb"));
    if (!f) throw InputError(path.string() + ": cannot be opened for reading (" + std::strerror(errno) + ")");
    return f;
}

}  // namespace

std::uint64_t fileSize(const std::filesystem::path& path) {
    File f = openForReading(path);
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) throw InputError(path.string() + ": not a regular file");
    const auto size = std::filesystem::file_size(path, ec);
    if (ec) throw InputError(path.string() + ": cannot read its size (" + ec.message() + ")");
    return size;
}

void readFileRange(const std::filesystem::path& path, std::uint64_t offset, std::uint8_t* out, std::uint64_t count) {
    const std::uint64_t size = fileSize(path);
    if (offset > size || size - offset < count)
        throw InputError(path.string() + ": truncated: " + std::to_string(count) +
                         " bytes of voxel data expected from byte " + std::to_string(offset) + ", the file has only " +
                         std::to_string(offset > size ? 0 : size - offset) + " after it");
    File f = openForReading(path);
    if (std::fseek(f.get(), static_cast<long>(offset), SEEK_SET) != 0)
        throw InputError(path.string() + ": cannot seek to byte " + std::to_string(offset));
    std::setvbuf(f.get(), nullptr, _IONBF, 0);  // large reads go straight into `out`
    std::uint64_t done = 0;
    while (done < count) {
        const std::size_t n = std::fread(out + done, 1, static_cast<std::size_t>(count - done), f.get());
        if (n == 0)
            throw InputError(path.string() + ": read failed after " + std::to_string(offset + done) + " bytes (" +
                             (std::ferror(f.get()) ? std::strerror(errno) : "unexpected end of file") + ")");
        done += n;
    }
}

std::vector<std::uint8_t> readWholeFile(const std::filesystem::path& path, std::uint64_t max_bytes) {
    const std::uint64_t size = fileSize(path);
    if (size > max_bytes)
        throw InputError(path.string() + ": " + std::to_string(size) + " bytes, more than the " +
                         std::to_string(max_bytes) + " expected of this kind of file");
    std::vector<std::uint8_t> bytes(static_cast<std::size_t>(size));
    if (size) readFileRange(path, 0, bytes.data(), size);
    return bytes;
}

void inflateFileRange(const std::filesystem::path& path, std::uint64_t offset, std::uint8_t* out, std::uint64_t count) {
    const std::uint64_t size = fileSize(path);
    if (offset > size) throw InputError(path.string() + ": truncated: no compressed data after byte " + std::to_string(offset));
    File f = openForReading(path);
    if (std::fseek(f.get(), static_cast<long>(offset), SEEK_SET) != 0)
        throw InputError(path.string() + ": cannot seek to byte " + std::to_string(offset));
    z_stream z{};
    // 15 + 32: a gzip or a zlib header, detected
    if (inflateInit2(&z, 15 + 32) != Z_OK) throw RuntimeError("zlib: inflateInit2 failed");
    struct End {
        z_stream* z;
        ~End() { inflateEnd(z); }
    } end{&z};
    std::vector<std::uint8_t> in(1 << 20);
    std::uint64_t produced = 0;
    int rc = Z_OK;
    while (produced < count) {
        if (z.avail_in == 0) {
            const std::size_t n = std::fread(in.data(), 1, in.size(), f.get());
            if (n == 0)
                throw InputError(path.string() + ": the compressed data ends after " + std::to_string(produced) +
                                 " of the " + std::to_string(count) + " bytes expected (truncated)");
            z.next_in = in.data();
            z.avail_in = static_cast<uInt>(n);
        }
        const std::uint64_t want = std::min<std::uint64_t>(count - produced, 1u << 30);
        z.next_out = out + produced;
        z.avail_out = static_cast<uInt>(want);
        rc = inflate(&z, Z_NO_FLUSH);
        produced += want - z.avail_out;
        if (rc == Z_STREAM_END) {
            if (produced < count)
                throw InputError(path.string() + ": the compressed data holds only " + std::to_string(produced) +
                                 " of the " + std::to_string(count) + " bytes expected");
            break;
        }
        if (rc != Z_OK && rc != Z_BUF_ERROR)
            throw InputError(path.string() + ": corrupt compressed data (zlib: " + (z.msg ? z.msg : zError(rc)) +
                             ") after " + std::to_string(produced) + " bytes");
    }
}

}  // namespace fracvol::volume
