#pragma once
// The options `fracvol render` and `fracvol simulate` share: the scene (a file, --set overrides,
// --width and --height) and the OpenCL device. Each refusal is an InputError naming the option.
#include <optional>
#include <string>
#include <vector>

#include "host/scene/scene.h"

namespace fracvol::cli {

// "--width 640" -> "render.width=640"; only plain decimal digits are a number of pixels.
std::string pixelCountSet(const char* flag, const char* key, const std::string& text);

// --device for `backend`: blank would silently mean device 0, and the reference backend has no
// devices to choose from. Empty when not given.
std::string deviceSelector(const std::string& backend, const std::optional<std::string>& device);

// The default scene, the file's keys over it, then `sets` and --width / --height over those.
Scene sceneFromOptions(const std::string& scene_file, std::vector<std::string> sets,
                       const std::optional<std::string>& width, const std::optional<std::string>& height);

}  // namespace fracvol::cli
