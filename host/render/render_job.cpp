#include "host/render/render_job.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "host/common/error.h"
#include "host/common/progress_bar.h"
#include "host/reference/reference_backend.h"
#include "host/render/opencl_backend.h"

namespace fracvol {

std::unique_ptr<RenderBackend> makeBackend(const std::string& backend, const std::string& device) {
    if (backend == "opencl") return std::make_unique<OpenClBackend>(device);
    if (backend == "reference") return std::make_unique<ReferenceBackend>();
    throw InputError("--backend '" + backend + "': expected opencl or reference");
}

void checkFrameFitsMemory(int width, int height, std::uint64_t host_bytes) {
    const std::uint64_t pixels = std::uint64_t(width) * std::uint64_t(height);
    // the frame on the host: float4 colour (twice while converting), depth, three sample counters
    const std::uint64_t frame_bytes = pixels * (2 * sizeof(float4) + sizeof(float) + 3 * sizeof(std::uint32_t));
    if (frame_bytes > host_bytes / 2)
        throw InputError("render.width x render.height = " + std::to_string(width) + "x" + std::to_string(height) +
                         " needs " + std::to_string(frame_bytes >> 20) +
                         " MiB for the frame, more than half of this machine's memory");
}

void checkSceneFits(const Scene& scene, const RenderBackend& backend) {
    const std::uint64_t host_bytes = std::uint64_t(sysconf(_SC_PHYS_PAGES)) * std::uint64_t(sysconf(_SC_PAGE_SIZE));
    checkFrameFitsMemory(scene.render.width, scene.render.height, host_bytes);
    backend.checkLatticeFits(scene.lattice.dims);
}

RenderResult renderScene(const Scene& scene, RenderBackend& backend, bool show_progress) {
    const auto t0 = std::chrono::steady_clock::now();
    backend.configureBricks(scene.lattice.brick_size);  // before the memory check, which depends on it
    checkSceneFits(scene, backend);
    RenderResult r;
    r.backend = backend.name();
    r.device = backend.deviceName();
    r.kernel_path = backend.kernelPath();
    {
        ProgressBar bar("lattice", show_progress);
        r.lattice = backend.generateFractal(makeFractalParams(scene.fractal, scene.lattice),
                                            [&](double f) { bar.update(f); });
    }
    {
        ProgressBar bar("render", show_progress);
        r.frame = backend.render(makeRenderParams(scene), bakeTransferFunction(scene.transfer),
                                 periodPalette(scene.transfer), r.image, [&](double f) { bar.update(f); });
    }
    r.kernel_build_seconds = backend.kernelBuildSeconds();
    r.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
}

namespace {
double perSecond(double count, double seconds) { return seconds > 0 ? count / seconds : 0.0; }
// the wall time not in any measured part
double setupSeconds(const RenderResult& r) {
    const double parts = r.lattice.seconds + r.lattice.gradient_seconds + r.lattice.brick_seconds + r.frame.seconds +
                         r.output_seconds;
    return std::max(0.0, r.wall_seconds - parts);
}
}  // namespace

std::string summaryLine(const RenderResult& r) {
    char buf[768];
    std::snprintf(buf, sizeof buf,
                  "%dx%d in %.2f s (set-up %.2f s of which kernel builds %.2f s, lattice %.2f s + gradients %.2f s + "
                  "bricks %.2f s, frame %.3f s, output %.2f s) on %s (kernel path %s): %llu rays, %.3g "
                  "samples (%.3g skipped, %.3g macro cells), %llu of %llu bricks touched, %.3g samples/s, %.3g quaternion iterations/s",
                  r.image.width, r.image.height, r.wall_seconds, setupSeconds(r), r.kernel_build_seconds,
                  r.lattice.seconds, r.lattice.gradient_seconds, r.lattice.brick_seconds, r.frame.seconds,
                  r.output_seconds, r.device.c_str(), r.kernel_path.c_str(), static_cast<unsigned long long>(r.frame.rays),
                  double(r.frame.samples), double(r.frame.samples_skipped), double(r.frame.cells_visited),
                  static_cast<unsigned long long>(r.frame.bricks_touched),
                  static_cast<unsigned long long>(r.frame.bricks), perSecond(double(r.frame.samples), r.frame.seconds),
                  perSecond(double(r.lattice.iterations), r.lattice.seconds));
    return buf;
}

std::string statsJson(const RenderResult& r) {
    nlohmann::ordered_json j;
    j["width"] = r.image.width;
    j["height"] = r.image.height;
    j["backend"] = r.backend;
    j["device"] = r.device;
    j["kernel_path"] = r.kernel_path;
    j["seconds_total"] = r.wall_seconds;  // the parts below and setup_seconds add up to it
    j["setup_seconds"] = setupSeconds(r);
    j["kernel_build_seconds"] = r.kernel_build_seconds;
    j["output_seconds"] = r.output_seconds;
    j["lattice_voxels"] = r.lattice.voxels;
    j["lattice_seconds"] = r.lattice.seconds;
    j["gradient_seconds"] = r.lattice.gradient_seconds;
    j["quaternion_iterations"] = r.lattice.iterations;
    j["quaternion_iterations_per_second"] = perSecond(double(r.lattice.iterations), r.lattice.seconds);
    j["frame_seconds"] = r.frame.seconds;
    j["rays"] = r.frame.rays;
    j["samples"] = r.frame.samples;
    j["samples_skipped"] = r.frame.samples_skipped;
    j["cells_visited"] = r.frame.cells_visited;
    j["skip_setup_seconds"] = r.frame.skip_setup_seconds;
    j["brick_seconds"] = r.lattice.brick_seconds;
    j["bricks"] = r.frame.bricks;
    j["bricks_touched"] = r.frame.bricks_touched;
    j["samples_per_second"] = perSecond(double(r.frame.samples), r.frame.seconds);
    return j.dump(2) + "\n";
}

}  // namespace fracvol
