#pragma once
// The benchmark scenes of issue 2, shared by the bench programs.
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <string>

#include "host/render/backend.h"
#include "host/scene/scene.h"

namespace fracvol::bench {

// Extra OpenCL build options for the kernels, from FRACVOL_BENCH_CL_OPTIONS:
// A/B runs of a kernel's compile-time knobs (e.g. -DFV_PREFETCH_VOXELS=0.0f)
// without rebuilding the benchmark.
inline std::string extraBuildOptions() {
    const char* o = std::getenv("FRACVOL_BENCH_CL_OPTIONS");
    return o ? o : "";
}

// 256^3 Julia lattice, c = (-0.2, 0.6, 0.2, 0.2) (a Cantor dust: fine for
// timing), 12 iterations, bailout 4, box [-1.5, 1.5]^3 - the lattice that
// ../shared/bench/vtk/make_volume.py writes for VTK.
inline Scene juliaBenchScene(int n = 256) {
    Scene s = defaultScene();
    s.fractal.c = {-0.2, 0.6, 0.2, 0.2};
    s.fractal.max_iterations = 12;
    s.fractal.bailout = 4.0;
    s.fractal.max_period = 0;
    s.lattice.dims = {n, n, n};
    s.lattice.box_min = {-1.5, -1.5, -1.5};
    s.lattice.box_max = {1.5, 1.5, 1.5};
    return s;
}

// The view and classification of render_vtk.py: camera at azimuth `az_deg`,
// elevation 25 degrees, 30 degree view angle, distance from VTK's
// ResetCamera (bounding sphere fits the view); opacity 0 up to 40/255 rising
// to 0.6 at 1; colour blue -> orange -> white; ambient 0.2, diffuse 0.7,
// specular 0.3, power 20; 512x512; step 0.5 voxel.
inline Scene vtkComparisonScene(double az_deg = 35.0, bool shade = true, int n = 256) {
    Scene s = juliaBenchScene(n);
    const double az = az_deg * std::numbers::pi / 180, el = 25 * std::numbers::pi / 180;
    const double radius = 1.5 * std::sqrt(3.0), dist = radius / std::sin(15 * std::numbers::pi / 180);
    s.camera.projection = Projection::Perspective;
    s.camera.target = {0, 0, 0};
    s.camera.eye = {dist * std::cos(el) * std::cos(az), dist * std::cos(el) * std::sin(az), dist * std::sin(el)};
    s.camera.up = {0, 0, 1};
    s.camera.fov_deg = 30;
    const double lo = 40.0 / 255.0;
    s.transfer.domain = {0, 1};
    s.transfer.points = {{0.0, {0.0, 0.25, 1.0, 0.0}},
                         {lo, {0.0, 0.25, 1.0, 0.0}},
                         {(lo + 1.0) / 2, {1.0, 0.5, 0.0, 0.6 * ((lo + 1.0) / 2 - lo) / (1 - lo)}},
                         {1.0, {1.0, 1.0, 1.0, 0.6}}};
    s.transfer.color_by_period = false;
    s.shading.model = shade ? ShadingModel::Phong : ShadingModel::None;
    s.shading.ambient = 0.2;
    s.shading.diffuse = 0.7;
    s.shading.specular = 0.3;
    s.shading.shininess = 20;
    s.render.width = s.render.height = 512;
    s.render.step = 0.5;
    s.render.early_termination = 0.99;
    return s;
}

// Exactly the lattice make_volume.py writes for VTK: n = first iteration with
// |q|^2 > 16 (12 if none), value = floor(255 n / 12 + 0.5) / 255, computed in
// double like the script, so both renderers see the same data.
inline HostLattice vtkJuliaLattice(int n) {
    HostLattice l;
    l.dims = {n, n, n};
    const std::size_t voxels = std::size_t(n) * n * n;
    l.values.resize(voxels);
    l.periods.assign(voxels, 0);
    const double ca = -0.2, cb = 0.6, cc = 0.2, cd = 0.2;
    for (int z = 0; z < n; ++z)
        for (int y = 0; y < n; ++y)
            for (int x = 0; x < n; ++x) {
                double a = -1.5 + 3.0 * x / (n - 1), b = -1.5 + 3.0 * y / (n - 1), c = -1.5 + 3.0 * z / (n - 1), d = 0;
                int count = 12;
                for (int it = 1; it <= 12; ++it) {
                    const double na = a * a - b * b - c * c - d * d + ca;
                    const double nb = 2 * a * b + cb, nc = 2 * a * c + cc, nd = 2 * a * d + cd;
                    a = na, b = nb, c = nc, d = nd;
                    if (a * a + b * b + c * c + d * d > 16.0) {
                        count = it;
                        break;
                    }
                }
                l.values[std::size_t(x) + std::size_t(n) * (y + std::size_t(n) * z)] =
                    float(std::floor(255.0 * count / 12 + 0.5) / 255.0);
            }
    return l;
}

}  // namespace fracvol::bench
