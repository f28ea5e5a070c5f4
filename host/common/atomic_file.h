#pragma once
// The one writer of every output file fracvol makes (images, --stats-json,
// graphs; later exports and bricks). Files appear under their final name only
// when complete: written to a unique temporary beside them (O_EXCL, so nothing
// already there is written through; fsync) and renamed into place; on any
// failure, and on SIGINT, SIGTERM or SIGHUP, the temporary is removed and the
// final name is left untouched. Temporaries left by a process that was killed
// outright are removed by the next write of the same name.
//
// What is at the output path decides how it is written:
//   nothing or a regular file      replaced atomically, as above;
//   a symbolic link                followed (through chains of links) to its
//                                  target, which is replaced atomically: the link stays;
//   a character device or a FIFO   written through (/dev/null, /dev/stdout, a pipe):
//                                  nothing to replace, nothing renamed over it;
//   a directory, block device or socket   refused (InputError).
#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace fracvol {

// 'path', for messages.
std::string quotedPath(const std::filesystem::path& p);
// The text of an errno value (thread-safe, unlike std::strerror).
std::string errnoText(int err);
// A fresh temporary name in the directory of `path` (hidden, unique per process and call, and
// short enough for a final name of 255 bytes: the name's first 200 bytes are kept).
std::filesystem::path tempPathFor(const std::filesystem::path& path);

// Every check writeFileAtomically makes before writing, made now (before any expensive work):
// what is at `path` may be written (see above), and its directory takes a new file (a probe
// temporary is created and removed). `what` names the file in messages ("output", "--stats-json").
void checkCanCreateBeside(const std::filesystem::path& path, const std::string& what);

// Whether two output paths lead to the same file (after links, "./" and ".."), so that a
// command can refuse writing one over the other. False where either cannot be resolved.
bool sameOutputFile(const std::filesystem::path& a, const std::filesystem::path& b);

// body(f, tmp) writes the contents to f (the open temporary `tmp`, or the device written
// through) and throws on failure.
using FileWriteBody = std::function<void(std::FILE* f, const std::filesystem::path& tmp)>;
// InputError when the path may not be written or the directory does not take a new file or the
// rename fails, RuntimeError when writing fails.
void writeFileAtomically(const std::filesystem::path& path, const std::string& what, const FileWriteBody& body);
void writeTextFileAtomically(const std::filesystem::path& path, const std::string& what, const std::string& text);

// Several outputs of one command, all or none: every temporary is written and synced before the
// first is renamed into place, so a failure in any (a full disk, a bad path) leaves none of the
// final names changed. Written-through devices are written last.
struct TextOutput {
    std::filesystem::path path;
    std::string what;
    std::string text;
};
void writeTextFilesTogether(const std::vector<TextOutput>& outputs);

}  // namespace fracvol
