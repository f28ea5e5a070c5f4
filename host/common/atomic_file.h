#pragma once
// Files that appear under their final name only when complete: written to a
// temporary beside them (O_EXCL, fsync) and renamed into place; on any failure
// the temporary is removed and the final name is left untouched. Used for
// images and for --stats-json.
#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>

namespace fracvol {

// 'path', for messages.
std::string quotedPath(const std::filesystem::path& p);
// The text of an errno value (thread-safe, unlike std::strerror).
std::string errnoText(int err);
// A fresh temporary name in the directory of `path` (hidden, unique per process and call).
std::filesystem::path tempPathFor(const std::filesystem::path& path);

// Creates and removes a probe temporary beside `path`: the InputError writeFileAtomically would
// give for an unwritable directory, before any expensive work.
void checkCanCreateBeside(const std::filesystem::path& path, const std::string& what);

// body(f, tmp) writes the contents to f (the open temporary `tmp`) and throws on failure.
using FileWriteBody = std::function<void(std::FILE* f, const std::filesystem::path& tmp)>;
// InputError when the directory does not take a new file or the rename fails, RuntimeError when
// writing fails; `what` names the file in messages ("output", "--stats-json").
void writeFileAtomically(const std::filesystem::path& path, const std::string& what, const FileWriteBody& body);
void writeTextFileAtomically(const std::filesystem::path& path, const std::string& what, const std::string& text);

}  // namespace fracvol
