#include "host/scene/scene_json.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <initializer_list>
#include <limits>
#include <memory>
#include <set>
#include <utility>

#include "host/common/error.h"

namespace fracvol {
namespace {

using nlohmann::json;
using nlohmann::ordered_json;

constexpr double kInf = std::numeric_limits<double>::infinity();

// Limits that are not obvious from the ranges below.
constexpr long long kMaxVoxels = 2147483647;  // 2^31 - 1: voxel indices stay in a signed int
constexpr std::size_t kMaxLights = 4;         // counting the headlight
// One colour per period 1..max_period (<= 255), with room to spare.
constexpr std::size_t kMaxPaletteColours = 256;
constexpr double kOrthonormalTolerance = 1e-6;
constexpr double kMaxSamplesFromEye = 1048576;  // 2^20: see validateScene
constexpr double kParallelTolerance = 1e-6;  // |sin| of the angle between camera up and view

// ---------------------------------------------------------------------------
// Enum spellings, shared by the writer and the reader so they cannot drift.

template <class E>
struct EnumName {
    E value;
    const char* name;
};

constexpr EnumName<Formula> kFormulaNames[] = {{Formula::Julia, "julia"},
                                               {Formula::Mandelbrot, "mandelbrot"}};
constexpr EnumName<FieldKind> kFieldNames[] = {{FieldKind::Escape, "escape"},
                                               {FieldKind::Distance, "distance"}};
constexpr EnumName<Projection> kProjectionNames[] = {{Projection::Perspective, "perspective"},
                                                     {Projection::Orthographic, "orthographic"}};
constexpr EnumName<RenderMode> kModeNames[] = {{RenderMode::Composite, "composite"},
                                               {RenderMode::Mip, "mip"},
                                               {RenderMode::Isosurface, "isosurface"}};
constexpr EnumName<CompositeOrder> kOrderNames[] = {{CompositeOrder::FrontToBack, "front-to-back"},
                                                    {CompositeOrder::BackToFront, "back-to-front"}};
constexpr EnumName<ShadingModel> kShadingNames[] = {{ShadingModel::None, "none"},
                                                    {ShadingModel::Phong, "phong"},
                                                    {ShadingModel::BlinnPhong, "blinn-phong"}};

template <class E, std::size_t N>
const char* nameOf(const EnumName<E> (&names)[N], E value) {
    for (const auto& n : names) {
        if (n.value == value) return n.name;
    }
    return "?";  // unreachable for valid enum values
}

// ---------------------------------------------------------------------------
// Message formatting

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
        case json::value_t::number_unsigned: return "number " + v.dump();
        case json::value_t::number_float: return "number " + formatNumber(v.get<double>());
        case json::value_t::string: {
            std::string s = v.dump();
            if (s.size() > 60) s = s.substr(0, 56) + "...\"";
            return "string " + s;
        }
        case json::value_t::array:
            return "an array of " + std::to_string(v.size()) +
                   (v.size() == 1 ? " element" : " elements");
        case json::value_t::object: return "an object";
        default: return "a binary value";
    }
}

std::string childPath(const std::string& parent, const std::string& key) {
    return parent.empty() ? key : parent + "." + key;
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
const Interval kAnyFinite{};
const Interval kUnit{0, 1, false, false};
const Interval kNonNegative{0, kInf, false, false};
const Interval kPositive{0, kInf, true, false};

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
    explicit Reader(std::string source) : source_(std::move(source)) {}

    [[noreturn]] void fail(const std::string& path, const std::string& what) const {
        throw InputError(source_ + ": " + (path.empty() ? "" : path + ": ") + what);
    }

    // Unknown keys are refused before any field is read, so a typo is reported
    // as the typo, not as a confusing consequence of it.
    void object(const Node& n, std::initializer_list<Field> fields) const {
        if (!n.value.is_object()) fail(n.path, "expected an object, got " + describe(n.value));
        for (const auto& [key, value] : n.value.items()) {
            bool known = std::any_of(fields.begin(), fields.end(),
                                     [&](const Field& f) { return key == f.key; });
            if (known) continue;
            std::string message = source_ + ": unknown key '" + childPath(n.path, key) + "'";
            for (const auto& f : fields) {
                if (editDistance(key, f.key) <= 2) {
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

    double number(const Node& n, const Interval& range = kAnyFinite) const {
        if (!n.value.is_number()) fail(n.path, "expected a number, got " + describe(n.value));
        double d = n.value.get<double>();
        if (!std::isfinite(d)) fail(n.path, "expected a finite number, got " + formatNumber(d));
        if (!range.contains(d)) {
            fail(n.path, "expected a number " + range.text() + ", got " + formatNumber(d));
        }
        return d;
    }

    int integer(const Node& n, int lo, int hi) const {
        std::string expected =
            "expected an integer in " + std::to_string(lo) + ".." + std::to_string(hi);
        const json& v = n.value;
        if (!v.is_number()) fail(n.path, expected + ", got " + describe(v));
        double d = v.get<double>();
        // JSON does not distinguish 768 from 768.0; accept both.
        if (v.is_number_float() && (!std::isfinite(d) || d != std::floor(d))) {
            fail(n.path, expected + ", got " + describe(v));
        }
        if (d < lo || d > hi) {
            fail(n.path, expected + ", got " + (v.is_number_float() ? formatNumber(d) : v.dump()));
        }
        return static_cast<int>(d);
    }

    bool boolean(const Node& n) const {
        if (!n.value.is_boolean()) fail(n.path, "expected true or false, got " + describe(n.value));
        return n.value.get<bool>();
    }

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

    void arrayOfSize(const Node& n, std::size_t size, const char* what) const {
        if (!n.value.is_array() || n.value.size() != size) {
            fail(n.path, "expected an array of " + std::to_string(size) + " " + what + ", got " +
                             describe(n.value));
        }
    }

    template <std::size_t N>
    std::array<double, N> vec(const Node& n, const Interval& range = kAnyFinite) const {
        arrayOfSize(n, N, "numbers");
        std::array<double, N> out{};
        for (std::size_t i = 0; i < N; ++i) out[i] = number(n.at(i), range);
        return out;
    }

    void array(const Node& n, std::size_t minSize, std::size_t maxSize, const char* what) const {
        if (!n.value.is_array()) {
            fail(n.path,
                 "expected an array of " + std::string(what) + ", got " + describe(n.value));
        }
        if (n.value.size() < minSize || n.value.size() > maxSize) {
            fail(n.path, "expected " + std::to_string(minSize) + " to " + std::to_string(maxSize) +
                             " " + what + ", got " + std::to_string(n.value.size()));
        }
    }

private:
    std::string source_;
};

double dot(const Vec4& a, const Vec4& b) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
}
double length3(const Vec3& a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }
Vec3 cross(const Vec3& a, const Vec3& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
std::string formatVec3(const Vec3& a) {
    // Appended piece by piece: `"[" + std::string` trips GCC 12's false -Wrestrict at -O2.
    std::string out = "[";
    for (std::size_t i = 0; i < 3; ++i) out.append(i ? ", " : "").append(formatNumber(a[i]));
    return out.append("]");
}

// The tables read best one key per line.
// clang-format off
// The section readers: one table of key -> reader per object, the only list of
// keys the reader knows (sceneToJson writes the same keys; the round-trip test
// keeps the two in step).

void readSlice(const Reader& r, const Node& node, SliceSettings& s) {
    r.object(node, {
        {"k", [&](auto& n) { s.k = r.number(n); }},
        {"rotation_deg", [&](auto& n) { s.rotation_deg = r.vec<6>(n); }},
        {"axes", [&](auto& n) {
             // null clears the axes (back to k and rotation_deg); an object merges
             // onto the current axes, or onto the unrotated 1, i, j axes.
             if (n.value.is_null()) {
                 s.axes.reset();
                 return;
             }
             SliceAxes axes = s.axes.value_or(SliceAxes{});
             r.object(n, {
                 {"u", [&](auto& e) { axes.u = r.vec<4>(e); }},
                 {"v", [&](auto& e) { axes.v = r.vec<4>(e); }},
                 {"w", [&](auto& e) { axes.w = r.vec<4>(e); }},
             });
             s.axes = axes;
         }},
        {"origin", [&](auto& n) {
             if (n.value.is_null()) {
                 s.origin.reset();
             } else {
                 s.origin = r.vec<4>(n);
             }
         }},
    });
}

void readFractal(const Reader& r, const Node& node, FractalSettings& f) {
    r.object(node, {
        {"formula", [&](auto& n) { f.formula = r.enumeration(n, kFormulaNames); }},
        {"field", [&](auto& n) { f.field = r.enumeration(n, kFieldNames); }},
        {"c", [&](auto& n) { f.c = r.vec<4>(n); }},
        {"max_iterations", [&](auto& n) { f.max_iterations = r.integer(n, 1, 100000); }},
        {"bailout", [&](auto& n) { f.bailout = r.number(n, {1, 1e6, true, false}); }},
        {"max_period", [&](auto& n) { f.max_period = r.integer(n, 0, 255); }},
        {"period_tolerance", [&](auto& n) { f.period_tolerance = r.number(n, kPositive); }},
        {"slice", [&](auto& n) { readSlice(r, n, f.slice); }},
    });
}

void readLattice(const Reader& r, const Node& node, LatticeSettings& l) {
    r.object(node, {
        {"dims", [&](auto& n) {
             r.arrayOfSize(n, 3, "integers");
             for (std::size_t i = 0; i < 3; ++i) l.dims[i] = r.integer(n.at(i), 2, 2048);
         }},
        {"box_min", [&](auto& n) { l.box_min = r.vec<3>(n); }},
        {"box_max", [&](auto& n) { l.box_max = r.vec<3>(n); }},
        {"brick_size", [&](auto& n) {
             const int b = r.integer(n, 2, 64);
             if (b & (b - 1)) r.fail(n.path, "expected a power of two (2, 4, 8, 16, 32 or 64), got " + std::to_string(b));
             l.brick_size = b;
         }},
    });
}

void readCamera(const Reader& r, const Node& node, CameraSettings& c) {
    r.object(node, {
        {"projection", [&](auto& n) { c.projection = r.enumeration(n, kProjectionNames); }},
        {"eye", [&](auto& n) { c.eye = r.vec<3>(n); }},
        {"target", [&](auto& n) { c.target = r.vec<3>(n); }},
        {"up", [&](auto& n) { c.up = r.vec<3>(n); }},
        {"fov_deg", [&](auto& n) { c.fov_deg = r.number(n, {0, 170, true, true}); }},
        {"ortho_height", [&](auto& n) { c.ortho_height = r.number(n, kPositive); }},
    });
}

TransferPoint readTransferPoint(const Reader& r, const Node& node) {
    // Both keys are required: a point without a colour silently defaulting to
    // transparent black would be a surprise.
    for (const char* key : {"value", "rgba"}) {
        if (node.value.is_object() && !node.value.contains(key)) {
            r.fail(node.path, std::string("missing key '") + key + "'");
        }
    }
    TransferPoint point;
    r.object(node, {
        {"value", [&](auto& n) { point.value = r.number(n); }},
        {"rgba", [&](auto& n) { point.rgba = r.vec<4>(n, kUnit); }},
    });
    return point;
}

void readTransfer(const Reader& r, const Node& node, TransferSettings& t) {
    r.object(node, {
        {"domain", [&](auto& n) {
             auto d = r.vec<2>(n);
             if (!(d[0] < d[1])) {
                 r.fail(n.path, "expected [lo, hi] with lo < hi, got [" + formatNumber(d[0]) +
                                    ", " + formatNumber(d[1]) + "]");
             }
             t.domain = d;
         }},
        {"lut_size", [&](auto& n) { t.lut_size = r.integer(n, 2, 65536); }},
        {"points", [&](auto& n) {
             r.array(n, 2, 65536, "points");
             std::vector<TransferPoint> points;
             for (std::size_t i = 0; i < n.value.size(); ++i) {
                 TransferPoint point = readTransferPoint(r, n.at(i));
                 if (!points.empty() && !(point.value > points.back().value)) {
                     r.fail(n.at(i).path + ".value",
                            "points must be sorted by value: " + formatNumber(point.value) +
                                " after " + formatNumber(points.back().value));
                 }
                 points.push_back(point);
             }
             t.points = std::move(points);
         }},
        {"color_by_period", [&](auto& n) { t.color_by_period = r.boolean(n); }},
        {"period_palette", [&](auto& n) {
             r.array(n, 0, kMaxPaletteColours, "colours");
             std::vector<Vec3> palette;
             for (std::size_t i = 0; i < n.value.size(); ++i) {
                 palette.push_back(r.vec<3>(n.at(i), kUnit));
             }
             t.period_palette = std::move(palette);
         }},
    });
}

Light readLight(const Reader& r, const Node& node) {
    Light light;  // missing keys keep the Light defaults
    r.object(node, {
        {"direction", [&](auto& n) { light.direction = r.vec<3>(n); }},
        {"color", [&](auto& n) { light.color = r.vec<3>(n, kUnit); }},
        {"intensity", [&](auto& n) { light.intensity = r.number(n, kNonNegative); }},
    });
    double len = length3(light.direction);
    if (!(len > 0) || !std::isfinite(len)) {
        r.fail(node.path + ".direction",
               "expected a non-zero finite vector, got " + formatVec3(light.direction));
    }
    for (double& d : light.direction) d /= len;
    return light;
}

void readShading(const Reader& r, const Node& node, ShadingSettings& s) {
    r.object(node, {
        {"model", [&](auto& n) { s.model = r.enumeration(n, kShadingNames); }},
        {"ambient", [&](auto& n) { s.ambient = r.number(n, kNonNegative); }},
        {"diffuse", [&](auto& n) { s.diffuse = r.number(n, kNonNegative); }},
        {"specular", [&](auto& n) { s.specular = r.number(n, kNonNegative); }},
        {"shininess", [&](auto& n) { s.shininess = r.number(n, {1, 10000}); }},
        {"gradient_reference", [&](auto& n) { s.gradient_reference = r.number(n, kPositive); }},
        {"headlight", [&](auto& n) { s.headlight = r.boolean(n); }},
        {"lights", [&](auto& n) {
             r.array(n, 0, kMaxLights, "lights");
             std::vector<Light> lights;
             for (std::size_t i = 0; i < n.value.size(); ++i) {
                 lights.push_back(readLight(r, n.at(i)));
             }
             s.lights = std::move(lights);
         }},
    });
}

void readRender(const Reader& r, const Node& node, RenderSettings& s) {
    r.object(node, {
        {"mode", [&](auto& n) { s.mode = r.enumeration(n, kModeNames); }},
        {"order", [&](auto& n) { s.order = r.enumeration(n, kOrderNames); }},
        {"step", [&](auto& n) { s.step = r.number(n, {0.01, 16}); }},
        {"jitter", [&](auto& n) { s.jitter = r.boolean(n); }},
        {"early_termination", [&](auto& n) {
             s.early_termination = r.number(n, {0, 1, true, false});
         }},
        {"iso_value", [&](auto& n) { s.iso_value = r.number(n); }},
        {"skip_empty", [&](auto& n) { s.skip_empty = r.boolean(n); }},
        {"macro_cell", [&](auto& n) {
             const int m = r.integer(n, 2, 64);
             if (m & (m - 1)) r.fail(n.path, "expected a power of two (2, 4, 8, 16, 32 or 64), got " + std::to_string(m));
             s.macro_cell = m;
         }},
        {"width", [&](auto& n) { s.width = r.integer(n, 1, 16384); }},
        {"height", [&](auto& n) { s.height = r.integer(n, 1, 16384); }},
        {"background", [&](auto& n) { s.background = r.vec<3>(n, kUnit); }},
    });
}

// Per-key reading and per-value checks; no checks that span keys.
Scene readScene(const json& j, const Scene& base, const Reader& r) {
    if (!j.is_object()) r.fail("", "expected a JSON object at the top level, got " + describe(j));
    Scene s = base;
    r.object({j, ""}, {
        {"fractal", [&](auto& n) { readFractal(r, n, s.fractal); }},
        {"lattice", [&](auto& n) { readLattice(r, n, s.lattice); }},
        {"camera", [&](auto& n) { readCamera(r, n, s.camera); }},
        {"transfer", [&](auto& n) { readTransfer(r, n, s.transfer); }},
        {"shading", [&](auto& n) { readShading(r, n, s.shading); }},
        {"render", [&](auto& n) { readRender(r, n, s.render); }},
    });
    return s;
}
// clang-format on

// Checks between keys: run on the merged scene, because either key may come
// from the base (the defaults or an earlier file).
void validateScene(const Scene& s, const Reader& r) {
    const auto& l = s.lattice;
    long long voxels = 1;
    for (int d : l.dims) voxels *= d;
    if (voxels > kMaxVoxels) {
        r.fail("lattice.dims", std::to_string(l.dims[0]) + " x " + std::to_string(l.dims[1]) +
                                   " x " + std::to_string(l.dims[2]) + " = " +
                                   std::to_string(voxels) + " voxels, more than the " +
                                   std::to_string(kMaxVoxels) + " allowed");
    }
    for (std::size_t i = 0; i < 3; ++i) {
        if (!(l.box_max[i] > l.box_min[i])) {
            r.fail(indexPath("lattice.box_max", i),
                   "must be greater than lattice.box_min[" + std::to_string(i) + "] (" +
                       formatNumber(l.box_min[i]) + "), got " + formatNumber(l.box_max[i]));
        }
    }

    const auto& c = s.camera;
    Vec3 view{c.target[0] - c.eye[0], c.target[1] - c.eye[1], c.target[2] - c.eye[2]};
    double viewLength = length3(view);
    if (!(viewLength > 1e-9)) r.fail("camera.eye", "must differ from camera.target");
    double upLength = length3(c.up);
    if (!(upLength > 0)) r.fail("camera.up", "must not be the zero vector");
    if (length3(cross(c.up, view)) <= kParallelTolerance * upLength * viewLength) {
        r.fail("camera.up",
               "must not be parallel to the view direction (camera.target - camera.eye)");
    }
    // The ray caster counts samples from the eye in float and int
    // (t = (k + jitter) * step). The inner samples' t must stay inside the
    // ray's [t_in, t_out] for skipping to be exact (fv_macro_run): they lie
    // half a step inside, and the five roundings between t_in and an inner
    // t lose at most 5 * 2^-24 * N steps at N samples from the eye, under half
    // a step while N <= 2^20. So a camera further than 2^20 samples away is refused.
    // The bound is conservative (the largest voxels-per-world of the three
    // axes, the farthest corner, the whole half diagonal of an orthographic
    // image), and kept 2^12 samples clear of the limit for the float rounding
    // of the ray's exit.
    {
        double far = 0, voxels_per_world = 0;
        for (int corner = 0; corner < 8; ++corner) {
            Vec3 d;
            for (std::size_t a = 0; a < 3; ++a) d[a] = ((corner >> a) & 1 ? l.box_max[a] : l.box_min[a]) - c.eye[a];
            far = std::max(far, length3(d));
        }
        if (c.projection == Projection::Orthographic) {
            const double half_h = c.ortho_height / 2, half_w = half_h * s.render.width / s.render.height;
            far += std::sqrt(half_h * half_h + half_w * half_w);
        }
        for (std::size_t a = 0; a < 3; ++a)
            voxels_per_world = std::max(voxels_per_world, (l.dims[a] - 1) / (l.box_max[a] - l.box_min[a]));
        const double samples = far * voxels_per_world / s.render.step;
        if (!(samples <= kMaxSamplesFromEye - 4096)) {
            const std::string count = samples < 1e15 ? std::to_string(std::llround(samples)) : formatNumber(samples);
            r.fail("camera.eye", "the far side of the volume is up to " + count +
                                     " samples from the camera at render.step " + formatNumber(s.render.step) +
                                     ", more than the " + std::to_string(std::llround(kMaxSamplesFromEye)) +
                                     " the ray caster can count exactly: move the camera closer or raise "
                                     "render.step");
        }
    }

    const auto& slice = s.fractal.slice;
    if (slice.origin && !slice.axes) {
        r.fail("fractal.slice.origin", "only allowed together with fractal.slice.axes");
    }
    if (slice.axes) {
        const std::pair<const char*, const Vec4*> axes[] = {
            {"u", &slice.axes->u}, {"v", &slice.axes->v}, {"w", &slice.axes->w}};
        for (const auto& [name, a] : axes) {
            double n = dot(*a, *a);
            if (std::abs(n - 1) > kOrthonormalTolerance) {
                r.fail(std::string("fractal.slice.axes.") + name,
                       std::string("axes must be orthonormal: |") + name +
                           "|^2 = " + formatNumber(n) + ", expected 1");
            }
        }
        for (std::size_t i = 0; i < 3; ++i) {
            for (std::size_t k = i + 1; k < 3; ++k) {
                double d = dot(*axes[i].second, *axes[k].second);
                if (std::abs(d) > kOrthonormalTolerance) {
                    r.fail("fractal.slice.axes", std::string("axes must be orthonormal: ") +
                                                     axes[i].first + " . " + axes[k].first + " = " +
                                                     formatNumber(d) + ", expected 0");
                }
            }
        }
    }

    const auto& sh = s.shading;
    std::size_t maxLights = kMaxLights - (sh.headlight ? 1 : 0);
    if (sh.lights.size() > maxLights) {
        r.fail("shading.lights",
               "at most " + std::to_string(maxLights) + " lights with shading.headlight " +
                   (sh.headlight ? "true" : "false") + " (" + std::to_string(kMaxLights) +
                   " in all), got " + std::to_string(sh.lights.size()));
    }

    if (s.transfer.points.size() < 2) r.fail("transfer.points", "at least 2 points are needed");
    if (s.transfer.color_by_period && s.transfer.period_palette.empty()) {
        r.fail("transfer.period_palette",
               "needs at least one colour while transfer.color_by_period is true");
    }
}

template <std::size_t N>
ordered_json toJson(const std::array<double, N>& a) {
    ordered_json out = ordered_json::array();
    for (double d : a) out.push_back(d);
    return out;
}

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

std::string readTextFile(const std::filesystem::path& path) {
    std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "rb"),
                                                         &std::fclose);
    if (!file)
        throw InputError(path.string() + ": cannot open scene file: " + std::strerror(errno));
    std::string text;
    char buffer[65536];
    std::size_t n;
    while ((n = std::fread(buffer, 1, sizeof buffer, file.get())) > 0) text.append(buffer, n);
    // Reading a directory "opens" fine on Linux and fails here with EISDIR.
    if (std::ferror(file.get())) {
        throw InputError(path.string() + ": cannot read scene file: " + std::strerror(errno));
    }
    return text;
}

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

// Compact one-line form: `[1.0, 2.0]`, `{"value": 0.4, "rgba": [...]}`.
std::string inlineJson(const ordered_json& v) {
    if (v.is_array()) {
        std::string out = "[";
        for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + inlineJson(v[i]);
        return out + "]";
    }
    if (v.is_object()) {
        std::string out = "{";
        bool first = true;
        for (const auto& [key, value] : v.items()) {
            out += (first ? "" : ", ") + json(key).dump() + ": " + inlineJson(value);
            first = false;
        }
        return out + "}";
    }
    return v.dump();
}

// Objects one key per line; an array on one line when it fits, else one
// element per line (each element inline if it fits).
void writePretty(const ordered_json& v, std::size_t indent, std::string& out) {
    constexpr std::size_t kWidth = 100;
    const std::string pad(indent, ' ');
    if (v.is_object() && !v.empty()) {
        out += "{\n";
        std::size_t i = 0;
        for (const auto& [key, value] : v.items()) {
            out += pad + "  " + json(key).dump() + ": ";
            writePretty(value, indent + 2, out);
            out += ++i < v.size() ? ",\n" : "\n";
        }
        out += pad + "}";
        return;
    }
    if (v.is_array() && !v.empty()) {
        std::string line = inlineJson(v);
        bool nested =
            std::any_of(v.begin(), v.end(), [](const auto& e) { return e.is_structured(); });
        if (!nested && indent + line.size() <= kWidth) {
            out += line;
            return;
        }
        out += "[\n";
        for (std::size_t i = 0; i < v.size(); ++i) {
            out += pad + "  ";
            std::string element = inlineJson(v[i]);
            if (indent + 2 + element.size() <= kWidth) {
                out += element;
            } else {
                writePretty(v[i], indent + 2, out);
            }
            out += i + 1 < v.size() ? ",\n" : "\n";
        }
        out += pad + "]";
        return;
    }
    out += inlineJson(v);
}

}  // namespace

std::string sceneJsonText(const Scene& scene) {
    std::string out;
    writePretty(sceneToJson(scene), 0, out);
    return out + "\n";
}

nlohmann::ordered_json sceneToJson(const Scene& s) {
    const auto& f = s.fractal;
    ordered_json axes = nullptr;
    if (f.slice.axes) {
        axes = ordered_json::object();
        axes["u"] = toJson(f.slice.axes->u);
        axes["v"] = toJson(f.slice.axes->v);
        axes["w"] = toJson(f.slice.axes->w);
    }
    ordered_json slice = ordered_json::object();
    slice["k"] = f.slice.k;
    slice["rotation_deg"] = toJson(f.slice.rotation_deg);
    slice["axes"] = axes;
    slice["origin"] = f.slice.origin ? toJson(*f.slice.origin) : ordered_json(nullptr);

    ordered_json fractal = ordered_json::object();
    fractal["formula"] = nameOf(kFormulaNames, f.formula);
    fractal["field"] = nameOf(kFieldNames, f.field);
    fractal["c"] = toJson(f.c);
    fractal["max_iterations"] = f.max_iterations;
    fractal["bailout"] = f.bailout;
    fractal["max_period"] = f.max_period;
    fractal["period_tolerance"] = f.period_tolerance;
    fractal["slice"] = slice;

    ordered_json lattice = ordered_json::object();
    lattice["dims"] = s.lattice.dims;
    lattice["box_min"] = toJson(s.lattice.box_min);
    lattice["box_max"] = toJson(s.lattice.box_max);
    lattice["brick_size"] = s.lattice.brick_size;

    const auto& c = s.camera;
    ordered_json camera = ordered_json::object();
    camera["projection"] = nameOf(kProjectionNames, c.projection);
    camera["eye"] = toJson(c.eye);
    camera["target"] = toJson(c.target);
    camera["up"] = toJson(c.up);
    camera["fov_deg"] = c.fov_deg;
    camera["ortho_height"] = c.ortho_height;

    const auto& t = s.transfer;
    ordered_json points = ordered_json::array();
    for (const auto& p : t.points) {
        ordered_json point = ordered_json::object();
        point["value"] = p.value;
        point["rgba"] = toJson(p.rgba);
        points.push_back(point);
    }
    ordered_json palette = ordered_json::array();
    for (const auto& colour : t.period_palette) palette.push_back(toJson(colour));
    ordered_json transfer = ordered_json::object();
    transfer["domain"] = toJson(t.domain);
    transfer["lut_size"] = t.lut_size;
    transfer["points"] = points;
    transfer["color_by_period"] = t.color_by_period;
    transfer["period_palette"] = palette;

    const auto& sh = s.shading;
    ordered_json lights = ordered_json::array();
    for (const auto& l : sh.lights) {
        ordered_json light = ordered_json::object();
        light["direction"] = toJson(l.direction);
        light["color"] = toJson(l.color);
        light["intensity"] = l.intensity;
        lights.push_back(light);
    }
    ordered_json shading = ordered_json::object();
    shading["model"] = nameOf(kShadingNames, sh.model);
    shading["ambient"] = sh.ambient;
    shading["diffuse"] = sh.diffuse;
    shading["specular"] = sh.specular;
    shading["shininess"] = sh.shininess;
    shading["gradient_reference"] = sh.gradient_reference;
    shading["headlight"] = sh.headlight;
    shading["lights"] = lights;

    const auto& r = s.render;
    ordered_json render = ordered_json::object();
    render["mode"] = nameOf(kModeNames, r.mode);
    render["order"] = nameOf(kOrderNames, r.order);
    render["step"] = r.step;
    render["jitter"] = r.jitter;
    render["early_termination"] = r.early_termination;
    render["iso_value"] = r.iso_value;
    render["skip_empty"] = r.skip_empty;
    render["macro_cell"] = r.macro_cell;
    render["width"] = r.width;
    render["height"] = r.height;
    render["background"] = toJson(r.background);

    ordered_json out = ordered_json::object();
    out["fractal"] = fractal;
    out["lattice"] = lattice;
    out["camera"] = camera;
    out["transfer"] = transfer;
    out["shading"] = shading;
    out["render"] = render;
    return out;
}

Scene sceneFromJson(const nlohmann::json& j, const Scene& base, const std::string& source) {
    Reader reader(source);
    Scene s = readScene(j, base, reader);
    validateScene(s, reader);
    return s;
}

Scene loadSceneFile(const std::filesystem::path& path, const Scene& base) {
    const std::string name = path.string();
    if (std::error_code ec; std::filesystem::is_directory(path, ec)) {
        throw InputError(name + ": cannot read scene file: it is a directory");
    }
    const std::string text = readTextFile(path);

    SyntaxChecker checker;
    if (!json::sax_parse(text, &checker)) {
        if (!checker.duplicate().empty()) {
            throw InputError(name + ": duplicate key '" + checker.duplicate() + "'");
        }
        TextPosition at = positionOf(text, checker.errorOffset());
        throw InputError(name + ":" + std::to_string(at.line) + ":" + std::to_string(at.column) +
                         ": malformed JSON: " + checker.error());
    }
    json doc;
    try {
        doc = json::parse(text);
    } catch (const json::exception& e) {  // the checker accepted it; kept as a safety net
        throw InputError(name + ": malformed JSON: " + e.what());
    }
    if (!doc.is_object()) {
        throw InputError(name + ": the top level must be a JSON object, got " + describe(doc));
    }
    return sceneFromJson(doc, base, name);
}

void applySceneOverride(nlohmann::json& doc, const std::string& assignment) {
    const std::string source = "--set " + assignment;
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
        if (components.back().empty()) fail("empty component in key path '" + keyPath + "'");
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
                fail("'" + component + "' is not an index: " +
                     (walked.empty() ? "the document" : walked) + " is an array");
            }
            std::size_t index = 0;
            auto [end, ec] =
                std::from_chars(component.data(), component.data() + component.size(), index);
            if (ec != std::errc() || index > node->size()) {
                fail("index " + component + " is out of range: " + walked + " has " +
                     std::to_string(node->size()) +
                     " element(s) (an index equal to the size appends)");
            }
            if (index == node->size()) node->push_back(nullptr);
            node = &(*node)[index];
        } else if (node->is_object()) {
            node = &(*node)[component];
        } else {
            fail(walked + " is " + kindOf(*node) + ", it has no key '" + component + "'");
        }
        walked = walked.empty() ? component : walked + "." + component;
    }

    // JSON if it parses (numbers, booleans, arrays, objects, "quoted"), else the
    // raw text as a string, so enum values need no shell-escaped quotes.
    json value = json::parse(text, nullptr, /*allow_exceptions=*/false);
    *node = value.is_discarded() ? json(text) : std::move(value);
}

Scene applySceneOverrides(const Scene& base, const std::vector<std::string>& assignments) {
    if (assignments.empty()) return base;
    json doc = json(sceneToJson(base));
    Scene s = base;
    for (const auto& assignment : assignments) {
        applySceneOverride(doc, assignment);
        s = readScene(doc, s, Reader("--set " + assignment));
    }
    validateScene(
        s, Reader(assignments.size() == 1 ? "--set " + assignments.front() : std::string("--set")));
    return s;
}

}  // namespace fracvol
