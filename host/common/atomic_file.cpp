#include "host/common/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <system_error>

#include "host/common/error.h"
#include "host/common/temp_file_registry.h"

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

// ".NAME.tmp-": NAME cut to 200 bytes, so that the temporary of a 255-byte name still fits.
std::string tempPrefixFor(const fs::path& path) {
    std::string name(1, '.');
    name += path.filename().string().substr(0, 200);
    name += ".tmp-";
    return name;
}

enum class TargetKind { File, WriteThrough };
struct OutputTarget {
    fs::path path;  // where the bytes go: the path itself, or what its symbolic links lead to
    TargetKind kind = TargetKind::File;
};

// Follows symbolic links (a dangling one leads to the file it names, which is created) and
// classifies what is there.
OutputTarget resolveOutput(const fs::path& path, const std::string& what) {
    fs::path p = path;
    for (int hops = 0;; ++hops) {
        struct stat st {};
        if (::lstat(p.c_str(), &st) != 0) {
            const int err = errno;
            if (err == ENOENT) return {p, TargetKind::File};
            throw InputError(what + " " + quoted(path) + ": " + errnoText(err));
        }
        if (S_ISLNK(st.st_mode)) {
            if (hops == 40) throw InputError(what + " " + quoted(path) + ": too many levels of symbolic links");
            std::error_code ec;
            const fs::path to = fs::read_symlink(p, ec);
            if (ec) throw InputError(what + " " + quoted(path) + ": cannot read the symbolic link: " + ec.message());
            p = to.is_absolute() ? to : directoryOf(p) / to;
            continue;
        }
        const std::string shown = p == path ? quoted(path) : quoted(path) + " (a link to " + quoted(p) + ")";
        if (S_ISREG(st.st_mode)) return {p, TargetKind::File};
        if (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode)) return {p, TargetKind::WriteThrough};
        if (S_ISDIR(st.st_mode)) throw InputError(what + " " + shown + ": is a directory");
        if (S_ISBLK(st.st_mode)) throw InputError(what + " " + shown + ": is a block device; not writing over it");
        throw InputError(what + " " + shown + ": is a socket or other special file; not writing to it");
    }
}

// O_EXCL: never write through a file or symlink that someone else put at the temp name.
int createTempFile(const fs::path& finalPath, const fs::path& tmp, const std::string& what) {
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC | O_NOFOLLOW, 0666);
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
// crash. Always closes the file; throws on the first failure. Devices and FIFOs cannot be
// synced (EINVAL, EROFS): there that is no failure.
void closeDurably(std::FILE* f, const fs::path& finalPath, const fs::path& tmp, const std::string& what,
                  bool sync) {
    int err = 0;
    if (std::fflush(f) != 0) err = errno;
    if (err == 0 && sync && ::fsync(::fileno(f)) != 0) err = errno;
    if (std::fclose(f) != 0 && err == 0) err = errno;
    if (err != 0) {
        throw RuntimeError(what + " " + quoted(finalPath) + ": writing " + quoted(tmp) +
                           " failed: " + errnoText(err));
    }
}

void writeThrough(const fs::path& path, const OutputTarget& target, const std::string& what,
                  const FileWriteBody& body) {
    const int fd = ::open(target.path.c_str(), O_WRONLY | O_NOCTTY | O_CLOEXEC);
    if (fd < 0) {
        const int err = errno;
        throw InputError(what + " " + quoted(path) + ": cannot open it for writing: " + errnoText(err));
    }
    std::FILE* f = ::fdopen(fd, "wb");
    if (f == nullptr) {
        const int err = errno;
        ::close(fd);
        throw RuntimeError(what + " " + quoted(path) + ": fdopen failed: " + errnoText(err));
    }
    try {
        body(f, target.path);
    } catch (...) {
        std::fclose(f);
        throw;
    }
    closeDurably(f, path, target.path, what, /*sync=*/false);
}

// A temporary written, synced and closed, waiting to be renamed into place.
struct FinishedTemp {
    fs::path tmp;
    fs::path final_path;
    int registry = -1;
};

FinishedTemp writeTemp(const fs::path& path, const OutputTarget& target, const std::string& what,
                       const FileWriteBody& body) {
    removeTempFilesOfDeadProcesses(directoryOf(target.path), tempPrefixFor(target.path));
    const fs::path tmp = tempPathFor(target.path);
    const int fd = createTempFile(path, tmp, what);
    const int registry = registerTempFile(tmp);
    std::FILE* f = ::fdopen(fd, "wb");
    try {
        if (f == nullptr) {
            const int err = errno;
            ::close(fd);
            throw RuntimeError(what + " " + quoted(path) + ": fdopen of " + quoted(tmp) + " failed: " + errnoText(err));
        }
        body(f, tmp);
        std::FILE* done = f;
        f = nullptr;  // closeDurably closes it whether or not it throws
        closeDurably(done, path, tmp, what, /*sync=*/true);
    } catch (...) {
        if (f != nullptr) std::fclose(f);
        removeQuietly(tmp);
        unregisterTempFile(registry);
        throw;
    }
    return {tmp, target.path, registry};
}

void discard(const FinishedTemp& t) {
    removeQuietly(t.tmp);
    unregisterTempFile(t.registry);
}

void publish(const FinishedTemp& t, const fs::path& path, const std::string& what) {
    std::error_code ec;
    fs::rename(t.tmp, t.final_path, ec);
    if (ec) {
        discard(t);
        throw InputError(what + " " + quoted(path) + ": cannot replace it with the finished file: " + ec.message());
    }
    unregisterTempFile(t.registry);
}

}  // namespace

// Same directory, so the final rename never crosses a filesystem and is atomic; a leading dot
// keeps it out of globs; pid + counter so concurrent writers (processes or threads) never share.
fs::path tempPathFor(const fs::path& path) {
    static std::atomic<unsigned> counter{0};
    return directoryOf(path) / (tempPrefixFor(path) + std::to_string(::getpid()) + "-" + std::to_string(counter++));
}

void writeFileAtomically(const fs::path& path, const std::string& what, const FileWriteBody& body) {
    const OutputTarget target = resolveOutput(path, what);
    if (target.kind == TargetKind::WriteThrough) return writeThrough(path, target, what, body);
    publish(writeTemp(path, target, what, body), path, what);
}

void checkCanCreateBeside(const fs::path& path, const std::string& what) {
    const OutputTarget target = resolveOutput(path, what);
    if (target.kind == TargetKind::WriteThrough) {
        if (::access(target.path.c_str(), W_OK) != 0) {
            const int err = errno;
            throw InputError(what + " " + quoted(path) + ": cannot write to it: " + errnoText(err));
        }
        return;
    }
    const fs::path probe = tempPathFor(target.path);
    const int fd = createTempFile(path, probe, what);
    const int registry = registerTempFile(probe);  // a signal now must not leave the probe behind either
    ::close(fd);
    const int unlinked = ::unlink(probe.c_str());
    unregisterTempFile(registry);
    if (unlinked != 0) {
        const int err = errno;
        throw InputError(what + " " + quoted(path) + ": cannot remove probe file " + quoted(probe) + ": " +
                         errnoText(err));
    }
}

bool sameOutputFile(const fs::path& a, const fs::path& b) {
    try {
        std::error_code e1, e2;
        const fs::path ra = fs::weakly_canonical(fs::absolute(resolveOutput(a, "").path), e1);
        const fs::path rb = fs::weakly_canonical(fs::absolute(resolveOutput(b, "").path), e2);
        return !e1 && !e2 && ra == rb;
    } catch (const InputError&) {
        return false;  // the write itself reports what is wrong with the path
    }
}

namespace {

FileWriteBody textBody(const fs::path& path, const std::string& what, const std::string& text) {
    return [&path, &what, &text](std::FILE* f, const fs::path& tmp) {
        if (!text.empty() && std::fwrite(text.data(), 1, text.size(), f) != text.size()) {
            const int err = errno;
            throw RuntimeError(what + " " + quoted(path) + ": writing " + quoted(tmp) + " failed: " + errnoText(err));
        }
    };
}

}  // namespace

void writeTextFileAtomically(const fs::path& path, const std::string& what, const std::string& text) {
    writeFileAtomically(path, what, textBody(path, what, text));
}

void writeTextFilesTogether(const std::vector<TextOutput>& outputs) {
    std::vector<OutputTarget> targets;
    for (const auto& o : outputs) targets.push_back(resolveOutput(o.path, o.what));
    std::vector<FinishedTemp> temps;
    try {
        for (std::size_t i = 0; i < outputs.size(); ++i)
            if (targets[i].kind == TargetKind::File)
                temps.push_back(writeTemp(outputs[i].path, targets[i], outputs[i].what,
                                          textBody(outputs[i].path, outputs[i].what, outputs[i].text)));
    } catch (...) {
        for (const auto& t : temps) discard(t);
        throw;
    }
    std::size_t next = 0;
    for (std::size_t i = 0; i < outputs.size(); ++i) {
        if (targets[i].kind != TargetKind::File) continue;
        try {
            publish(temps[next++], outputs[i].path, outputs[i].what);
        } catch (...) {
            for (std::size_t k = next; k < temps.size(); ++k) discard(temps[k]);
            throw;
        }
    }
    for (std::size_t i = 0; i < outputs.size(); ++i)
        if (targets[i].kind == TargetKind::WriteThrough)
            writeThrough(outputs[i].path, targets[i], outputs[i].what,
                         textBody(outputs[i].path, outputs[i].what, outputs[i].text));
}

}  // namespace fracvol
