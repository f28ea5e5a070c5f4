#include "host/volume/presets.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "host/common/error.h"
#include "host/volume/file_bytes.h"

namespace fracvol::volume {
namespace {

using Stops = std::vector<std::pair<double, Vec3>>;

Vec3 hex(unsigned rgb) { return {((rgb >> 16) & 255) / 255.0, ((rgb >> 8) & 255) / 255.0, (rgb & 255) / 255.0}; }

Stops evenly(std::initializer_list<unsigned> colours) {
    Stops out;
    const double n = double(colours.size() - 1);
    int i = 0;
    for (unsigned c : colours) out.push_back({i++ / n, hex(c)});
    return out;
}

// matplotlib's viridis, magma and inferno at nine even stops; Moreland's cool-warm at five
Colormap builtIn(const std::string& name) {
    if (name == "grayscale") return {name, {{0.0, {0, 0, 0}}, {1.0, {1, 1, 1}}}};
    if (name == "viridis")
        return {name, evenly({0x440154, 0x472d7b, 0x3b528b, 0x2c728e, 0x21918c, 0x28ae80, 0x5ec962, 0xaddc30, 0xfde725})};
    if (name == "magma")
        return {name, evenly({0x000004, 0x1c1044, 0x51127c, 0x832681, 0xb73779, 0xe75263, 0xfc8961, 0xfec287, 0xfcfdbf})};
    if (name == "inferno")
        return {name, evenly({0x000004, 0x1f0c48, 0x550f6d, 0x88226a, 0xba3655, 0xe35933, 0xf98e09, 0xf9cb35, 0xfcffa4})};
    if (name == "cool-warm")
        return {name, {{0.0, {0.230, 0.299, 0.754}}, {0.25, {0.552, 0.690, 0.996}}, {0.5, {0.865, 0.865, 0.865}},
                       {0.75, {0.958, 0.604, 0.482}}, {1.0, {0.706, 0.016, 0.150}}}};
    return {};
}

Colormap paraViewColormap(const std::string& path) {
    const auto bytes = readWholeFile(path, 16u << 20);
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(bytes.begin(), bytes.end());
    } catch (const nlohmann::json::exception& e) {
        throw InputError(path + ": not a ParaView colormap: malformed JSON (" + e.what() + ")");
    }
    const nlohmann::json* map = &j;
    if (j.is_array()) {
        if (j.empty()) throw InputError(path + ": not a ParaView colormap: an empty list");
        map = &j[0];
    }
    if (!map->is_object() || !map->contains("RGBPoints") || !(*map)["RGBPoints"].is_array())
        throw InputError(path + ": not a ParaView colormap: no \"RGBPoints\" list (ParaView's JSON colormap "
                                "files hold [{\"Name\": ..., \"RGBPoints\": [x, r, g, b, ...]}])");
    const auto& rgb = (*map)["RGBPoints"];
    if (rgb.size() < 8 || rgb.size() % 4 != 0)
        throw InputError(path + ": RGBPoints must hold x, r, g, b for at least two points, got " +
                         std::to_string(rgb.size()) + " numbers");
    Stops raw;
    for (std::size_t i = 0; i < rgb.size(); i += 4) {
        std::array<double, 4> v{};
        for (std::size_t k = 0; k < 4; ++k) {
            if (!rgb[i + k].is_number() || !std::isfinite(rgb[i + k].get<double>()))
                throw InputError(path + ": RGBPoints[" + std::to_string(i + k) + "] is not a finite number");
            v[k] = rgb[i + k].get<double>();
        }
        for (std::size_t k = 1; k < 4; ++k)
            if (v[k] < 0 || v[k] > 1)
                throw InputError(path + ": RGBPoints[" + std::to_string(i + k) + "] = " + std::to_string(v[k]) +
                                 ": colours must lie in [0, 1]");
        if (!raw.empty() && v[0] < raw.back().first)
            throw InputError(path + ": RGBPoints must be sorted by x; x = " + std::to_string(v[0]) + " after " +
                             std::to_string(raw.back().first));
        raw.push_back({v[0], {v[1], v[2], v[3]}});
    }
    const double lo = raw.front().first, hi = raw.back().first;
    if (!(hi > lo)) throw InputError(path + ": RGBPoints span no range of x");
    for (auto& p : raw) p.first = (p.first - lo) / (hi - lo);
    std::string name = path;
    if (map->contains("Name") && (*map)["Name"].is_string()) name = (*map)["Name"].get<std::string>();
    return {name, raw};
}

// Opacity (per step of the smallest voxel spacing) over t in [0, 1] of the window.
using Curve = std::vector<std::pair<double, double>>;

// From the data: the window spans the values up to the 99.9th percentile (a few hot voxels do not
// squeeze the rest), and opacity starts just below Otsu's threshold, which separates the object
// from the background in CT, MRI and microscopy alike.
struct DataWindow {
    std::array<double, 2> window;
    double threshold;  // Otsu's, as t in [0, 1]
};
DataWindow dataWindow(const VolumeStats& s) {
    double lo = s.min, hi = s.percentile(0.999);
    if (!(hi > lo)) hi = s.max;
    if (!(hi > lo)) hi = lo + 1;
    const double t = std::clamp((s.otsuThreshold() - lo) / (hi - lo), 0.02, 0.9);
    return {{lo, hi}, t};
}

double curveAt(const Curve& c, double t) {
    if (t <= c.front().first) return c.front().second;
    for (std::size_t i = 1; i < c.size(); ++i)
        if (t <= c[i].first) {
            const double u = (t - c[i - 1].first) / (c[i].first - c[i - 1].first);
            return c[i - 1].second + u * (c[i].second - c[i - 1].second);
        }
    return c.back().second;
}

std::array<double, 2> hounsfield(double lo, double hi) { return {lo, hi}; }
double tOf(double hu, const std::array<double, 2>& w) { return (hu - w[0]) / (w[1] - w[0]); }

}  // namespace

Vec3 Colormap::at(double t) const {
    if (points.empty()) return {1, 1, 1};
    if (t <= points.front().first) return points.front().second;
    for (std::size_t i = 1; i < points.size(); ++i)
        if (t <= points[i].first) {
            const double span = points[i].first - points[i - 1].first;
            const double u = span > 0 ? (t - points[i - 1].first) / span : 1.0;
            Vec3 c;
            for (int k = 0; k < 3; ++k) c[k] = points[i - 1].second[k] + u * (points[i].second[k] - points[i - 1].second[k]);
            return c;
        }
    return points.back().second;
}

Colormap colormapNamed(const std::string& name) {
    if (name.size() > 5 && name.compare(name.size() - 5, 5, ".json") == 0) return paraViewColormap(name);
    Colormap c = builtIn(name);
    if (c.points.empty())
        throw InputError("volume.colormap \"" + name + "\": expected grayscale, viridis, magma, inferno, cool-warm or a "
                         "ParaView colormap file (*.json)");
    return c;
}

ResolvedPreset resolvePreset(const std::string& requested, const VolumeHeader& header, const VolumeStats& stats,
                             const std::optional<std::array<double, 2>>& window_override, const std::string& colormap) {
    std::string name = requested;
    const bool hounsfield_units = header.units == "HU" || header.modality == "CT";
    if (name == "auto") name = hounsfield_units ? "ct-bone" : header.modality == "MR" ? "mri-t1-head" : "grayscale-ramp";

    ResolvedPreset out;
    out.name = name;
    Curve opacity;
    Colormap colours;
    if (name == "ct-bone") {
        out.window = hounsfield(-600, 1400);
        opacity = {{0, 0}, {tOf(150, out.window), 0}, {tOf(400, out.window), 0.25}, {1, 0.9}};
        colours = {"bone", {{0, {0.55, 0.35, 0.25}}, {tOf(400, out.window), {0.93, 0.85, 0.72}}, {1, {1, 1, 0.97}}}};
    } else if (name == "ct-soft-tissue") {
        out.window = hounsfield(-500, 500);
        opacity = {{0, 0}, {tOf(-300, out.window), 0}, {tOf(-100, out.window), 0.04}, {tOf(60, out.window), 0.1},
                   {tOf(300, out.window), 0.5}, {1, 0.8}};
        colours = {"flesh", {{0, {0.45, 0.2, 0.12}}, {tOf(-100, out.window), {0.85, 0.55, 0.42}},
                             {tOf(60, out.window), {0.8, 0.3, 0.25}}, {1, {1, 0.98, 0.92}}}};
    } else if (name == "ct-angio") {
        out.window = hounsfield(0, 800);
        opacity = {{0, 0}, {tOf(150, out.window), 0}, {tOf(250, out.window), 0.2}, {tOf(500, out.window), 0.5}, {1, 0.9}};
        colours = {"angio", {{0, {0.35, 0.02, 0.02}}, {tOf(250, out.window), {0.85, 0.12, 0.08}},
                             {tOf(500, out.window), {1, 0.7, 0.55}}, {1, {1, 1, 1}}}};
    } else if (name == "mri-t1-head" || name == "grayscale-ramp") {
        const DataWindow d = dataWindow(stats);
        out.window = d.window;
        const double t = d.threshold;
        opacity = {{0, 0}, {0.8 * t, 0}, {t, name == "mri-t1-head" ? 0.06 : 0.08}, {1, 0.6}};
        colours = builtIn("grayscale");
        if (name == "grayscale-ramp") colours.points = {{0, {0.35, 0.33, 0.3}}, {t, {0.75, 0.72, 0.66}}, {1, {1, 1, 1}}};
    } else {
        throw InputError("volume.preset \"" + requested + "\": no such preset");
    }
    if (window_override) {
        const auto& w = *window_override;
        out.window = {w[0] - w[1] / 2, w[0] + w[1] / 2};
    }
    if (!colormap.empty()) colours = colormapNamed(colormap);

    // points at 1/64 steps and at every corner of the opacity curve and the colours
    std::vector<double> ts;
    for (int i = 0; i <= 64; ++i) ts.push_back(i / 64.0);
    for (const auto& p : opacity) ts.push_back(std::clamp(p.first, 0.0, 1.0));
    for (const auto& p : colours.points) ts.push_back(std::clamp(p.first, 0.0, 1.0));
    std::sort(ts.begin(), ts.end());
    for (double t : ts) {
        if (!out.points.empty() && t - out.points.back().value < 1e-9) continue;
        const Vec3 c = colours.at(t);
        out.points.push_back({t, {c[0], c[1], c[2], std::clamp(curveAt(opacity, t), 0.0, 1.0)}});
    }
    return out;
}

}  // namespace fracvol::volume
