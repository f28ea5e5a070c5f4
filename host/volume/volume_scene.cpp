#include "host/volume/volume_scene.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

#include "host/common/error.h"
#include "host/volume/presets.h"
#include "host/volume/readers.h"

namespace fracvol::volume {
namespace {

double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3 minus(const Vec3& a, const Vec3& b, double s) { return {a[0] - s * b[0], a[1] - s * b[1], a[2] - s * b[2]}; }

// The nearest orthonormal frame to the direction columns (Gram-Schmidt, in index order): a
// sheared grid (gantry tilt, a sheared sform) is drawn unsheared, as most viewers draw it.
std::array<Vec3, 3> orthonormal(const Mat3& d, const std::string& path) {
    std::array<Vec3, 3> out = d;
    for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < a; ++b) out[a] = minus(out[a], out[b], dot(out[a], out[b]));
        const double n = std::sqrt(dot(out[a], out[a]));
        if (!(n > 1e-6) || !std::isfinite(n))
            throw InputError(path + ": the orientation (direction of index axes) is degenerate: axis " +
                             std::to_string(a) + " is parallel to another or zero");
        for (double& x : out[a]) x /= n;
    }
    return out;
}

}  // namespace

namespace {
// The physical value from which the transfer function gives opacity (-inf: from the start).
double visibleFrom(const TransferSettings& tf, const ValueWindow& w) {
    const auto& pts = tf.points;
    if (pts.front().rgba[3] > 0) return -std::numeric_limits<double>::infinity();
    for (std::size_t i = 1; i < pts.size(); ++i)
        if (pts[i].rgba[3] > 0) {
            const double t = (pts[i - 1].value - tf.domain[0]) / (tf.domain[1] - tf.domain[0]);
            return w.lo + t * (w.hi - w.lo);
        }
    return std::numeric_limits<double>::infinity();
}
}  // namespace

VolumeScene sceneForVolume(const Scene& base, const Volume& volume, const VolumeStats& stats) {
    const VolumeHeader& h = volume.header;
    const std::string path = base.volume.path;
    const auto& d = h.dims;
    const std::string dims = std::to_string(d[0]) + " x " + std::to_string(d[1]) + " x " + std::to_string(d[2]);
    for (std::int64_t n : d)
        if (n < 2)
            throw InputError(path + ": " + dims + " voxels: a volume needs at least 2 voxels along every axis to be "
                                    "rendered (a single image is not a volume)");
    if (double(d[0]) * double(d[1]) * double(d[2]) > double(std::numeric_limits<int>::max()))
        throw InputError(path + ": " + dims + " voxels: more than the 2^31 - 1 a render can index");
    if (stats.non_finite > 0) {
        const std::int64_t i = stats.first_non_finite;
        throw InputError(path + ": " + std::to_string(stats.non_finite) +
                         " voxels are NaN or infinite (the first at x, y, z = " + std::to_string(i % d[0]) + ", " +
                         std::to_string((i / d[0]) % d[1]) + ", " + std::to_string(i / (d[0] * d[1])) +
                         "); fracvol cannot classify them");
    }
    for (int a = 0; a < 3; ++a)
        if (!(h.spacing[a] > 0) || !std::isfinite(h.spacing[a]))
            throw InputError(path + ": spacing " + std::to_string(h.spacing[a]) + " along axis " + std::to_string(a) +
                             ": must be positive and finite");

    VolumeScene out;
    out.scene = base;
    Scene& s = out.scene;
    auto& tf = s.transfer;
    tf.color_by_period = false;  // a file's volume has no periods
    if (base.volume.preset == "none") {
        out.preset = "none";
        const auto& w = base.volume.window;
        if (w) {
            out.window = {(*w)[0] - (*w)[1] / 2, (*w)[0] + (*w)[1] / 2};
        } else {
            out.window = {stats.min, stats.max > stats.min ? stats.max : stats.min + 1};
        }
    } else {
        const ResolvedPreset p = resolvePreset(base.volume.preset, h, stats, base.volume.window, base.volume.colormap);
        out.preset = p.name;
        out.window = {p.window[0], p.window[1]};
        tf.domain = {0.0, 1.0};
        tf.points = p.points;
    }
    if (!(out.window.hi > out.window.lo))
        throw InputError(path + ": the value window [" + std::to_string(out.window.lo) + ", " +
                         std::to_string(out.window.hi) + "] is empty");

    // the visible part's box (a voxel of margin), in world units along the index axes
    std::array<std::int64_t, 3> first{0, 0, 0}, last{d[0] - 1, d[1] - 1, d[2] - 1};
    if (const auto content = contentBox(volume, visibleFrom(tf, out.window))) {
        for (int a = 0; a < 3; ++a) {
            first[a] = std::max<std::int64_t>(0, (*content)[0][a] - 1);
            last[a] = std::min<std::int64_t>(d[a] - 1, (*content)[1][a] + 1);
        }
    }
    Vec3 centre, extent;
    for (int a = 0; a < 3; ++a) {
        centre[a] = 0.5 * double(first[a] + last[a]) * h.spacing[a];
        extent[a] = std::max(double(last[a] - first[a]), 1.0) * h.spacing[a];
    }
    const double diagonal = std::sqrt(dot(extent, extent));
    out.world_per_scene_unit = 0.5 * diagonal / kSceneRadius;
    auto& lat = s.lattice;
    for (int a = 0; a < 3; ++a) {
        lat.dims[a] = int(d[a]);
        lat.box_min[a] = -centre[a] / out.world_per_scene_unit;
        lat.box_max[a] = (double(d[a] - 1) * h.spacing[a] - centre[a]) / out.world_per_scene_unit;
    }
    lat.axes = orthonormal(h.direction, path);
    return out;
}

std::string describeLoaded(const LoadedVolume& l) {
    const VolumeHeader& h = l.volume->header;
    char line[1024];
    std::snprintf(line, sizeof line,
                  "read %s in %.2f s (+ %.2f s for its statistics): %s, %lld x %lld x %lld %s, spacing %g x %g x %g%s, "
                  "values %g .. %g; preset %s over [%g, %g]",
                  l.scene.scene.volume.path.c_str(), l.read_seconds, l.stats_seconds, h.format.c_str(), static_cast<long long>(h.dims[0]),
                  static_cast<long long>(h.dims[1]), static_cast<long long>(h.dims[2]),
                  std::string(voxelTypeName(h.type)).c_str(), h.spacing[0], h.spacing[1], h.spacing[2],
                  h.spacing_known ? "" : " (not stored: 1 assumed)", l.stats.min, l.stats.max, l.scene.preset.c_str(),
                  l.scene.window.lo, l.scene.window.hi);
    return line;
}

LoadedVolume readSceneVolume(const Scene& scene) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto& v = scene.volume;
    std::optional<RawLayout> raw;
    if (v.raw) {
        RawLayout l;
        for (int a = 0; a < 3; ++a) l.dims[a] = v.raw->dims[a];
        l.type = *voxelTypeFromName(v.raw->type);  // the scene reader checked the name
        l.byte_order = v.raw->byte_order == "big" ? ByteOrder::Big : ByteOrder::Little;
        l.spacing = v.raw->spacing;
        l.header_bytes = static_cast<std::uint64_t>(v.raw->header_bytes);
        raw = l;
    }
    LoadedVolume out;
    auto volume = std::make_shared<Volume>(readVolume(v.path, raw, ReadLimits{}));
    const auto t1 = std::chrono::steady_clock::now();
    out.read_seconds = std::chrono::duration<double>(t1 - t0).count();
    out.stats = volumeStats(*volume);
    out.volume = volume;
    out.stats_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    return out;
}

LoadedVolume loadSceneVolume(const Scene& scene) {
    LoadedVolume out = readSceneVolume(scene);
    const auto t0 = std::chrono::steady_clock::now();
    out.scene = sceneForVolume(scene, *out.volume, out.stats);
    out.source = std::make_shared<FileBrickSource>(out.volume, out.scene.window);
    out.stats_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
}

}  // namespace fracvol::volume
