#include "host/common/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <system_error>

#include "host/common/error.h"

namespace fracvol {
namespace fs = std::filesystem;

// Built by appending: GCC 12's -Wrestrict misfires on `"literal" + std::string&&` when inlined
// (GCC bug 105651), and we build with -Werror.
std::string quotedPath(const fs::path& p) {
    std::string s(1, '\'');
    s += p.string();
    s += '\'';
    return s;
}

std::string errnoText(int err) { return std::generic_category().message(err); }

namespace {

const auto& quoted = quotedPath;

fs::path directoryOf(const fs::path& path) {
    fs::path dir = path.parent_path();
    return dir.empty() ? fs::path(".") : dir;
}

}  // namespace

// Same directory, so the final rename never crosses a filesystem and is atomic; a leading dot
// keeps it out of globs; pid + counter so concurrent writers (processes or threads) never share.
fs::path tempPathFor(const fs::path& path) {
    static std::atomic<unsigned> counter{0};
    std::string name(1, '.');
    name += path.filename().string();
    name += ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
    return directoryOf(path) / name;
}

namespace {

// O_EXCL: never write through a file or symlink that someone else put at the temp name.
int createTempFile(const fs::path& finalPath, const fs::path& tmp, const std::string& what) {
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd < 0) {
        const int err = errno;
        throw InputError(what + " " + quoted(finalPath) + ": cannot create a file in directory " +
                         quoted(directoryOf(finalPath)) + ": " + errnoText(err));
    }
    return fd;
}

void removeQuietly(const fs::path& p) {
    std::error_code ignored;
    fs::remove(p, ignored);
}

// Flush, fsync and close, so the rename that follows publishes complete bytes even across a
// crash. Always closes the file; throws on the first failure.
void closeDurably(std::FILE* f, const fs::path& finalPath, const fs::path& tmp, const std::string& what) {
    int err = 0;
    if (std::fflush(f) != 0) err = errno;
    if (err == 0 && ::fsync(::fileno(f)) != 0) err = errno;
    if (std::fclose(f) != 0 && err == 0) err = errno;
    if (err != 0) {
        throw RuntimeError(what + " " + quoted(finalPath) + ": writing " + quoted(tmp) +
                           " failed: " + errnoText(err));
    }
}

}  // namespace

void writeFileAtomically(const fs::path& path, const std::string& what, const FileWriteBody& writeBody) {
    const fs::path tmp = tempPathFor(path);
    const int fd = createTempFile(path, tmp, what);
    std::FILE* f = ::fdopen(fd, "wb");
    if (f == nullptr) {
        const int err = errno;
        ::close(fd);
        removeQuietly(tmp);
        throw RuntimeError(what + " " + quoted(path) + ": fdopen of " + quoted(tmp) +
                           " failed: " + errnoText(err));
    }
    try {
        writeBody(f, tmp);
        std::FILE* done = f;
        f = nullptr;  // closeDurably closes it whether or not it throws
        closeDurably(done, path, tmp, what);
    } catch (...) {
        if (f != nullptr) std::fclose(f);
        removeQuietly(tmp);
        throw;
    }
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) {
        removeQuietly(tmp);
        throw InputError(what + " " + quoted(path) +
                         ": cannot replace it with the finished file: " + ec.message());
    }
}

void checkCanCreateBeside(const fs::path& path, const std::string& what) {
    const fs::path probe = tempPathFor(path);
    ::close(createTempFile(path, probe, what));
    if (::unlink(probe.c_str()) != 0) {
        const int err = errno;
        throw InputError(what + " " + quoted(path) + ": cannot remove probe file " + quoted(probe) + ": " +
                         errnoText(err));
    }
}

void writeTextFileAtomically(const fs::path& path, const std::string& what, const std::string& text) {
    writeFileAtomically(path, what, [&](std::FILE* f, const fs::path& tmp) {
        if (!text.empty() && std::fwrite(text.data(), 1, text.size(), f) != text.size()) {
            const int err = errno;
            throw RuntimeError(what + " " + quoted(path) + ": writing " + quoted(tmp) + " failed: " + errnoText(err));
        }
    });
}

}  // namespace fracvol
