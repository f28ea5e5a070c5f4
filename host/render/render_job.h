#pragma once
// One render of a scene: make the lattice, render the frame, collect figures.
#include <cstdint>
#include <memory>
#include <string>

#include "host/render/backend.h"
#include "host/scene/scene.h"

namespace fracvol {

struct RenderResult {
    Image image;
    LatticeStats lattice;
    FrameStats frame;
    std::string backend;
    std::string device;
    std::string kernel_path;  // RenderBackend::kernelPath
    // Wall time of the whole render as the user waited for it: renderScene's
    // own, which the command extends to include creating the backend and
    // writing the output (output_seconds). The summary's parts add up to it.
    double wall_seconds = 0;
    double output_seconds = 0;
    double kernel_build_seconds = 0;  // RenderBackend::kernelBuildSeconds at the end
};

// "opencl" (device chosen by `device`) or "reference"; InputError otherwise.
std::unique_ptr<RenderBackend> makeBackend(const std::string& backend, const std::string& device);

// Throws InputError when the host buffers of a width x height frame (counted
// in render_job.cpp) need more than half of host_bytes.
void checkFrameFitsMemory(int width, int height, std::uint64_t host_bytes);

// Refuses scenes whose image or lattice cannot be held, before allocating anything:
// checkFrameFitsMemory with this machine's memory, then the backend's checkLatticeFits.
void checkSceneFits(const Scene& scene, const RenderBackend& backend);

// Configures the bricks and refuses what does not fit (checkSceneFits) before making anything;
// show_progress: draw progress bars on stderr.
RenderResult renderScene(const Scene& scene, RenderBackend& backend, bool show_progress);

// "768x768 in 1.97 s (set-up 0.71 s of which kernel builds 0.05 s, lattice 0.08 s + gradients 0.27 s + bricks
// 0.20 s, frame 0.58 s, output 0.13 s) on DEVICE (kernel path avx512): 589824 rays, ..."; set-up is the
// rest of the wall time (device, buffers, program builds, skipping tables, read-backs).
std::string summaryLine(const RenderResult& r);
// The same figures as a JSON text.
std::string statsJson(const RenderResult& r);

}  // namespace fracvol
