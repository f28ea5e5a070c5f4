// Scene -> JSON: every key, in the order docs/scene.md describes them, and the
// text form for people (`fracvol scene --print-default`).
#include <algorithm>

#include "host/scene/scene_enums.h"
#include "host/scene/scene_json.h"

namespace fracvol {
namespace {

using nlohmann::json;
using nlohmann::ordered_json;
using scene_io::nameOf;
using namespace scene_io;  // the enum tables

template <std::size_t N>
ordered_json toJson(const std::array<double, N>& a) {
    ordered_json out = ordered_json::array();
    for (double d : a) out.push_back(d);
    return out;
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
    fractal["precision"] = nameOf(kPrecisionNames, f.precision);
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
    render["lod"] = r.lod;
    render["lod_bias"] = r.lod_bias;

    const auto& v = s.volume;
    ordered_json volume = ordered_json::object();
    volume["source"] = nameOf(kVolumeSourceNames, v.source);
    volume["path"] = v.path;
    if (v.raw) {
        ordered_json raw = ordered_json::object();
        raw["dims"] = v.raw->dims;
        raw["type"] = v.raw->type;
        raw["byte_order"] = v.raw->byte_order;
        raw["spacing"] = toJson(v.raw->spacing);
        raw["header_bytes"] = v.raw->header_bytes;
        volume["raw"] = raw;
    } else {
        volume["raw"] = nullptr;
    }
    volume["window"] = v.window ? toJson(*v.window) : ordered_json(nullptr);
    volume["preset"] = v.preset;
    volume["colormap"] = v.colormap;

    ordered_json out = ordered_json::object();
    out["volume"] = volume;
    out["fractal"] = fractal;
    out["lattice"] = lattice;
    out["camera"] = camera;
    out["transfer"] = transfer;
    out["shading"] = shading;
    out["render"] = render;
    return out;
}

}  // namespace fracvol
