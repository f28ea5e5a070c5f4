#include "host/scene/json_syntax.h"

#include <algorithm>
#include <set>
#include <vector>

#include "host/common/error.h"
#include "host/scene/json_messages.h"

namespace fracvol::scene_io {
namespace {

using nlohmann::json;

// Finds where a parse error happened. nlohmann reports a byte count, not a line.
struct TextPosition {
    std::size_t line;
    std::size_t column;
};
TextPosition positionOf(const std::string& text, std::size_t offset) {
    offset = std::min(offset, text.size());
    std::size_t line =
        1 + static_cast<std::size_t>(std::count(text.begin(), text.begin() + offset, '\n'));
    std::size_t lineStart = 0;
    if (offset > 0) {
        if (std::size_t newline = text.rfind('\n', offset - 1); newline != std::string::npos) {
            lineStart = newline + 1;
        }
    }
    return {line, offset - lineStart + 1};
}

// A first pass over the text that only records the first syntax error's
// position (json::parse's exception would lose the position of a number
// overflow) and refuses duplicate keys, which JSON parsers silently resolve to
// the last value.
class SyntaxChecker : public nlohmann::json_sax<json> {
public:
    bool null() override { return value(); }
    bool boolean(bool) override { return value(); }
    bool number_integer(number_integer_t) override { return value(); }
    bool number_unsigned(number_unsigned_t) override { return value(); }
    bool number_float(number_float_t, const string_t&) override { return value(); }
    bool string(string_t&) override { return value(); }
    bool binary(binary_t&) override { return value(); }
    bool start_object(std::size_t) override {
        frames_.push_back({true, {}, {}, 0});
        return true;
    }
    bool key(string_t& k) override {
        Frame& f = frames_.back();
        if (!f.keys.insert(k).second) {
            duplicate_ = childPath(containerPath(), k);
            return false;
        }
        f.lastKey = k;
        return true;
    }
    bool end_object() override { return pop(); }
    bool start_array(std::size_t) override {
        frames_.push_back({false, {}, {}, 0});
        return true;
    }
    bool end_array() override { return pop(); }
    bool parse_error(std::size_t position, const std::string& lastToken,
                     const nlohmann::json::exception& ex) override {
        // For a number overflow (406) point at the number, else where nlohmann stopped.
        errorOffset_ = ex.id == 406 && position >= lastToken.size()
                           ? position - lastToken.size()
                           : (position > 0 ? position - 1 : 0);
        std::string what = ex.what();
        if (what.starts_with("[json.exception.")) {
            if (auto close = what.find("] "); close != std::string::npos)
                what = what.substr(close + 2);
        }
        if (what.starts_with("parse error")) {  // drop nlohmann's own "at line L, column C: "
            if (auto colon = what.find(": "); colon != std::string::npos)
                what = what.substr(colon + 2);
        }
        error_ = what;
        return false;
    }

    const std::string& error() const { return error_; }
    std::size_t errorOffset() const { return errorOffset_; }
    const std::string& duplicate() const { return duplicate_; }

private:
    struct Frame {
        bool isObject;
        std::set<std::string> keys;
        std::string lastKey;
        std::size_t index;  // arrays: elements seen so far
    };
    bool value() {
        if (!frames_.empty() && !frames_.back().isObject) ++frames_.back().index;
        return true;
    }
    bool pop() {
        frames_.pop_back();
        return value();
    }
    std::string containerPath() const {
        std::string path;
        for (std::size_t i = 0; i + 1 < frames_.size(); ++i) {
            const Frame& f = frames_[i];
            path = f.isObject ? childPath(path, f.lastKey) : indexPath(path, f.index);
        }
        return path;
    }

    std::vector<Frame> frames_;
    std::string error_;
    std::size_t errorOffset_ = 0;
    std::string duplicate_;
};

}  // namespace

json parseJsonStrictly(const std::string& text, const std::string& source) {
    if (const std::size_t nul = text.find('\0'); nul != std::string::npos) {
        const TextPosition at = positionOf(text, nul);
        throw InputError(source + ":" + std::to_string(at.line) + ":" + std::to_string(at.column) +
                         ": malformed JSON: a NUL byte (JSON text has none)");
    }
    SyntaxChecker checker;
    if (!json::sax_parse(text, &checker)) {
        if (!checker.duplicate().empty()) throw InputError(source + ": duplicate key '" + checker.duplicate() + "'");
        const TextPosition at = positionOf(text, checker.errorOffset());
        throw InputError(source + ":" + std::to_string(at.line) + ":" + std::to_string(at.column) +
                         ": malformed JSON: " + quoteInput(checker.error()));
    }
    try {
        return json::parse(text);
    } catch (const json::exception& e) {  // the checker accepted it; kept as a safety net
        throw InputError(source + ": malformed JSON: " + quoteInput(e.what()));
    }
}

std::optional<json> parseJsonIfJson(const std::string& text, const std::string& source) {
    SyntaxChecker checker;
    if (text.find('\0') == std::string::npos && json::sax_parse(text, &checker)) return json::parse(text);
    if (!checker.duplicate().empty()) throw InputError(source + ": duplicate key '" + checker.duplicate() + "'");
    return std::nullopt;
}

}  // namespace fracvol::scene_io
