// Camera geometry against the pinhole camera of docs/scene.md, written here in double:
//   f = |target - eye|, r = |f x up|, u = r x f, aspect = W / H; for a world point X, d = X - eye:
//   perspective (h = tan(fov_deg / 2), fov vertical): sx = d.r / (d.f h aspect), sy = d.u / (d.f h);
//   orthographic (h = ortho_height / 2, eye = centre of the eye plane): sx = d.r / (h aspect), sy = d.u / h;
//   continuous pixel coordinates px = (sx + 1) / 2 W, py = (1 - sy) / 2 H (row 0 at the top).
// Pixel (i, j) covers [i, i + 1) x [j, j + 1) and its ray passes through its centre.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <sstream>

#include "host/render/frame_params.h"
#include "kernels/shared/raycast_lanes.h"
#include "tests/oracle/vec3.h"
#include "tests/test_support.h"

namespace fracvol {
namespace {

using namespace oracle;  // double-precision vector arithmetic


// The formula of the file comment.
struct Pinhole {
    Vec3 eye, f, r, u;
    double h, aspect;
    bool perspective;
    int width, height;

    explicit Pinhole(const Scene& s) {
        const CameraSettings& c = s.camera;
        eye = c.eye;
        f = unit(sub(c.target, c.eye));
        r = unit(cross3(f, c.up));
        u = cross3(r, f);
        perspective = c.projection == Projection::Perspective;
        h = perspective ? std::tan(c.fov_deg * std::numbers::pi / 360) : c.ortho_height / 2;
        width = s.render.width;
        height = s.render.height;
        aspect = double(width) / height;
    }
    // Continuous pixel coordinates of X.
    std::array<double, 2> project(const Vec3& X) const {
        const Vec3 d = sub(X, eye);
        const double depth = perspective ? dot3(d, f) : 1.0;
        const double sx = dot3(d, r) / (depth * h * aspect), sy = dot3(d, u) / (depth * h);
        return {(sx + 1) / 2 * width, (1 - sy) / 2 * height};
    }
    double depthOf(const Vec3& X) const { return dot3(sub(X, eye), f); }
    // World size of a pixel (square) at camera depth `depth`.
    double pixelSize(double depth) const { return 2 * h * (perspective ? depth : 1.0) / height; }
};

// The lattice's documented world <-> voxel map: voxel = (world - box_min) (dims - 1) / (box_max - box_min).
Vec3 worldOfVoxel(const LatticeSettings& l, const Vec3& v) {
    Vec3 w;
    for (int a = 0; a < 3; ++a) w[a] = l.box_min[a] + v[a] * (l.box_max[a] - l.box_min[a]) / (l.dims[a] - 1);
    return w;
}

// A lattice with unequal spacings (1, 1.25, 0.8) away from the origin, seen
// obliquely, in a non-square image; the up vector is not perpendicular to the view.
Scene cameraScene(Projection projection) {
    Scene s = test::syntheticScene({32, 32, 32}, 0.2);
    s.lattice.box_min = {-4, 2, 1};
    s.lattice.box_max = {-4 + 31 * 1.0, 2 + 31 * 1.25, 1 + 31 * 0.8};
    const Vec3 centre = mul(add(s.lattice.box_min, s.lattice.box_max), 0.5);
    s.camera.projection = projection;
    s.camera.target = centre;
    if (projection == Projection::Perspective) {
        s.camera.eye = add(centre, mul(unit({-0.5, -0.8, 0.45}), 60));
        s.camera.up = {0, 0, 1};
        s.camera.fov_deg = 40;
    } else {
        s.camera.eye = add(centre, mul(unit({0.6, -0.5, 0.6}), 50));
        s.camera.up = {0.2, 0, 1};
        s.camera.ortho_height = 28.8;
    }
    s.render.width = 24;
    s.render.height = 16;
    s.render.step = 0.25;
    return s;
}

const char* projectionName(Projection p) { return p == Projection::Perspective ? "perspective" : "orthographic"; }

// One ray as the kernels hold it: voxel-space origin and unit direction, the
// world-space unit direction and world distance per voxel-space t.
struct KernelRay {
    Vec3 origin_voxel, dir_voxel, world_dir;
    double world_per_t;
};

KernelRay perPixelRay(const FvRenderParams& P, int px, int py) {
    const shared::FvRay r = shared::fv_camera_ray(&P, px, py);
    return {{r.origin.x, r.origin.y, r.origin.z}, {r.dir.x, r.dir.y, r.dir.z},
            {r.world_dir.x, r.world_dir.y, r.world_dir.z}, r.world_per_t};
}

KernelRay packetRay(const FvRenderParams& P, int px, int py) {
    const shared::FvRayLanes r = shared::fv_camera_ray_lanes(&P, px, py, FV_MASK_TRUE);
    return {{r.ox, r.oy, r.oz}, {r.dx, r.dy, r.dz}, {-r.ex, -r.ey, -r.ez}, r.world_per_t};
}

// Truth: a world point X projects (formula) into pixel (i, j) = floor(px, py),
// and the ray the kernels cast through (i, j) passes X at exactly the offset
// the formula gives, (px - i - 1/2, py - j - 1/2) pixels, within 1e-3 pixel.
// Also: the voxel-space ray maps (by the lattice's documented map) onto the
// world ray: world_dir is its unit direction (1e-5), world_per_t its world
// length per voxel-space unit (relative 1e-5), and it starts at the eye
// (perspective) or on the eye plane (orthographic), within 1e-4 world units.
// For the per-pixel ray (fv_camera_ray) and the packets' (fv_camera_ray_lanes).
TEST(CameraRayTest, WorldPointLiesOnTheRayThroughItsPixel) {
    for (Projection projection : {Projection::Perspective, Projection::Orthographic}) {
        const Scene s = cameraScene(projection);
        const Pinhole cam(s);
        const FvRenderParams P = makeRenderParams(s);
        std::mt19937 rng(21);
        std::uniform_real_distribution<double> ux(s.lattice.box_min[0], s.lattice.box_max[0]),
            uy(s.lattice.box_min[1], s.lattice.box_max[1]), uz(s.lattice.box_min[2], s.lattice.box_max[2]);
        int checked = 0;
        for (int n = 0; n < 2000; ++n) {
            const Vec3 X{ux(rng), uy(rng), uz(rng)};
            const auto [px, py] = cam.project(X);
            const int i = int(std::floor(px)), j = int(std::floor(py));
            if (i < 0 || j < 0 || i >= s.render.width || j >= s.render.height) continue;
            ++checked;
            for (bool packet : {false, true}) {
                const KernelRay k = packet ? packetRay(P, i, j) : perPixelRay(P, i, j);
                const std::string what = std::string(projectionName(projection)) + (packet ? " packet" : " per-pixel") +
                                         " ray of pixel " + std::to_string(i) + "," + std::to_string(j) +
                                         ", world point " + str(X);
                // the voxel-space ray in world space
                const double T = 10;
                const Vec3 o = worldOfVoxel(s.lattice, k.origin_voxel);
                const Vec3 o_T = worldOfVoxel(s.lattice, add(k.origin_voxel, mul(k.dir_voxel, T)));
                const Vec3 d = unit(sub(o_T, o));
                ASSERT_NEAR(norm3(sub(d, k.world_dir)), 0, 1e-5) << what << ": world_dir " << str(k.world_dir);
                ASSERT_NEAR(norm3(sub(o_T, o)) / T, k.world_per_t, 1e-5 * k.world_per_t) << what << ": world_per_t";
                if (cam.perspective)
                    ASSERT_NEAR(norm3(sub(o, cam.eye)), 0, 1e-4) << what << ": origin " << str(o) << " is not the eye";
                else
                    ASSERT_NEAR(cam.depthOf(o), 0, 1e-4) << what << ": origin " << str(o) << " not on the eye plane";
                // the ray's point at X's camera depth, and X's offset from it in pixels
                const double depth = cam.depthOf(X);
                const Vec3 on_ray = add(o, mul(d, (depth - cam.depthOf(o)) / dot3(d, cam.f)));
                const Vec3 off = sub(X, on_ray);
                const double pixel = cam.pixelSize(depth);
                const double off_x = dot3(off, cam.r) / pixel, off_y = -dot3(off, cam.u) / pixel;
                EXPECT_NEAR(off_x, px - i - 0.5, 1e-3) << what << ": horizontal offset in pixels";
                EXPECT_NEAR(off_y, py - j - 0.5, 1e-3) << what << ": vertical offset in pixels";
                if (::testing::Test::HasFailure()) return;
            }
        }
        EXPECT_GT(checked, 500) << projectionName(projection) << ": points inside the image";
    }
}

// Truth: a small bright blob (a Gaussian of sigma 1.6 world units) centred at
// world point X is brightest at the pixel X projects into (formula), on both
// backends, in MIP (the per-pixel ray) and front-to-back composite (the
// packets' ray). Points are drawn so that their projection lies within 1/4
// pixel of a pixel centre: the next ray passes at least 3/4 pixel (>= 1.3
// world units here) from X, 25 % dimmer in MIP, far beyond sampling and
// trilinear errors. In MIP the depth of that pixel is X's distance along the
// ray (from the eye, or the eye plane) within 1 world unit (the trilinear
// interpolant peaks in the voxel cell around X: half its diagonal is 0.9).
class CameraBlobTest : public ::testing::TestWithParam<std::string> {};

TEST_P(CameraBlobTest, BrightBlobLandsOnItsPixel) {
    auto b = GetParam() == "opencl" ? test::openclBackend() : test::referenceBackend();
    const double sigma = 1.6;
    for (Projection projection : {Projection::Perspective, Projection::Orthographic}) {
        Scene s = cameraScene(projection);
        const Pinhole cam(s);
        std::mt19937 rng(projection == Projection::Perspective ? 31 : 32);
        std::uniform_real_distribution<double> ux(s.lattice.box_min[0] + 5, s.lattice.box_max[0] - 5),
            uy(s.lattice.box_min[1] + 5, s.lattice.box_max[1] - 5), uz(s.lattice.box_min[2] + 5, s.lattice.box_max[2] - 5);
        int points = 0;
        while (points < 3) {
            const Vec3 X{ux(rng), uy(rng), uz(rng)};
            const auto [px, py] = cam.project(X);
            const int i = int(std::floor(px)), j = int(std::floor(py));
            if (i < 1 || j < 1 || i >= s.render.width - 1 || j >= s.render.height - 1) continue;
            if (std::fabs(px - i - 0.5) > 0.25 || std::fabs(py - j - 0.5) > 0.25) continue;
            ++points;
            auto lat = test::syntheticLattice(s.lattice.dims, [&](int x, int y, int z) {
                const Vec3 d = sub(worldOfVoxel(s.lattice, {double(x), double(y), double(z)}), X);
                return float(std::exp(-dot3(d, d) / (2 * sigma * sigma)));
            });
            b->setLattice(lat);
            for (RenderMode mode : {RenderMode::Mip, RenderMode::Composite}) {
                s.render.mode = mode;
                s.transfer.points = mode == RenderMode::Mip
                                        ? std::vector<TransferPoint>{{0.0, {0, 0, 0, 1}}, {1.0, {1, 1, 1, 1}}}
                                        : std::vector<TransferPoint>{{0.0, {1, 1, 1, 0}}, {1.0, {1, 1, 1, 0.2}}};
                Image img;
                b->render(makeRenderParams(s), bakeTransferFunction(s.transfer), periodPalette(s.transfer), img, {});
                int best = 0;
                for (int p = 1; p < img.width * img.height; ++p)
                    if (img.rgba[4 * p] > img.rgba[4 * best]) best = p;
                const std::string what = std::string(projectionName(projection)) +
                                         (mode == RenderMode::Mip ? " MIP" : " composite") + ", blob at " + str(X) +
                                         " projecting to (" + std::to_string(px) + ", " + std::to_string(py) + ")";
                EXPECT_EQ(best % img.width, i) << what << ": column of the brightest pixel";
                EXPECT_EQ(best / img.width, j) << what << ": row of the brightest pixel";
                EXPECT_GT(img.rgba[4 * best], 0.2f) << what << ": the blob must show";
                if (mode == RenderMode::Mip) {
                    // distance along the ray to X's closest approach
                    const double along = cam.perspective ? norm3(sub(X, cam.eye)) : cam.depthOf(X);
                    EXPECT_NEAR(img.depth[i + img.width * j], along, 1.0) << what << ": depth";
                }
            }
        }
    }
}

INSTANTIATE_TEST_SUITE_P(Backends, CameraBlobTest, ::testing::Values("reference", "opencl"));

}  // namespace
}  // namespace fracvol
