#include "tools/info_command.h"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <memory>

#include "host/common/error.h"
#include "host/scene/scene_json.h"
#include "host/volume/volume_scene.h"

namespace fracvol::cli {
namespace {

struct InfoOptions {
    std::string path;
    bool json = false;
};

// The nearest patient axis of each index axis, as a three-letter code ("LPS", "RAS", ...): the
// letter names where the index grows towards (DICOM's convention; world is LPS).
std::string orientationCode(const volume::Mat3& d) {
    std::string code;
    for (const auto& axis : d) {
        int best = 0;
        for (int k = 1; k < 3; ++k)
            if (std::fabs(axis[k]) > std::fabs(axis[best])) best = k;
        static constexpr char kPositive[] = {'L', 'P', 'S'}, kNegative[] = {'R', 'A', 'I'};
        code += axis[best] >= 0 ? kPositive[best] : kNegative[best];
    }
    return code;
}

// 32 bins of the histogram as characters of rising ink (log scale), for a glance at its shape
std::string sparkline(const std::vector<std::uint64_t>& histogram) {
    static constexpr char kInk[] = " .:-=+*#%@";
    std::vector<double> bins(32, 0.0);
    for (std::size_t b = 0; b < histogram.size(); ++b) bins[b * 32 / histogram.size()] += double(histogram[b]);
    double top = 0;
    for (double c : bins) top = std::max(top, std::log1p(c));
    std::string out;
    for (double c : bins) out += kInk[top > 0 ? int(std::lround(std::log1p(c) / top * 9)) : 0];
    return out;
}

std::string vec3(const volume::Vec3& v) {
    char buf[128];
    std::snprintf(buf, sizeof buf, "%g x %g x %g", v[0], v[1], v[2]);
    return buf;
}

int run(const InfoOptions& o) {
    Scene scene = defaultScene();
    // a scene file: its volume (volume.raw gives a raw file's layout); else the path is the volume
    if (o.path.size() > 5 && o.path.compare(o.path.size() - 5, 5, ".json") == 0) {
        scene = loadSceneFile(o.path, scene);
        if (scene.volume.source != VolumeSource::File)
            throw InputError(o.path + ": its volume.source is \"fractal\"; `fracvol info` describes volume files");
    } else {
        scene.volume.source = VolumeSource::File;
        scene.volume.path = o.path;
    }
    volume::LoadedVolume l = volume::readSceneVolume(scene);
    // a volume that cannot be rendered (a single slice, NaN values) is still described
    std::string not_renderable;
    try {
        l.scene = volume::sceneForVolume(scene, *l.volume, l.stats);
    } catch (const InputError& e) {
        not_renderable = e.what();
    }
    const volume::VolumeHeader& h = l.volume->header;
    const volume::VolumeStats& s = l.stats;
    const std::uint64_t bytes = l.volume->voxels.size();
    if (o.json) {
        nlohmann::ordered_json j;
        j["path"] = scene.volume.path;
        j["format"] = h.format;
        nlohmann::ordered_json files = nlohmann::ordered_json::array();
        for (const auto& f : h.files) files.push_back(f.string());
        j["files"] = files;
        j["dims"] = h.dims;
        j["voxel_type"] = std::string(volume::voxelTypeName(h.type));
        j["spacing"] = h.spacing;
        j["spacing_known"] = h.spacing_known;
        j["origin"] = h.origin;
        j["direction"] = h.direction;
        j["orientation"] = orientationCode(h.direction);
        j["modality"] = h.modality;
        j["units"] = h.units;
        j["rescale"] = {{"slope", h.rescale_slope}, {"intercept", h.rescale_intercept}};
        j["values"] = {{"min", s.min}, {"max", s.max}, {"mean", s.mean}, {"non_finite", s.non_finite}};
        j["histogram"] = {{"lo", s.min},
                          {"hi", s.max},
                          {"p01", s.percentile(0.01)},
                          {"p50", s.percentile(0.5)},
                          {"p99", s.percentile(0.99)},
                          {"otsu", s.otsuThreshold()},
                          {"bins", s.histogram}};
        j["bytes"] = bytes;
        if (not_renderable.empty())
            j["render"] = {{"preset", l.scene.preset}, {"window", {l.scene.window.lo, l.scene.window.hi}}};
        else
            j["render"] = {{"error", not_renderable}};
        j["read_seconds"] = l.read_seconds;
        j["stats_seconds"] = l.stats_seconds;
        std::fputs((j.dump(2) + "\n").c_str(), stdout);
        return 0;
    }
    std::string files;
    for (std::size_t i = 0; i < h.files.size() && i < 3; ++i) files += (i ? ", " : " (") + h.files[i].filename().string();
    if (h.files.size() > 3) files += ", ...";
    if (!h.files.empty()) files += ")";
    std::printf("%s\n", scene.volume.path.c_str());
    std::printf("  format       %s\n", h.format.c_str());
    std::printf("  files        %zu%s\n", h.files.size(), files.c_str());
    std::printf("  dims         %lld x %lld x %lld\n", static_cast<long long>(h.dims[0]),
                static_cast<long long>(h.dims[1]), static_cast<long long>(h.dims[2]));
    std::printf("  voxel type   %s\n", std::string(volume::voxelTypeName(h.type)).c_str());
    std::printf("  spacing      %s%s\n", vec3(h.spacing).c_str(), h.spacing_known ? "" : " (not stored: 1 assumed)");
    std::printf("  origin       %g, %g, %g\n", h.origin[0], h.origin[1], h.origin[2]);
    std::printf("  orientation  %s (index axes towards; world LPS): i (%g, %g, %g), j (%g, %g, %g), k (%g, %g, %g)\n",
                orientationCode(h.direction).c_str(), h.direction[0][0], h.direction[0][1], h.direction[0][2],
                h.direction[1][0], h.direction[1][1], h.direction[1][2], h.direction[2][0], h.direction[2][1],
                h.direction[2][2]);
    std::printf("  modality     %s\n", h.modality.empty() ? "not stated" : h.modality.c_str());
    if (h.rescale_slope != 1.0 || h.rescale_intercept != 0.0)
        std::printf("  rescale      value = %g x stored + %g%s\n", h.rescale_slope, h.rescale_intercept,
                    h.units.empty() ? "" : (" " + h.units).c_str());
    std::printf("  values       %g .. %g, mean %g%s\n", s.min, s.max, s.mean, h.units.empty() ? "" : (" " + h.units).c_str());
    std::printf("  histogram    [%s]  p1 %g, median %g, p99 %g, Otsu threshold %g\n", sparkline(s.histogram).c_str(),
                s.percentile(0.01), s.percentile(0.5), s.percentile(0.99), s.otsuThreshold());
    std::printf("  memory       %.1f MiB (%llu bytes of voxels)\n", double(bytes) / (1 << 20),
                static_cast<unsigned long long>(bytes));
    if (not_renderable.empty())
        std::printf("  render       preset %s over [%g, %g] (fracvol render --volume %s)\n", l.scene.preset.c_str(),
                    l.scene.window.lo, l.scene.window.hi, scene.volume.path.c_str());
    else
        std::printf("  render       cannot be rendered: %s\n", not_renderable.c_str());
    return 0;
}

}  // namespace

std::function<int()> addInfoCommand(CLI::App& app) {
    auto o = std::make_shared<InfoOptions>();
    auto* sub = app.add_subcommand("info", "Describe a volume file: format, dims, voxel type, spacing, orientation, "
                                           "values and their histogram, memory, and the preset render would use");
    sub->add_option("path", o->path, "A volume file (NRRD, NIfTI, MetaImage, TIFF, VTK, SLC, VolPack, "
                                     "NAME_WxHxD_TYPE.raw), a DICOM directory, or a scene file (*.json) whose "
                                     "volume to describe (volume.raw gives a raw file's layout)")
        ->required();
    sub->add_flag("--json", o->json, "Print the same as JSON (with the whole 256-bin histogram), for scripts");
    return [o] { return run(*o); };
}

}  // namespace fracvol::cli
