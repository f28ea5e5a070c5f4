#pragma once
// One render of a scene: make the lattice, render the frame, collect figures.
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
};

// "opencl" (device chosen by `device`) or "reference"; InputError otherwise.
std::unique_ptr<RenderBackend> makeBackend(const std::string& backend, const std::string& device);

// Refuses scenes whose image or lattice cannot be held, before allocating anything.
void checkSceneFits(const Scene& scene, const RenderBackend& backend);

// show_progress: draw progress bars on stderr.
RenderResult renderScene(const Scene& scene, RenderBackend& backend, bool show_progress);

// "768x768 in 1.23 s (lattice 0.40 s, frame 0.83 s): 589824 rays, 1.2e8 samples, 1.4e8 samples/s, 2.1e9 iterations/s"
std::string summaryLine(const RenderResult& r);
// The same figures as a JSON text.
std::string statsJson(const RenderResult& r);

}  // namespace fracvol
