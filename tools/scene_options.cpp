#include "tools/scene_options.h"

#include <algorithm>
#include <cctype>

#include "host/common/error.h"
#include "host/scene/scene_json.h"

namespace fracvol::cli {

// "--width 640" -> "render.width=640", through the scene's own range check; only plain
// decimal digits are a number of pixels.
std::string pixelCountSet(const char* flag, const char* key, const std::string& text) {
    const bool decimal = !text.empty() &&
                         std::all_of(text.begin() + (text[0] == '-' && text.size() > 1), text.end(),
                                     [](unsigned char c) { return c >= '0' && c <= '9'; });
    if (!decimal) {
        throw InputError(std::string(flag) + " '" + text.substr(0, 40) + (text.size() > 40 ? "...'" : "'") +
                         ": expected a whole number of pixels in decimal digits, 1..16384");
    }
    if (text.size() > 9)  // beyond int before the scene's range check sees it
        throw InputError(std::string(flag) + " " + text.substr(0, 40) + (text.size() > 40 ? "..." : "") +
                         ": expected an integer in 1..16384");
    return std::string(key) + "=" + text;
}

// --device names an OpenCL device; blank would silently mean device 0, and the
// reference backend has no devices to choose from.
std::string deviceSelector(const std::string& backend, const std::optional<std::string>& device) {
    if (!device) return {};
    if (backend != "opencl")
        throw InputError("--device '" + *device + "': only --backend opencl has devices to choose from (the " +
                         backend + " backend runs on the host)");
    if (std::all_of(device->begin(), device->end(), [](unsigned char c) { return std::isspace(c); }))
        throw InputError("--device '" + *device +
                         "': expected a device index or part of its name (list them with `fracvol devices`)");
    return *device;
}

Scene sceneFromOptions(const std::string& scene_file, std::vector<std::string> sets,
                       const std::optional<std::string>& width, const std::optional<std::string>& height) {
    Scene scene = defaultScene();
    if (!scene_file.empty()) scene = loadSceneFile(scene_file, scene);
    // through the scene's own validation, so --width and render.width are refused alike
    if (width) sets.push_back(pixelCountSet("--width", "render.width", *width));
    if (height) sets.push_back(pixelCountSet("--height", "render.height", *height));
    if (!sets.empty()) scene = applySceneOverrides(scene, sets);
    return scene;
}


}  // namespace fracvol::cli
