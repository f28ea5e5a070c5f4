#include "host/scene/json_messages.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

namespace fracvol::scene_io {

using nlohmann::json;

// Shortest text that reads back as the same double, so messages show what the
// user wrote ("0.1", not "0.10000000000000001").
std::string formatNumber(double v) {
    if (std::isnan(v)) return "nan";
    if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    char buf[32];
    // Whole numbers in full ("170", not "1.7e+02"), as a user would type them.
    if (v == std::floor(v) && std::abs(v) < 1e15) {
        std::snprintf(buf, sizeof buf, "%.0f", v);
        return buf;
    }
    for (int precision = 1; precision <= 17; ++precision) {
        std::snprintf(buf, sizeof buf, "%.*g", precision, v);
        if (std::strtod(buf, nullptr) == v) break;
    }
    return buf;
}

std::string describe(const json& v) {
    switch (v.type()) {
        case json::value_t::null: return "null";
        case json::value_t::boolean: return v.get<bool>() ? "boolean true" : "boolean false";
        case json::value_t::number_integer:
        case json::value_t::number_unsigned: return "number " + quoteInput(v.dump());
        case json::value_t::number_float: return "number " + formatNumber(v.get<double>());
        case json::value_t::string: {
            // dump() escapes control characters, and replaces bytes that are not UTF-8 (a --set
            // value is any bytes) rather than throwing; the quote bounds the length
            return "string " + quoteInput(v.dump(-1, ' ', false, json::error_handler_t::replace), 60);
        }
        case json::value_t::array:
            return "an array of " + std::to_string(v.size()) +
                   (v.size() == 1 ? " element" : " elements");
        case json::value_t::object: return "an object";
        default: return "a binary value";
    }
}

std::string quoteInput(std::string_view text, std::size_t max_bytes) {
    std::string out;
    const std::size_t shown = std::min(text.size(), max_bytes);
    for (std::size_t i = 0; i < shown; ++i) {
        const unsigned char ch = static_cast<unsigned char>(text[i]);
        // bytes >= 0x80 pass (UTF-8 names); control characters would reach the terminal raw
        if (ch < 0x20 || ch == 0x7f) {
            char hex[8];
            std::snprintf(hex, sizeof hex, "\\x%02x", ch);
            out += hex;
        } else {
            out += char(ch);
        }
    }
    if (shown < text.size()) out += "... (" + std::to_string(text.size()) + " bytes in all)";
    return out;
}

std::string childPath(const std::string& parent, const std::string& key) {
    const std::string quoted = quoteInput(key);
    return parent.empty() ? quoted : parent + "." + quoted;
}
std::string indexPath(const std::string& parent, std::size_t i) {
    return parent + "[" + std::to_string(i) + "]";
}

std::size_t editDistance(const std::string& a, const std::string& b) {
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
        std::size_t diagonal = row[0];
        row[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j) {
            std::size_t above = row[j];
            row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1])});
            diagonal = above;
        }
    }
    return row[b.size()];
}

}  // namespace fracvol::scene_io
