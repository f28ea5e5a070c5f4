#pragma once
// One render of a scene: make the lattice, render the frame, collect figures.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "host/distrib/cluster_render.h"
#include "host/render/backend.h"
#include "host/scene/scene.h"

namespace fracvol {

struct RenderResult {
    Image image;
    FrameStats frame;
    // the nodes' run: bricks produced, tiles, messages, simulated time (host/distrib)
    distrib::ClusterReport cluster;
    std::uint64_t lattice_voxels = 0;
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

// What renders the frame on the nodes: distrib::renderOnNodes (virtual nodes) by default, or the
// MPI ranks (host/mpi/rank_render.h), with renderOnNodes' arguments.
using NodesRenderer = std::function<distrib::ClusterReport(
    RenderBackend&, const distrib::ClusterConfig&, const BrickSource&, const FvRenderParams&,
    const std::vector<FvLutEntry>&, const std::vector<float4>&, Image&, const distrib::PhaseProgress&,
    const distrib::PhaseProgress&)>;

// Configures the bricks and refuses what does not fit (checkFrameFitsMemory, checkClusterConfig)
// before making anything, then renders on config.nodes nodes (`renderer`, renderOnNodes when
// empty); show_progress: draw progress bars on stderr.
RenderResult renderScene(const Scene& scene, RenderBackend& backend, bool show_progress,
                         const distrib::ClusterConfig& config = {}, const NodesRenderer& renderer = {});
// The same with the bricks from `source` (a file's volume) instead of the scene's fractal; the
// scene's lattice must be the source's (host/volume/volume_scene.h makes such a scene).
RenderResult renderScene(const Scene& scene, const BrickSource& source, RenderBackend& backend, bool show_progress,
                         const distrib::ClusterConfig& config = {}, const NodesRenderer& renderer = {});

// "768x768 in 1.97 s (set-up 0.71 s of which kernel builds 0.05 s, bricks 0.50 s, frame 0.58 s, output
// 0.13 s) on DEVICE (kernel path avx512): 589824 rays, ..."; set-up is the rest of the wall time
// (device, buffers, program builds, read-backs).
std::string summaryLine(const RenderResult& r);
// With more than one node: a table per node (tiles, samples, busy %, hits/misses, messages,
// hop-bytes, real seconds) and the simulated figures (makespan, efficiency, imbalance,
// communication), several lines. Empty for one node.
std::string nodeTable(const RenderResult& r);
// The same figures as a JSON text.
std::string statsJson(const RenderResult& r);

}  // namespace fracvol
