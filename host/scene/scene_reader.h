#pragma once
// Reading a scene out of a JSON document (used by scene_json.cpp for files and
// by scene_overrides.cpp for --set).
#include <nlohmann/json.hpp>

#include "host/scene/json_reader.h"
#include "host/scene/scene.h"

namespace fracvol::scene_io {

// Per-key reading and per-value checks onto a copy of base; no checks that span keys.
Scene readScene(const json& j, const Scene& base, const Reader& r);

// Checks between keys: run on the merged scene, because either key may come
// from the base (the defaults or an earlier file).
void validateScene(const Scene& s, const Reader& r);

}  // namespace fracvol::scene_io
