#include "host/lod/lod_frame.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "host/common/error.h"

namespace fracvol::lod {
namespace {

using V3 = std::array<double, 3>;
V3 sub(const V3& a, const V3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
V3 add(const V3& a, const V3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
V3 scale(const V3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
double dot(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
V3 cross(const V3& a, const V3& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
V3 unit(const V3& a) { return scale(a, 1.0 / std::sqrt(dot(a, a))); }
shared::float4 f4(const V3& v) { return {float(v[0]), float(v[1]), float(v[2]), 0.0f}; }

}  // namespace

BrickKey LodFrame::keyOf(std::size_t entry) const {
    for (std::size_t l = 0; l < windows.size(); ++l) {
        const LevelWindow& w = windows[l];
        const std::size_t n = std::size_t(w.size[0]) * w.size[1] * w.size[2];
        if (n == 0 || entry < std::size_t(w.offset) || entry >= std::size_t(w.offset) + n) continue;
        const std::size_t i = entry - std::size_t(w.offset);
        const std::size_t x = i % std::size_t(w.size[0]), y = (i / std::size_t(w.size[0])) % std::size_t(w.size[1]),
                          z = i / (std::size_t(w.size[0]) * std::size_t(w.size[1]));
        return BrickKey{int(l), w.first[0] + std::int64_t(x), w.first[1] + std::int64_t(y), w.first[2] + std::int64_t(z)};
    }
    throw std::logic_error("page-table entry " + std::to_string(entry) + " is in no window");
}

std::optional<std::size_t> LodFrame::entryOf(const BrickKey& key) const {
    if (key.level < 0 || key.level >= int(windows.size())) return std::nullopt;
    const LevelWindow& w = windows[std::size_t(key.level)];
    const std::int64_t x = key.x - w.first[0], y = key.y - w.first[1], z = key.z - w.first[2];
    if (x < 0 || y < 0 || z < 0 || x >= w.size[0] || y >= w.size[1] || z >= w.size[2]) return std::nullopt;
    return std::size_t(w.offset) + std::size_t(x + w.size[0] * (y + std::int64_t(w.size[1]) * z));
}

int levelAt(const LodFrame& frame, double t) {
    const double x = t * double(frame.lod.lod_scale);
    if (!(x >= 2.0)) return 0;
    return std::min(int(std::floor(std::log2(x))), frame.lod.levels - 1);
}

LodFrame makeLodFrame(const Scene& scene, const Pyramid& pyramid) {
    const CameraSettings& cam = scene.camera;
    const LatticeSettings& lat = scene.lattice;
    if (cam.projection != Projection::Perspective)
        throw InputError("render.lod: the multi-resolution renderer draws perspective views only "
                         "(camera.projection = perspective)");
    LodFrame f;
    f.params = makeRenderParams(scene);
    // in the lattice's own frame, as makeRenderParams (a file volume's orientation)
    const V3 forward_scene = unit(sub(cam.target, cam.eye));
    const V3 right_scene = unit(cross(forward_scene, cam.up));
    const V3 eye = latticeFromScene(lat, cam.eye);
    const V3 forward = latticeFromScene(lat, forward_scene);
    const V3 right = latticeFromScene(lat, right_scene);
    const V3 up = latticeFromScene(lat, cross(right_scene, forward_scene));
    const double half_h = std::tan(cam.fov_deg * std::numbers::pi / 360.0);
    const double aspect = double(scene.render.width) / scene.render.height;
    const V3 r_scaled = scale(right, half_h * aspect), u_scaled = scale(up, half_h);
    f.params.eye = {0, 0, 0, 0};
    f.params.forward = f4(forward);
    f.params.right = f4(r_scaled);
    f.params.up = f4(u_scaled);

    V3 spacing;
    for (int a = 0; a < 3; ++a) spacing[a] = (lat.box_max[a] - lat.box_min[a]) / double(pyramid.dims0[a] - 1);
    f.h0 = std::min({spacing[0], spacing[1], spacing[2]});
    const V3 box_lo = sub(lat.box_min, eye);  // frame space: the eye at the origin
    V3 box_hi;
    for (int a = 0; a < 3; ++a) box_hi[a] = box_lo[a] + spacing[a] * double(pyramid.dims0[a] - 1);

    FvLodParams& q = f.lod;
    q.box_min = f4(box_lo);
    q.box_max = f4(box_hi);
    q.inv_spacing = {float(1.0 / spacing[0]), float(1.0 / spacing[1]), float(1.0 / spacing[2]), 0.0f};
    q.h0 = float(f.h0);
    const double pixel_angle = 2.0 * half_h / scene.render.height;
    q.lod_scale = float(std::exp2(scene.render.lod_bias) * pixel_angle / f.h0);
    q.levels = pyramid.levels;
    q.brick_shift = pyramid.shift;
    q.cell_shift = pyramid.shift - 2;
    q.probe_misses = 1;
    q.miss_capacity = 0;
    q.skip_empty = scene.render.skip_empty ? 1 : 0;

    // the frustum's corner directions, and the smallest cosine of a ray with the view axis
    std::array<V3, 4> corners;
    for (int i = 0; i < 4; ++i)
        corners[std::size_t(i)] =
            add(forward, add(scale(r_scaled, (i & 1) ? 1.0 : -1.0), scale(u_scaled, (i & 2) ? 1.0 : -1.0)));
    const double cos_min = 1.0 / std::sqrt(dot(corners[0], corners[0]));
    // the box's farthest depth bounds the last shell
    double far_depth = 0;
    for (int i = 0; i < 8; ++i) {
        const V3 c{(i & 1) ? box_hi[0] : box_lo[0], (i & 2) ? box_hi[1] : box_lo[1], (i & 4) ? box_hi[2] : box_lo[2]};
        far_depth = std::max(far_depth, dot(c, forward));
    }

    const int B = pyramid.brickSize();
    std::int64_t offset = 0;
    f.levels.resize(std::size_t(pyramid.levels));
    f.windows.resize(std::size_t(pyramid.levels));
    for (int l = 0; l < pyramid.levels; ++l) {
        FvLodLevel& L = f.levels[std::size_t(l)];
        L = FvLodLevel{};
        L.scale = float(std::ldexp(1.0, l));
        L.inv_scale = float(std::ldexp(1.0, -l));
        const double t_lo = l == 0 ? 0.0 : std::ldexp(1.0, l) / double(q.lod_scale);
        const double t_hi = l + 1 >= pyramid.levels ? INFINITY : std::ldexp(1.0, l + 1) / double(q.lod_scale);
        // float rounding of the kernel's shell bounds: widen by a part in 1e4
        const double z0 = t_lo * cos_min * (1 - 1e-4), z1 = std::min(t_hi * (1 + 1e-4), far_depth);
        if (!(z0 < z1) || z1 <= 0) continue;
        // the frustum slab between depths z0 and z1 is the hull of its 8 corners
        V3 lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
        for (double z : {std::max(z0, 0.0), z1})
            for (const V3& c : corners)
                for (int a = 0; a < 3; ++a) {
                    lo[a] = std::min(lo[a], c[a] * z);
                    hi[a] = std::max(hi[a], c[a] * z);
                }
        const Dims64 n = pyramid.dims(l), nb = pyramid.bricks(l);
        LevelWindow& w = f.windows[std::size_t(l)];
        Dims64 first{}, last{};
        bool empty = false;
        for (int a = 0; a < 3; ++a) {
            const double h = spacing[a] * L.scale;
            const double level_hi = box_lo[a] + h * double(n[a] - 1);
            const double a_lo = std::max(lo[a], box_lo[a]), a_hi = std::min(hi[a], level_hi);
            if (!(a_lo <= a_hi)) {
                empty = true;
                break;
            }
            // one brick of margin on either side: samples that float rounding moves across a face
            const double v_lo = std::floor((a_lo - box_lo[a]) / h / B) - 1, v_hi = std::floor((a_hi - box_lo[a]) / h / B) + 1;
            first[a] = std::clamp<std::int64_t>(std::int64_t(std::max(v_lo, -1.0)), 0, nb[a] - 1);
            last[a] = std::clamp<std::int64_t>(std::int64_t(std::min(v_hi, double(nb[a]))), 0, nb[a] - 1);
        }
        if (empty) continue;
        std::int64_t entries = 1;
        for (int a = 0; a < 3; ++a) {
            const std::int64_t size = last[a] - first[a] + 1;
            if (size > std::int64_t(kMaxTableEntries)) entries = std::int64_t(kMaxTableEntries) + 1;
            else entries *= size;
            if (entries > std::int64_t(kMaxTableEntries)) break;
        }
        if (offset + entries > std::int64_t(kMaxTableEntries))
            throw InputError("render.lod: this view needs a page table of more than " +
                             std::to_string(kMaxTableEntries) +
                             " bricks (a very wide or very deep view): narrow camera.fov_deg, lower the image size or "
                             "raise render.lod_bias");
        w.first = first;
        w.size = {int(last[0] - first[0] + 1), int(last[1] - first[1] + 1), int(last[2] - first[2] + 1)};
        w.offset = offset;
        offset += entries;
        L.win_x = w.size[0];
        L.win_y = w.size[1];
        L.win_z = w.size[2];
        L.offset = int(w.offset);
        V3 origin;
        int* los[3] = {&L.lo_x, &L.lo_y, &L.lo_z};
        int* his[3] = {&L.hi_x, &L.hi_y, &L.hi_z};
        for (int a = 0; a < 3; ++a) {
            const std::int64_t wo = first[a] * B;  // the window's first voxel of this level
            origin[a] = box_lo[a] + spacing[a] * L.scale * double(wo);
            *los[a] = wo == 0 ? 0 : -B;
            *his[a] = int(std::min<std::int64_t>(n[a] - 1 - wo, std::int64_t(w.size[a] + 1) * B));
        }
        L.origin = f4(origin);
    }
    f.table_entries = std::size_t(offset);
    return f;
}

}  // namespace fracvol::lod
