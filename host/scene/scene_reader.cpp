// The scene's section readers (one table of keys per object) and the checks
// that span keys.
#include "host/scene/scene_reader.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "host/scene/scene_enums.h"

namespace fracvol::scene_io {
namespace {

// Limits that are not obvious from the ranges below.
constexpr long long kMaxVoxels = 2147483647;  // 2^31 - 1: voxel indices stay in a signed int
constexpr int kMaxDim = 2048;                  // voxels per axis of a lattice made whole
constexpr int kMaxLodDim = 1 << 30;            // ... of a multi-resolution (virtual) lattice
constexpr std::size_t kMaxLights = 4;         // counting the headlight
// One colour per period 1..max_period (<= 255), with room to spare.
constexpr std::size_t kMaxPaletteColours = 256;
constexpr double kOrthonormalTolerance = 1e-6;
constexpr double kMaxSamplesFromEye = 1048576;  // 2^20: see validateScene
constexpr double kParallelTolerance = 1e-6;  // |sin| of the angle between camera up and view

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
        {"k", [&](auto& n) { s.k = r.number(n, kCoordinate); }},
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
                 s.origin = r.vec<4>(n, kCoordinate);
             }
         }},
    });
}

template <std::size_t N>
std::string nameFrom(const Reader& r, const Node& n, const char* const (&names)[N], bool json_file_allowed) {
    const std::string s = r.string(n, 4096);
    for (const char* name : names)
        if (s == name) return s;
    if (json_file_allowed && s.size() > 5 && s.compare(s.size() - 5, 5, ".json") == 0) return s;
    std::string expected = "expected one of";
    for (std::size_t i = 0; i < N; ++i) expected += std::string(i ? ", \"" : " \"") + names[i] + "\"";
    if (json_file_allowed) expected += ", or a ParaView colormap file (*.json)";
    r.fail(n.path, expected + ", got " + describe(n.value));
}

void readRaw(const Reader& r, const Node& node, RawVolumeSettings& raw) {
    r.object(node, {
        {"dims", [&](auto& n) {
             r.arrayOfSize(n, 3, "integers");
             for (std::size_t i = 0; i < 3; ++i) raw.dims[i] = r.integer(n.at(i), 1, 1 << 20);
         }},
        {"type", [&](auto& n) {
             const std::string t = r.string(n, 16);
             static constexpr const char* kTypes[] = {"uint8", "int8", "uint16", "int16",
                                                      "uint32", "int32", "float32", "float64"};
             if (std::find(std::begin(kTypes), std::end(kTypes), t) == std::end(kTypes))
                 r.fail(n.path, "expected uint8, int8, uint16, int16, uint32, int32, float32 or float64, got " +
                                    describe(n.value));
             raw.type = t;
         }},
        {"byte_order", [&](auto& n) {
             const std::string b = r.string(n, 16);
             if (b != "little" && b != "big") r.fail(n.path, "expected \"little\" or \"big\", got " + describe(n.value));
             raw.byte_order = b;
         }},
        {"spacing", [&](auto& n) { raw.spacing = r.vec<3>(n, kPositive); }},
        {"header_bytes", [&](auto& n) {
             const double h = r.number(n, {0, 1e15});
             if (h != std::floor(h)) r.fail(n.path, "expected a whole number of bytes, got " + formatNumber(h));
             raw.header_bytes = h;
         }},
    });
}

void readVolume(const Reader& r, const Node& node, VolumeSettings& v) {
    r.object(node, {
        {"source", [&](auto& n) { v.source = r.enumeration(n, kVolumeSourceNames); }},
        {"path", [&](auto& n) { v.path = r.string(n, 4096); }},
        {"raw", [&](auto& n) {
             if (n.value.is_null()) {
                 v.raw.reset();
                 return;
             }
             RawVolumeSettings raw = v.raw.value_or(RawVolumeSettings{});
             readRaw(r, n, raw);
             v.raw = raw;
         }},
        {"window", [&](auto& n) {
             if (n.value.is_null()) {
                 v.window.reset();
                 return;
             }
             const auto w = r.vec<2>(n);
             if (!(w[1] > 0)) r.fail(indexPath(n.path, 1), "the window's width must be positive, got " + formatNumber(w[1]));
             v.window = w;
         }},
        {"preset", [&](auto& n) { v.preset = nameFrom(r, n, kPresetNames, false); }},
        {"colormap", [&](auto& n) {
             v.colormap = n.value.is_string() && n.value.template get_ref<const std::string&>().empty()
                              ? std::string() : nameFrom(r, n, kColormapNames, true);
         }},
    });
}

void readFractal(const Reader& r, const Node& node, FractalSettings& f) {
    r.object(node, {
        {"formula", [&](auto& n) { f.formula = r.enumeration(n, kFormulaNames); }},
        {"field", [&](auto& n) { f.field = r.enumeration(n, kFieldNames); }},
        {"c", [&](auto& n) { f.c = r.vec<4>(n, kCoordinate); }},
        {"max_iterations", [&](auto& n) { f.max_iterations = r.integer(n, 1, 100000); }},
        {"bailout", [&](auto& n) { f.bailout = r.number(n, {1, 1e6, true, false}); }},
        {"max_period", [&](auto& n) { f.max_period = r.integer(n, 0, 255); }},
        {"period_tolerance", [&](auto& n) { f.period_tolerance = r.number(n, kPositive); }},
        {"precision", [&](auto& n) { f.precision = r.enumeration(n, kPrecisionNames); }},
        {"slice", [&](auto& n) { readSlice(r, n, f.slice); }},
    });
}

void readLattice(const Reader& r, const Node& node, LatticeSettings& l) {
    r.object(node, {
        {"dims", [&](auto& n) {
             r.arrayOfSize(n, 3, "integers");
             for (std::size_t i = 0; i < 3; ++i) l.dims[i] = r.integer(n.at(i), 2, kMaxLodDim);
         }},
        {"box_min", [&](auto& n) { l.box_min = r.vec<3>(n, kCoordinate); }},
        {"box_max", [&](auto& n) { l.box_max = r.vec<3>(n, kCoordinate); }},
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
        {"eye", [&](auto& n) { c.eye = r.vec<3>(n, kCoordinate); }},
        {"target", [&](auto& n) { c.target = r.vec<3>(n, kCoordinate); }},
        {"up", [&](auto& n) { c.up = r.vec<3>(n, kCoordinate); }},
        {"fov_deg", [&](auto& n) { c.fov_deg = r.number(n, {0, 170, true, true}); }},
        {"ortho_height", [&](auto& n) { c.ortho_height = r.number(n, {0, kMaxCoordinate, true, false}); }},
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
        {"direction", [&](auto& n) { light.direction = r.vec<3>(n, kCoordinate); }},
        {"color", [&](auto& n) { light.color = r.vec<3>(n, kUnit); }},
        {"intensity", [&](auto& n) { light.intensity = r.number(n, kNonNegative); }},
    });
    double len = length3(light.direction);
    if (!(len > 0) || !std::isfinite(len)) {
        r.fail(node.path + ".direction",
               "expected a non-zero finite vector, got " + formatVec3(light.direction));
    }
    // A direction already of unit length (within rounding) is kept as it is: dividing by a
    // length of 1 +- an ulp moves the last digits, and a scene written by `scene --check` or
    // --print-default would then not read back as written (found by tests/fuzz/scene_file_fuzz).
    if (std::fabs(len - 1) > 8 * std::numeric_limits<double>::epsilon())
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
        {"lod", [&](auto& n) { s.lod = r.boolean(n); }},
        {"lod_bias", [&](auto& n) { s.lod_bias = r.number(n, {-8, 8}); }},
    });
}

// clang-format on

}  // namespace

// clang-format off
// Per-key reading and per-value checks; no checks that span keys.
Scene readScene(const json& j, const Scene& base, const Reader& r) {
    if (!j.is_object()) r.fail("", "expected a JSON object at the top level, got " + describe(j));
    Scene s = base;
    r.object({j, ""}, {
        {"volume", [&](auto& n) { readVolume(r, n, s.volume); }},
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
    if (s.volume.source == VolumeSource::File && s.volume.path.empty())
        r.fail("volume.path", "volume.source \"file\" needs a path (a volume file or a DICOM directory)");
    const auto& l = s.lattice;
    // a multi-resolution render makes only the bricks a view needs (docs/lod.md): the lattice is
    // virtual, and double precision takes over where float cannot resolve its spacing
    const bool lod = s.render.lod;
    for (std::size_t i = 0; i < 3 && !lod; ++i)
        if (l.dims[i] > kMaxDim)
            r.fail(indexPath("lattice.dims", i), std::to_string(l.dims[i]) + " voxels, more than the " +
                                                     std::to_string(kMaxDim) +
                                                     " a lattice made whole allows (render.lod: true renders "
                                                     "larger virtual lattices)");
    long long voxels = 1;
    for (int d : l.dims) voxels *= lod ? 1 : d;  // each at most kMaxDim without levels: no overflow
    if (voxels > kMaxVoxels && !lod) {        r.fail("lattice.dims", std::to_string(l.dims[0]) + " x " + std::to_string(l.dims[1]) +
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
        // The kernels place voxels in float (box_min + i * spacing): a spacing
        // under 2^-20 of the coordinates' magnitude (8 ulps) or near float's
        // smallest normal number leaves neighbouring voxels that coincide.
        const double spacing = (l.box_max[i] - l.box_min[i]) / (l.dims[i] - 1);
        const double magnitude = std::max(std::fabs(l.box_min[i]), std::fabs(l.box_max[i]));
        if (!(spacing >= 1e-30 && (lod || spacing >= std::ldexp(magnitude, -20)))) {
            r.fail(indexPath("lattice.box_max", i),
                   "the box is too narrow for where it lies: a voxel spacing of " + formatNumber(spacing) +
                       " at coordinates of magnitude " + formatNumber(magnitude) +
                       " cannot be resolved in single precision (it must be at least 2^-20 of the magnitude "
                       "and 1e-30)");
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
        double far = 0, voxels_per_world = 0, ortho_extra = 0;
        for (int corner = 0; corner < 8; ++corner) {
            Vec3 d;
            for (std::size_t a = 0; a < 3; ++a) d[a] = ((corner >> a) & 1 ? l.box_max[a] : l.box_min[a]) - c.eye[a];
            far = std::max(far, length3(d));
        }
        if (c.projection == Projection::Orthographic) {
            const double half_h = c.ortho_height / 2, half_w = half_h * s.render.width / s.render.height;
            ortho_extra = std::sqrt(half_h * half_h + half_w * half_w);
        }
        for (std::size_t a = 0; a < 3; ++a)
            voxels_per_world = std::max(voxels_per_world, (l.dims[a] - 1) / (l.box_max[a] - l.box_min[a]));
        const double box_samples = far * voxels_per_world / s.render.step;
        const double samples = (far + ortho_extra) * voxels_per_world / s.render.step;
        const double limit = kMaxSamplesFromEye - 4096;
        if (!lod && !(samples <= limit) && box_samples <= limit) {
            // the box alone is near enough: the orthographic image is what is too large
            r.fail("camera.ortho_height", "an orthographic image of height " + formatNumber(c.ortho_height) +
                                              " puts its corner rays up to " + formatNumber(samples) +
                                              " samples from the volume at render.step " +
                                              formatNumber(s.render.step) + ", more than the " +
                                              std::to_string(std::llround(kMaxSamplesFromEye)) +
                                              " the ray caster can count exactly: lower camera.ortho_height");
        }
        if (!lod && !(samples <= limit)) {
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
    {
        // The kernels classify v at (v - lo) * scale in float: lo and hi must
        // differ there, hi - lo must not overflow, and the scale must be a
        // normal float.
        const auto& d = s.transfer.domain;
        const float lo = static_cast<float>(d[0]), hi = static_cast<float>(d[1]);
        const float width = hi - lo;
        const float scale = static_cast<float>((s.transfer.lut_size - 1) / (d[1] - d[0]));
        if (!(lo < hi) || !std::isfinite(width) || !std::isfinite(scale) ||
            !(scale >= std::numeric_limits<float>::min())) {
            r.fail("transfer.domain", "[" + formatNumber(d[0]) + ", " + formatNumber(d[1]) +
                                          "] cannot be classified in single precision: its ends must differ as floats "
                                          "and hi - lo must stay below 3.4e38");
        }
    }
    if (s.transfer.color_by_period && s.transfer.period_palette.empty()) {
        r.fail("transfer.period_palette",
               "needs at least one colour while transfer.color_by_period is true");
    }
}

}  // namespace fracvol::scene_io
