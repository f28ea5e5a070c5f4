#pragma once
// Text for messages about JSON input: numbers as the user wrote them, values
// described by kind, key paths, and any text quoted from the input bounded in
// length with its control characters escaped.
#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace fracvol::scene_io {

// Shortest text that reads back as the same double, so messages show what the
// user wrote ("0.1", not "0.10000000000000001").
std::string formatNumber(double v);

// "number 3", "string \"abc\"", "an array of 2 elements", ...
std::string describe(const nlohmann::json& v);

// Input text as a message may show it: at most max_bytes of it (then "...
// (N bytes in all)"), control characters (below 0x20, and 0x7f) written as \xHH.
inline constexpr std::size_t kQuoteLimit = 200;
std::string quoteInput(std::string_view text, std::size_t max_bytes = kQuoteLimit);

// "a.b", "a[3]"; the key is quoted as by quoteInput.
std::string childPath(const std::string& parent, const std::string& key);
std::string indexPath(const std::string& parent, std::size_t i);

// Levenshtein distance, for "did you mean" suggestions.
std::size_t editDistance(const std::string& a, const std::string& b);

}  // namespace fracvol::scene_io
