#pragma once
// The scene file format: JSON <-> Scene, with every value validated here, once,
// where it is read (docs/scene.md is the user-facing description).
//
// All functions throw fracvol::InputError for bad input; the message starts with
// the source (a file path or "--set <assignment>") and names the key path, the
// bad value and what was expected.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "host/scene/scene.h"

namespace fracvol {

// Every key of the scene, in the order docs/scene.md describes them. Unset
// optional values (fractal.slice.axes, fractal.slice.origin) are written as null
// so that `fracvol scene --print-default` shows every key there is.
nlohmann::ordered_json sceneToJson(const Scene& scene);

// sceneToJson as text for people (`fracvol scene --print-default`): two-space
// indentation, short arrays and transfer points / lights on one line each, a
// final newline. Reads back with loadSceneFile.
std::string sceneJsonText(const Scene& scene);

// Overlays j on base: keys present in j replace base's values, objects merge
// recursively, arrays replace wholesale. Unknown keys, wrong types, out-of-range
// values and inconsistent combinations are InputErrors prefixed with `source`.
// The result is fully validated (light directions normalised).
Scene sceneFromJson(const nlohmann::json& j, const Scene& base, const std::string& source);

// Reads and overlays a scene file on base; a relative volume.path it gives is taken relative to
// the file's directory. Unreadable files and malformed JSON
// ("<path>:<line>:<column>: malformed JSON: ...") are InputErrors.
Scene loadSceneFile(const std::filesystem::path& path, const Scene& base);

// Applies one `--set key.path=value` to doc. Path components are separated by
// '.'; a numeric component indexes an array (the index equal to the size
// appends). The value is JSON if it parses as JSON, else a plain string, so
// `render.mode=mip` works. Missing intermediate objects are created.
void applySceneOverride(nlohmann::json& doc, const std::string& assignment);

// Applies --set assignments, in order, on top of base: each one edits the full
// JSON of the scene so far (so array indices refer to base's arrays), and errors
// in a key or value name the assignment. Checks that span keys (light count vs
// headlight, eye vs target, ...) run once after all of them, so their order does
// not matter.
Scene applySceneOverrides(const Scene& base, const std::vector<std::string>& assignments);

}  // namespace fracvol
