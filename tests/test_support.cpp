#include "tests/test_support.h"

#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "host/image/image_io.h"
#include "host/render/frame_params.h"
#include "host/reference/reference_backend.h"
#include "host/render/opencl_backend.h"
#include "host/scene/scene_json.h"

namespace fracvol::test {

std::unique_ptr<RenderBackend> openclBackend() { return std::make_unique<OpenClBackend>(""); }
std::unique_ptr<RenderBackend> referenceBackend() { return std::make_unique<ReferenceBackend>(); }

HostLattice syntheticLattice(std::array<int, 3> dims, const std::function<float(int, int, int)>& f) {
    HostLattice l;
    l.dims = dims;
    const std::size_t n = std::size_t(dims[0]) * dims[1] * dims[2];
    l.values.resize(n);
    l.periods.assign(n, 0);
    for (int z = 0; z < dims[2]; ++z)
        for (int y = 0; y < dims[1]; ++y)
            for (int x = 0; x < dims[0]; ++x) l.values[x + std::size_t(dims[0]) * (y + std::size_t(dims[1]) * z)] = f(x, y, z);
    return l;
}

Scene syntheticScene(std::array<int, 3> dims, double opacity) {
    Scene s = defaultScene();
    s.lattice.dims = dims;
    s.lattice.box_min = {0, 0, 0};
    s.lattice.box_max = {double(dims[0] - 1), double(dims[1] - 1), double(dims[2] - 1)};
    const double cx = (dims[0] - 1) / 2.0, cy = (dims[1] - 1) / 2.0;
    s.camera.projection = Projection::Orthographic;
    s.camera.eye = {cx, cy, -10};
    s.camera.target = {cx, cy, 0};
    s.camera.up = {0, 1, 0};
    s.camera.ortho_height = dims[1];
    s.render.width = dims[0];
    s.render.height = dims[1];
    s.render.early_termination = 1.0;
    s.render.jitter = false;
    s.shading.model = ShadingModel::None;
    s.transfer.domain = {0, 1};
    s.transfer.points = {{0.0, {0, 0, 0, opacity}}, {1.0, {1, 1, 1, opacity}}};
    s.transfer.color_by_period = false;
    return s;
}

Scene smallDefaultScene(int lattice_n, int image_n) {
    Scene s = defaultScene();
    s.lattice.dims = {lattice_n, lattice_n, lattice_n};
    s.render.width = image_n;
    s.render.height = image_n;
    return s;
}

HostLattice fractalLattice(const Scene& s) {
    auto ref = referenceBackend();
    ref->generateFractal(makeFractalParams(s.fractal, s.lattice));
    return ref->readLattice();
}

namespace {
Scene obliqueScene(int n, int image_n) {
    Scene s = syntheticScene({n, n, n}, 0.1);
    const double c = (n - 1) / 2.0;
    s.camera.projection = Projection::Perspective;
    s.camera.eye = {c - 1.1 * n, c - 1.6 * n, c + 0.9 * n};
    s.camera.target = {c, c, c};
    s.camera.up = {0, 0, 1};
    s.camera.fov_deg = 40;
    s.render.width = image_n;
    s.render.height = image_n;
    s.render.early_termination = 0.99;
    s.shading.model = ShadingModel::BlinnPhong;
    s.shading.gradient_reference = 0.05;
    return s;
}
}  // namespace

HostLattice sparseSpheresLattice(int n) {
    struct Sphere {
        double x, y, z, r;
    };
    const std::array<Sphere, 3> spheres{{{0.25 * n, 0.3 * n, 0.35 * n, 0.07 * n},
                                         {0.7 * n, 0.6 * n, 0.4 * n, 0.06 * n},
                                         {0.45 * n, 0.75 * n, 0.7 * n, 0.08 * n}}};
    return syntheticLattice({n, n, n}, [&](int x, int y, int z) {
        double v = 0;
        for (const auto& s : spheres) {
            const double d = std::sqrt((x - s.x) * (x - s.x) + (y - s.y) * (y - s.y) + (z - s.z) * (z - s.z));
            v = std::max(v, 1.0 - d / s.r);
        }
        return float(v);
    });
}

Scene sparseSpheresScene(int n, int image_n) {
    Scene s = obliqueScene(n, image_n);
    s.transfer.points = {{0.0, {0, 0, 0, 0}},
                         {0.05, {0.9, 0.4, 0.1, 0}},
                         {0.4, {0.9, 0.6, 0.2, 0.15}},
                         {1.0, {1, 1, 0.9, 0.8}}};
    return s;
}

HostLattice denseLattice(int n) {
    return syntheticLattice({n, n, n}, [&](int x, int y, int z) {
        return float(0.5 + 0.15 * std::sin(0.21 * x) + 0.15 * std::cos(0.17 * y + 0.13 * z));
    });
}

Scene denseScene(int n, int image_n) {
    Scene s = obliqueScene(n, image_n);
    s.transfer.points = {{0.0, {0.2, 0.3, 0.8, 0.01}}, {1.0, {1, 0.8, 0.3, 0.03}}};
    return s;
}

HostLattice denseLatticeWithEmptyCorner(int n) {
    HostLattice l = denseLattice(n);
    for (int z = 0; z < 9; ++z)
        for (int y = 0; y < 9; ++y)
            for (int x = 0; x < 9; ++x) l.values[x + std::size_t(n) * (y + std::size_t(n) * z)] = -1.0f;
    return l;
}

Scene denseSceneWithEmptyCorner(int n, int image_n) {
    Scene s = denseScene(n, image_n);
    s.transfer.domain = {-1, 1};
    s.transfer.points = {
        {-1.0, {0, 0, 0, 0}}, {-0.5, {0, 0, 0, 0}}, {0.0, {0.2, 0.3, 0.8, 0.01}}, {1.0, {1, 0.8, 0.3, 0.03}}};
    return s;
}

ImageDiff compareImages(const Image& a, const Image& b, double tolerance) {
    ImageDiff d;
    const std::size_t pixels = std::size_t(a.width) * a.height;
    if (a.width != b.width || a.height != b.height || pixels == 0 || a.rgba.size() != 4 * pixels ||
        b.rgba.size() != 4 * pixels) {
        d.mean_abs = d.max_abs = INFINITY;
        return d;
    }
    std::size_t within = 0;
    double sum = 0;
    for (std::size_t i = 0; i < pixels; ++i) {
        bool ok = true;
        for (int c = 0; c < 4; ++c) {
            const double va = a.rgba[4 * i + c], vb = b.rgba[4 * i + c];
            // a NaN or infinity is never "close": std::max and <= would let a NaN through
            const bool finite = std::isfinite(va) && std::isfinite(vb);
            const double e = finite ? std::fabs(va - vb) : INFINITY;
            d.non_finite += !finite;
            sum += e;
            if (e > d.max_abs) d.max_abs = e;
            if (!(e <= tolerance)) ok = false;
        }
        // depth is +infinity where nothing was hit; only NaN there is a defect
        if (a.depth.size() == pixels && b.depth.size() == pixels && (std::isnan(a.depth[i]) || std::isnan(b.depth[i]))) {
            ++d.non_finite;
            d.max_abs = INFINITY;
            sum = INFINITY;
            ok = false;
        }
        within += ok;
    }
    d.mean_abs = sum / (4.0 * pixels);
    d.fraction_within = double(within) / pixels;
    return d;
}

bool sameColourBytes(const Image& a, const Image& b) {
    return a.width == b.width && a.height == b.height && a.rgba.size() == b.rgba.size() &&
           std::memcmp(a.rgba.data(), b.rgba.data(), a.rgba.size() * sizeof(float)) == 0;
}

double meanAlpha(const Image& img) {
    double alpha = 0;
    for (std::size_t i = 3; i < img.rgba.size(); i += 4) alpha += img.rgba[i];
    return alpha / double(img.width * img.height);
}

std::string writeFailureImages(const std::string& name, const Image& a, const Image& b) {
    Image diff = a;
    for (std::size_t i = 0; i < diff.rgba.size() && i < b.rgba.size(); ++i) diff.rgba[i] = std::fabs(a.rgba[i] - b.rgba[i]);
    const std::array<float, 3> bg{0, 0, 0};
    writeImage(name + "_a.exr", a, bg);
    writeImage(name + "_b.exr", b, bg);
    writeImage(name + "_diff.exr", diff, bg);
    return "images written to " + (std::filesystem::current_path() / (name + "_{a,b,diff}.exr")).string();
}

std::string readFile(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
}

CommandResult runCommand(const std::string& shell_command, const std::string& err_path) {
    CommandResult r;
    FILE* p = popen((shell_command + " 2>'" + err_path + "'").c_str(), "r");
    if (p == nullptr) return r;
    char buf[4096];
    while (std::size_t n = fread(buf, 1, sizeof buf, p)) r.out.append(buf, n);
    const int status = pclose(p);
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.err = readFile(err_path);
    return r;
}

}  // namespace fracvol::test
