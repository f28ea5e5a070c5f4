#pragma once
// Parsing JSON text strictly: the first syntax error's line and column, and
// duplicate keys and NUL bytes refused (JSON parsers silently keep the last of
// two keys, and nlohmann stops at a NUL as if the text ended there).
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

namespace fracvol::scene_io {

// Throws InputError "<source>:<line>:<column>: malformed JSON: ..." or
// "<source>: duplicate key 'a.b'".
nlohmann::json parseJsonStrictly(const std::string& text, const std::string& source);

// For --set values, which are plain strings unless they are JSON: the value when the text is
// JSON, nullopt when it is not, InputError when it is JSON with a duplicate key.
std::optional<nlohmann::json> parseJsonIfJson(const std::string& text, const std::string& source);

}  // namespace fracvol::scene_io
