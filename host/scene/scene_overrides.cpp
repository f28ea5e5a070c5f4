// --set key.path=value: edits of the scene's JSON, read back as a scene.
#include <algorithm>
#include <charconv>

#include "host/common/error.h"
#include "host/scene/json_messages.h"
#include "host/scene/json_syntax.h"
#include "host/scene/scene_json.h"
#include "host/scene/scene_reader.h"

namespace fracvol {
namespace {

using nlohmann::json;
using scene_io::Reader;

bool isIndex(const std::string& component) {
    return !component.empty() && std::all_of(component.begin(), component.end(),
                                             [](char ch) { return ch >= '0' && ch <= '9'; });
}

const char* kindOf(const json& v) {
    switch (v.type()) {
        case json::value_t::boolean: return "a boolean";
        case json::value_t::string: return "a string";
        case json::value_t::array: return "an array";
        case json::value_t::object: return "an object";
        default: return "a number";
    }
}

}  // namespace

void applySceneOverride(nlohmann::json& doc, const std::string& assignment) {
    const std::string source = "--set " + scene_io::quoteInput(assignment);
    auto fail = [&](const std::string& what) { throw InputError(source + ": " + what); };

    std::size_t equals = assignment.find('=');
    if (equals == std::string::npos) fail("expected key.path=value (no '=' found)");
    const std::string keyPath = assignment.substr(0, equals);
    const std::string text = assignment.substr(equals + 1);
    if (keyPath.empty()) fail("expected key.path=value (the key path is empty)");

    std::vector<std::string> components;
    for (std::size_t start = 0;;) {
        std::size_t dot = keyPath.find('.', start);
        components.push_back(keyPath.substr(start, dot - start));
        if (components.back().empty()) fail("empty component in key path '" + scene_io::quoteInput(keyPath) + "'");
        if (dot == std::string::npos) break;
        start = dot + 1;
    }

    // Walk down, creating what is missing. An index may equal the array's size
    // to append (then the new element starts from the element's defaults).
    json* node = &doc;
    std::string walked;
    for (const auto& component : components) {
        if (node->is_null()) {
            *node = component == "0" ? json::array() : json::object();
        }
        if (node->is_array()) {
            if (!isIndex(component)) {
                fail("'" + scene_io::quoteInput(component) + "' is not an index: " +
                     (walked.empty() ? "the document" : scene_io::quoteInput(walked)) + " is an array");
            }
            std::size_t index = 0;
            auto [end, ec] =
                std::from_chars(component.data(), component.data() + component.size(), index);
            if (ec != std::errc() || index > node->size()) {
                fail("index " + scene_io::quoteInput(component) + " is out of range: " + scene_io::quoteInput(walked) + " has " +
                     std::to_string(node->size()) +
                     " element(s) (an index equal to the size appends)");
            }
            if (index == node->size()) node->push_back(nullptr);
            node = &(*node)[index];
        } else if (node->is_object()) {
            node = &(*node)[component];
        } else {
            fail(scene_io::quoteInput(walked) + " is " + kindOf(*node) + ", it has no key '" + scene_io::quoteInput(component) + "'");
        }
        walked = walked.empty() ? component : walked + "." + component;
    }

    // JSON if it parses (numbers, booleans, arrays, objects, "quoted"), else the
    // raw text as a string, so enum values need no shell-escaped quotes.
    // JSON values are held to the file's rules (no duplicate keys).
    std::optional<json> value = scene_io::parseJsonIfJson(text, source);
    *node = value ? std::move(*value) : json(text);
}

Scene applySceneOverrides(const Scene& base, const std::vector<std::string>& assignments) {
    if (assignments.empty()) return base;
    json doc = json(sceneToJson(base));
    Scene s = base;
    for (const auto& assignment : assignments) {
        applySceneOverride(doc, assignment);
        s = scene_io::readScene(doc, s, Reader("--set " + scene_io::quoteInput(assignment)));
    }
    scene_io::validateScene(
        s, Reader(assignments.size() == 1 ? "--set " + scene_io::quoteInput(assignments.front()) : std::string("--set")));
    return s;
}

}  // namespace fracvol
