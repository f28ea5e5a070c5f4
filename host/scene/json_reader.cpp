#include "host/scene/json_reader.h"

#include <algorithm>

#include "host/common/error.h"

namespace fracvol::scene_io {

Reader::Reader(std::string source) : source_(std::move(source)) {}

void Reader::fail(const std::string& path, const std::string& what) const {
    throw InputError(source_ + ": " + (path.empty() ? "" : path + ": ") + what);
}

void Reader::object(const Node& n, std::initializer_list<Field> fields) const {
    if (!n.value.is_object()) fail(n.path, "expected an object, got " + describe(n.value));
    for (const auto& item : n.value.items()) {
        const std::string& key = item.key();  // not a structured binding: the lambda captures it (clang < 16)
        bool known = std::any_of(fields.begin(), fields.end(), [&](const Field& f) { return key == f.key; });
        if (known) continue;
        std::string message = source_ + ": unknown key '" + childPath(n.path, key) + "'";
        // a typo is a few characters off a real key; a megabyte key is no typo, and its edit
        // distance would take seconds
        for (const auto& f : fields) {
            if (key.size() <= 64 && editDistance(key, f.key) <= 2) {
                message += " (did you mean '" + childPath(n.path, f.key) + "'?)";
                break;
            }
        }
        throw InputError(message);
    }
    for (const auto& f : fields) {
        if (n.value.contains(f.key)) f.read(n.child(f.key));
    }
}

double Reader::number(const Node& n, const Interval& range) const {
    if (!n.value.is_number()) fail(n.path, "expected a number, got " + describe(n.value));
    double d = n.value.get<double>();
    if (!std::isfinite(d)) fail(n.path, "expected a finite number, got " + formatNumber(d));
    if (!(std::fabs(d) <= kFloatMax)) {
        fail(n.path, "expected a number within +-3.4e38 (the renderer computes in single precision), got " +
                         formatNumber(d));
    }
    if (!range.contains(d)) fail(n.path, "expected a number " + range.text() + ", got " + formatNumber(d));
    return d;
}

int Reader::integer(const Node& n, int lo, int hi) const {
    std::string expected = "expected an integer in " + std::to_string(lo) + ".." + std::to_string(hi);
    const json& v = n.value;
    if (!v.is_number()) fail(n.path, expected + ", got " + describe(v));
    double d = v.get<double>();
    // JSON does not distinguish 768 from 768.0; accept both.
    if (v.is_number_float() && (!std::isfinite(d) || d != std::floor(d))) fail(n.path, expected + ", got " + describe(v));
    if (d < lo || d > hi) fail(n.path, expected + ", got " + (v.is_number_float() ? formatNumber(d) : quoteInput(v.dump())));
    return static_cast<int>(d);
}

bool Reader::boolean(const Node& n) const {
    if (!n.value.is_boolean()) fail(n.path, "expected true or false, got " + describe(n.value));
    return n.value.get<bool>();
}

std::string Reader::string(const Node& n, std::size_t max_length) const {
    if (!n.value.is_string()) fail(n.path, "expected a string, got " + describe(n.value));
    const std::string& s = n.value.get_ref<const std::string&>();
    if (s.size() > max_length)
        fail(n.path, "expected at most " + std::to_string(max_length) + " characters, got " + std::to_string(s.size()));
    if (s.find('\0') != std::string::npos) fail(n.path, "a NUL character is not allowed here");
    return s;
}

void Reader::arrayOfSize(const Node& n, std::size_t size, const char* what) const {
    if (!n.value.is_array() || n.value.size() != size) {
        fail(n.path, "expected an array of " + std::to_string(size) + " " + what + ", got " + describe(n.value));
    }
}

void Reader::array(const Node& n, std::size_t minSize, std::size_t maxSize, const char* what) const {
    if (!n.value.is_array()) fail(n.path, "expected an array of " + std::string(what) + ", got " + describe(n.value));
    if (n.value.size() < minSize || n.value.size() > maxSize) {
        fail(n.path, "expected " + std::to_string(minSize) + " to " + std::to_string(maxSize) + " " + what + ", got " +
                         std::to_string(n.value.size()));
    }
}

}  // namespace fracvol::scene_io
