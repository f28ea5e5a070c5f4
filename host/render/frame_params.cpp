#include "host/render/frame_params.h"

#include "host/render/macro_grid.h"

#include <Imath/half.h>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace fracvol {
namespace {

float4 toFloat4(const Vec3& v, double w = 0.0) {
    return float4{static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2]), static_cast<float>(w)};
}
float4 toFloat4(const Vec4& v) {
    return float4{static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2]), static_cast<float>(v[3])};
}

float roundToHalf(double x) { return float(Imath::half(static_cast<float>(x))); }
std::uint32_t halfBits(float x) { return Imath::half(x).bits(); }

Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3 scale(const Vec3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
Vec3 cross(const Vec3& a, const Vec3& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
Vec3 normalized(const Vec3& a) { return scale(a, 1.0 / std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])); }

// Rotation by `deg` in the plane of axes (i, j) of 4D space.
void rotatePlane(Vec4& x, int i, int j, double deg) {
    const double a = deg * std::numbers::pi / 180.0, c = std::cos(a), s = std::sin(a);
    const double xi = x[i], xj = x[j];
    x[i] = c * xi - s * xj;
    x[j] = s * xi + c * xj;
}

}  // namespace

SliceFrame sliceFrame(const SliceSettings& slice) {
    if (slice.axes) {
        return {slice.origin.value_or(Vec4{0, 0, 0, 0}), slice.axes->u, slice.axes->v, slice.axes->w};
    }
    SliceFrame f{{0, 0, 0, slice.k}, {1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}};
    static constexpr int kPlanes[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
    for (int p = 0; p < 6; ++p) {
        if (slice.rotation_deg[p] == 0.0) continue;
        for (Vec4* x : {&f.origin, &f.u, &f.v, &f.w}) rotatePlane(*x, kPlanes[p][0], kPlanes[p][1], slice.rotation_deg[p]);
    }
    return f;
}

FvFractalParams makeFractalParams(const FractalSettings& fractal, const LatticeSettings& lattice) {
    FvFractalParams p{};
    const SliceFrame f = sliceFrame(fractal.slice);
    p.origin = toFloat4(f.origin);
    p.axis_u = toFloat4(f.u);
    p.axis_v = toFloat4(f.v);
    p.axis_w = toFloat4(f.w);
    p.c = toFloat4(fractal.c);
    p.box_min = toFloat4(lattice.box_min);
    Vec3 spacing;
    for (int a = 0; a < 3; ++a) spacing[a] = (lattice.box_max[a] - lattice.box_min[a]) / (lattice.dims[a] - 1);
    p.spacing = toFloat4(spacing);
    p.dims_x = lattice.dims[0];
    p.dims_y = lattice.dims[1];
    p.dims_z = lattice.dims[2];
    p.max_iterations = fractal.max_iterations;
    p.bailout = static_cast<float>(fractal.bailout);
    p.period_tolerance = static_cast<float>(fractal.period_tolerance);
    p.max_period = fractal.max_period;
    p.formula = fractal.formula == Formula::Julia ? FV_FORMULA_JULIA : FV_FORMULA_MANDELBROT;
    p.field = fractal.field == FieldKind::Escape ? FV_FIELD_ESCAPE : FV_FIELD_DISTANCE;
    return p;
}

Vec3 latticeFromScene(const LatticeSettings& lattice, const Vec3& v) {
    const auto& ax = lattice.axes;
    if (ax == LatticeSettings{}.axes) return v;
    Vec3 out;
    for (std::size_t a = 0; a < 3; ++a) out[a] = ax[a][0] * v[0] + ax[a][1] * v[1] + ax[a][2] * v[2];
    return out;
}

FvRenderParams makeRenderParams(const Scene& scene) {
    const auto& cam = scene.camera;
    const auto& r = scene.render;
    const auto& sh = scene.shading;
    const auto& lat = scene.lattice;
    FvRenderParams p{};
    p.width = r.width;
    p.height = r.height;
    const double aspect = static_cast<double>(r.width) / r.height;

    const Vec3 forward = normalized(sub(cam.target, cam.eye));
    const Vec3 right = normalized(cross(forward, cam.up));
    const Vec3 up = cross(right, forward);
    const double half_h = cam.projection == Projection::Perspective
                              ? std::tan(cam.fov_deg * std::numbers::pi / 360.0)
                              : cam.ortho_height / 2.0;
    // the camera in the lattice's own frame
    const auto toLattice = [&](const Vec3& v) { return latticeFromScene(lat, v); };
    p.eye = toFloat4(toLattice(cam.eye));
    p.forward = toFloat4(toLattice(forward));
    p.right = toFloat4(toLattice(scale(right, half_h * aspect)));
    p.up = toFloat4(toLattice(scale(up, half_h)));
    p.projection = cam.projection == Projection::Perspective ? FV_PROJECTION_PERSPECTIVE : FV_PROJECTION_ORTHOGRAPHIC;

    p.world_min = toFloat4(lat.box_min);
    Vec3 vpw;
    for (int a = 0; a < 3; ++a) vpw[a] = (lat.dims[a] - 1) / (lat.box_max[a] - lat.box_min[a]);
    p.voxel_per_world = toFloat4(vpw);
    p.world_per_step = static_cast<float>(1.0 / std::max({vpw[0], vpw[1], vpw[2]}));
    p.dims_x = lat.dims[0];
    p.dims_y = lat.dims[1];
    p.dims_z = lat.dims[2];

    p.num_lights = static_cast<int>(std::min<std::size_t>(sh.lights.size(), FV_MAX_LIGHTS));
    for (int i = 0; i < p.num_lights; ++i) {
        p.light_dir[i] = toFloat4(toLattice(normalized(sh.lights[i].direction)));
        p.light_color[i] = toFloat4(scale(sh.lights[i].color, sh.lights[i].intensity));
    }
    p.headlight = sh.headlight ? 1 : 0;
    p.shading = sh.model == ShadingModel::None    ? FV_SHADING_NONE
                : sh.model == ShadingModel::Phong ? FV_SHADING_PHONG
                                                  : FV_SHADING_BLINN_PHONG;
    p.ambient = static_cast<float>(sh.ambient);
    p.diffuse = static_cast<float>(sh.diffuse);
    p.specular = static_cast<float>(sh.specular);
    p.shininess = static_cast<float>(sh.shininess);
    p.gradient_reference = static_cast<float>(sh.gradient_reference);

    p.mode = r.mode == RenderMode::Composite ? FV_MODE_COMPOSITE
             : r.mode == RenderMode::Mip     ? FV_MODE_MIP
                                             : FV_MODE_ISOSURFACE;
    p.order = r.order == CompositeOrder::FrontToBack ? FV_ORDER_FRONT_TO_BACK : FV_ORDER_BACK_TO_FRONT;
    p.jitter = r.jitter ? 1 : 0;
    p.step = static_cast<float>(r.step);
    p.ert_threshold = static_cast<float>(r.early_termination);
    p.iso_value = static_cast<float>(r.iso_value);
    // MIP marches every sample: skipping it would need each cell's maximum on
    // the device; composite and isosurface modes need only whether a cell can
    // matter (macroOccupancy)
    p.skip_empty = r.skip_empty && r.mode != RenderMode::Mip ? 1 : 0;
    p.macro_shift = macroShift(r.macro_cell);

    const auto& tf = scene.transfer;
    p.lut_size = tf.lut_size;
    p.lut_min = static_cast<float>(tf.domain[0]);
    p.lut_scale = static_cast<float>((tf.lut_size - 1) / (tf.domain[1] - tf.domain[0]));
    p.palette_size = tf.color_by_period ? static_cast<int>(tf.period_palette.size()) : 0;
    return p;
}

std::vector<FvLutEntry> bakeTransferFunction(const TransferSettings& tf) {
    std::vector<FvLutEntry> lut(tf.lut_size);
    const auto& pts = tf.points;
    for (int i = 0; i < tf.lut_size; ++i) {
        const double v = tf.domain[0] + (tf.domain[1] - tf.domain[0]) * i / (tf.lut_size - 1);
        Vec4 c;
        if (v <= pts.front().value) {
            c = pts.front().rgba;
        } else if (v >= pts.back().value) {
            c = pts.back().rgba;
        } else {
            auto hi = std::upper_bound(pts.begin(), pts.end(), v,
                                       [](double x, const TransferPoint& p) { return x < p.value; });
            auto lo = hi - 1;
            const double t = (v - lo->value) / (hi->value - lo->value);
            for (int k = 0; k < 4; ++k) c[k] = lo->rgba[k] + (hi->rgba[k] - lo->rgba[k]) * t;
        }
        // opacity per voxel of path -> extinction, so any segment length composites exactly
        const double opacity = std::clamp(c[3], 0.0, 1.0 - 1e-6);
        lut[i] = float4{roundToHalf(c[0]), roundToHalf(c[1]), roundToHalf(c[2]), roundToHalf(-std::log1p(-opacity))};
    }
    return lut;
}

std::vector<std::uint32_t> packLut(const std::vector<FvLutEntry>& lut) {
    std::vector<std::uint32_t> words;
    words.reserve(2 * lut.size());
    for (const FvLutEntry& e : lut) {
        words.push_back(halfBits(e.x) | halfBits(e.y) << 16);
        words.push_back(halfBits(e.z) | halfBits(e.w) << 16);
    }
    return words;
}

std::vector<float4> periodPalette(const TransferSettings& tf) {
    std::vector<float4> out;
    if (!tf.color_by_period) return out;
    for (const auto& c : tf.period_palette) out.push_back(toFloat4(c));
    return out;
}

}  // namespace fracvol
