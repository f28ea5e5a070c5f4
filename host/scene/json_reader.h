#pragma once
// Reading values out of a JSON document with their key paths: every check
// names the source, the key path, the bad value and what was expected.
#include <array>
#include <cmath>
#include <cstddef>
#include <functional>
#include <initializer_list>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

#include "host/scene/json_messages.h"
#include "host/scene/scene_enums.h"

namespace fracvol::scene_io {

using nlohmann::json;

constexpr double kInf = std::numeric_limits<double>::infinity();

// A range of allowed values; infinite ends mean unbounded.
struct Interval {
    double lo = -kInf;
    double hi = kInf;
    bool loOpen = false;
    bool hiOpen = false;

    bool contains(double v) const {
        return (loOpen ? v > lo : v >= lo) && (hiOpen ? v < hi : v <= hi);
    }
    std::string text() const {
        if (std::isinf(hi)) return (loOpen ? "> " : ">= ") + formatNumber(lo);
        return std::string("in ") + (loOpen ? "(" : "[") + formatNumber(lo) + ", " +
               formatNumber(hi) + (hiOpen ? ")" : "]");
    }
};
// The largest float: every number of a scene ends up in single precision.
constexpr double kFloatMax = 3.4028234663852886e38;
// World coordinates and vectors (box, camera, light directions, c, slice
// origin): the squares of their differences stay finite in float (4e36).
constexpr double kMaxCoordinate = 1e18;

inline constexpr Interval kAnyFinite{};  // within +-kFloatMax, which number() checks for every number
inline constexpr Interval kCoordinate{-kMaxCoordinate, kMaxCoordinate, false, false};
inline constexpr Interval kUnit{0, 1, false, false};
inline constexpr Interval kNonNegative{0, kInf, false, false};
inline constexpr Interval kPositive{0, kInf, true, false};

// ---------------------------------------------------------------------------
// Reading: every check names source, key path, bad value and what was expected.

// A value in the document together with its path ("transfer.points[3].value"),
// which every message names.
struct Node {
    const json& value;
    std::string path;

    Node child(const std::string& key) const { return {value[key], childPath(path, key)}; }
    Node at(std::size_t i) const { return {value[i], indexPath(path, i)}; }
};

using FieldReader = std::function<void(const Node&)>;
struct Field {
    const char* key;
    FieldReader read;
};

class Reader {
public:
    explicit Reader(std::string source);

    [[noreturn]] void fail(const std::string& path, const std::string& what) const;

    // Unknown keys are refused before any field is read, so a typo is reported
    // as the typo, not as a confusing consequence of it.
    void object(const Node& n, std::initializer_list<Field> fields) const;

    // A number finite in single precision (the kernels compute in float:
    // |x| <= kFloatMax) and within range.
    double number(const Node& n, const Interval& range = kAnyFinite) const;
    int integer(const Node& n, int lo, int hi) const;
    bool boolean(const Node& n) const;
    // A string of at most max_length bytes, without NUL.
    std::string string(const Node& n, std::size_t max_length) const;

    template <class E, std::size_t N>
    E enumeration(const Node& n, const EnumName<E> (&names)[N]) const {
        if (n.value.is_string()) {
            for (const auto& name : names) {
                if (n.value.get_ref<const std::string&>() == name.name) return name.value;
            }
        }
        std::string expected = "expected one of";
        for (std::size_t i = 0; i < N; ++i) {
            expected += std::string(i ? ", \"" : " \"") + names[i].name + "\"";
        }
        fail(n.path, expected + ", got " + describe(n.value));
    }

    void arrayOfSize(const Node& n, std::size_t size, const char* what) const;

    template <std::size_t N>
    std::array<double, N> vec(const Node& n, const Interval& range = kAnyFinite) const {
        arrayOfSize(n, N, "numbers");
        std::array<double, N> out{};
        for (std::size_t i = 0; i < N; ++i) out[i] = number(n.at(i), range);
        return out;
    }

    void array(const Node& n, std::size_t minSize, std::size_t maxSize, const char* what) const;

private:
    std::string source_;
};

}  // namespace fracvol::scene_io
