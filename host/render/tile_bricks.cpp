#include "host/render/tile_bricks.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace fracvol {

namespace {

using Vec = std::array<double, 3>;
Vec sub(const Vec& a, const Vec& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec cross(const Vec& a, const Vec& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const Vec& a, const Vec& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// A half-space dot(normal, x - point) >= 0.
struct Plane {
    Vec point, normal;
};

// The camera's rays (fv_camera_ray) in voxel space before normalising: origin and direction for
// screen coordinates (sx, sy) in [-1, 1].
struct VoxelRays {
    const shared::FvRenderParams& p;
    Vec toVoxel(const Vec& world_point) const {
        return {(world_point[0] - p.world_min.x) * p.voxel_per_world.x,
                (world_point[1] - p.world_min.y) * p.voxel_per_world.y,
                (world_point[2] - p.world_min.z) * p.voxel_per_world.z};
    }
    Vec dirToVoxel(const Vec& d) const {
        return {d[0] * p.voxel_per_world.x, d[1] * p.voxel_per_world.y, d[2] * p.voxel_per_world.z};
    }
    Vec origin(double sx, double sy) const {
        if (p.projection == FV_PROJECTION_PERSPECTIVE) return toVoxel({p.eye.x, p.eye.y, p.eye.z});
        return toVoxel({p.eye.x + p.right.x * sx + p.up.x * sy, p.eye.y + p.right.y * sx + p.up.y * sy,
                        p.eye.z + p.right.z * sx + p.up.z * sy});
    }
    Vec direction(double sx, double sy) const {
        if (p.projection == FV_PROJECTION_PERSPECTIVE)
            return dirToVoxel({p.forward.x + p.right.x * sx + p.up.x * sy, p.forward.y + p.right.y * sx + p.up.y * sy,
                               p.forward.z + p.right.z * sx + p.up.z * sy});
        return dirToVoxel({p.forward.x, p.forward.y, p.forward.z});
    }
};

// The tile's frustum: four side planes through its corner rays, and the eye's front half-space.
std::vector<Plane> tileFrustum(const shared::FvRenderParams& p, const Tile& tile) {
    const VoxelRays rays{p};
    // pixel edges, not centres: every pixel's ray lies inside, and a one-pixel tile has a frustum
    const double x0 = double(tile.x) / p.width * 2 - 1, x1 = double(tile.x + tile.width) / p.width * 2 - 1;
    const double y0 = 1 - double(tile.y) / p.height * 2, y1 = 1 - double(tile.y + tile.height) / p.height * 2;
    const std::array<std::array<double, 2>, 4> corners{{{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}};
    const double cx = (x0 + x1) / 2, cy = (y0 + y1) / 2;
    const Vec centre_dir = rays.direction(cx, cy);
    const Vec inside = [&] {
        const Vec o = rays.origin(cx, cy);
        return Vec{o[0] + centre_dir[0], o[1] + centre_dir[1], o[2] + centre_dir[2]};
    }();
    std::vector<Plane> planes;
    for (int i = 0; i < 4; ++i) {
        const auto& a = corners[i];
        const auto& b = corners[(i + 1) % 4];
        const Vec oa = rays.origin(a[0], a[1]), ob = rays.origin(b[0], b[1]);
        const Vec n = p.projection == FV_PROJECTION_PERSPECTIVE
                          ? cross(rays.direction(a[0], a[1]), rays.direction(b[0], b[1]))
                          : cross(sub(ob, oa), centre_dir);
        Plane plane{oa, n};
        if (dot(n, sub(inside, oa)) < 0) plane.normal = {-n[0], -n[1], -n[2]};
        planes.push_back(plane);
    }
    planes.push_back({rays.origin(cx, cy), centre_dir});  // rays start at t = 0
    return planes;
}

// Whether a box [lo, hi] lies entirely on the outer side of the plane.
bool outside(const Plane& plane, const Vec& lo, const Vec& hi) {
    // the box corner furthest along the normal
    const Vec far{plane.normal[0] >= 0 ? hi[0] : lo[0], plane.normal[1] >= 0 ? hi[1] : lo[1],
                  plane.normal[2] >= 0 ? hi[2] : lo[2]};
    return dot(plane.normal, sub(far, plane.point)) < 0;
}

}  // namespace

std::vector<std::uint8_t> bricksThatMaySample(const BrickLayout& layout, const FrameSkipping& skipping,
                                              const shared::FvRenderParams& params) {
    std::vector<std::uint8_t> may(std::size_t(layout.count()), 1);
    if (skipping.occupancy.empty() || params.mode == FV_MODE_ISOSURFACE) return may;
    const int macro_shift = params.macro_shift;
    const auto cells = macroCells(layout.dims, macro_shift);
    const int B = layout.size();
    for (int bz = 0; bz < layout.bricks[2]; ++bz)
        for (int by = 0; by < layout.bricks[1]; ++by)
            for (int bx = 0; bx < layout.bricks[0]; ++bx) {
                const std::array<int, 3> b{bx, by, bz};
                std::array<int, 3> c0{}, c1{};
                for (int a = 0; a < 3; ++a) {
                    // the brick's trilinear cells [b B, b B + B - 1] lie in these fine cells
                    c0[a] = std::min((b[a] * B) >> macro_shift, cells[a] - 1);
                    c1[a] = std::min((b[a] * B + B - 1) >> macro_shift, cells[a] - 1);
                }
                bool any = false;
                for (int z = c0[2]; z <= c1[2] && !any; ++z)
                    for (int y = c0[1]; y <= c1[1] && !any; ++y)
                        for (int x = c0[0]; x <= c1[0] && !any; ++x)
                            any = skipping.occupancy[x + std::size_t(cells[0]) * (y + std::size_t(cells[1]) * z)] != 0;
                may[bx + std::size_t(layout.bricks[0]) * (by + std::size_t(layout.bricks[1]) * bz)] = any ? 1 : 0;
            }
    return may;
}

std::vector<int> tileBricks(const shared::FvRenderParams& p, const BrickLayout& layout, const Tile& tile,
                            const std::vector<std::uint8_t>& may_sample) {
    const std::vector<Plane> planes = tileFrustum(p, tile);
    const int B = layout.size();
    std::vector<int> out;
    for (int bz = 0; bz < layout.bricks[2]; ++bz)
        for (int by = 0; by < layout.bricks[1]; ++by)
            for (int bx = 0; bx < layout.bricks[0]; ++bx) {
                const int index = bx + layout.bricks[0] * (by + layout.bricks[1] * bz);
                if (!may_sample[index]) continue;
                // the positions whose cells lie in the brick, widened by a voxel against rounding
                const Vec lo{double(bx * B) - 1, double(by * B) - 1, double(bz * B) - 1};
                const Vec hi{double((bx + 1) * B) + 1, double((by + 1) * B) + 1, double((bz + 1) * B) + 1};
                bool in = true;
                for (const Plane& plane : planes)
                    if (outside(plane, lo, hi)) {
                        in = false;
                        break;
                    }
                if (in) out.push_back(index);
            }
    return out;
}

}  // namespace fracvol
