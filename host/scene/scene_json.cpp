// Scene files: reading a file, checking its syntax, and reading the scene out of it.
#include "host/scene/scene_json.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>

#include "host/common/error.h"
#include "host/scene/json_messages.h"
#include "host/scene/json_syntax.h"
#include "host/scene/scene_reader.h"

namespace fracvol {
namespace {

using nlohmann::json;
using scene_io::describe;

// A scene is a few kilobytes (65536 transfer points fit in 8 MiB); the limit
// keeps /dev/zero or a volume given by mistake from filling the memory.
constexpr std::size_t kMaxSceneFileBytes = 64u << 20;

std::string readTextFile(const std::filesystem::path& path, const std::string& name) {
    std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "rb"),
                                                         &std::fclose);
    if (!file)
        throw InputError(name + ": cannot open scene file: " + std::strerror(errno));
    std::string text;
    char buffer[65536];
    std::size_t n;
    while ((n = std::fread(buffer, 1, sizeof buffer, file.get())) > 0) {
        text.append(buffer, n);
        if (text.size() > kMaxSceneFileBytes)
            throw InputError(name + ": not a scene file: longer than " + std::to_string(kMaxSceneFileBytes >> 20) +
                             " MiB (scene files are JSON of a few kilobytes)");
    }
    // Reading a directory "opens" fine on Linux and fails here with EISDIR.
    if (std::ferror(file.get())) {
        throw InputError(name + ": cannot read scene file: " + std::strerror(errno));
    }
    return text;
}

}  // namespace

Scene sceneFromJson(const nlohmann::json& j, const Scene& base, const std::string& source) {
    const scene_io::Reader reader(source);
    Scene s = scene_io::readScene(j, base, reader);
    scene_io::validateScene(s, reader);
    return s;
}

Scene loadSceneFile(const std::filesystem::path& path, const Scene& base) {
    const std::string name = scene_io::quoteInput(path.string(), 4096);
    if (std::error_code ec; std::filesystem::is_directory(path, ec)) {
        throw InputError(name + ": cannot read scene file: it is a directory");
    }
    const std::string text = readTextFile(path, name);

    const json doc = scene_io::parseJsonStrictly(text, name);
    if (!doc.is_object()) {
        throw InputError(name + ": the top level must be a JSON object, got " + describe(doc));
    }
    Scene scene = sceneFromJson(doc, base, name);
    // a volume the file names is found beside the file, wherever the command runs
    const auto volume = doc.find("volume");
    if (volume != doc.end() && volume->is_object() && volume->contains("path")) {
        const std::filesystem::path p(scene.volume.path);
        if (!p.empty() && p.is_relative()) scene.volume.path = (path.parent_path() / p).lexically_normal().string();
    }
    return scene;
}

}  // namespace fracvol
