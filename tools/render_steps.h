#pragma once
// `fracvol render`'s steps, shared by the single-process run (render_command.cpp) and the MPI
// ranks' (mpi_render.cpp): the options, everything refused before the long work, and the outputs.
#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "host/render/render_job.h"
#include "host/scene/scene.h"

namespace fracvol::cli {

struct RenderOptions {
    std::string scene_file;
    std::string volume;  // --volume PATH: volume.source = "file", volume.path = PATH
    std::string output = "fracvol.png";
    std::optional<std::string> width;  // text, parsed here: CLI11 takes 0x20 and clamps 10^20
    std::optional<std::string> height;
    std::vector<std::string> sets;
    std::optional<std::string> device;
    std::string backend = "opencl";
    std::string stats_json;
    bool quiet = false;
    // the nodes (host/distrib/cluster_render.h)
    std::optional<std::string> nodes, tile, cache_mb;
    std::string topology = "amp";
    std::string schedule = "dynamic";
    std::string network = "cluster";
    std::optional<std::string> work_scale;
    bool calibrate = false;
    // the nodes as MPI ranks (host/mpi, docs/mpi.md)
    bool mpi = false;
    bool route_over_topology = false;
    std::optional<std::string> mpi_timeout, cores_per_rank;
    // multi-resolution renders and sequences (tools/lod_render.h, docs/lod.md)
    bool lod = false;
    std::optional<std::string> frames, camera_path, zoom_to, zoom, host_cache_mb;
    bool resume = false;
    std::string store;
};

struct RenderSetup {
    Scene scene;  // for a file's volume: the scene made for it (host/volume/volume_scene.h)
    distrib::ClusterConfig cluster;
    std::shared_ptr<const BrickSource> source;  // a file's volume; null: the scene's fractal
};

// renderScene with the setup's source.
RenderResult renderSetup(const RenderSetup& setup, RenderBackend& backend, bool show_progress,
                         const NodesRenderer& renderer = {});

// The scene and the nodes' configuration, the volume read when the scene renders a file (a line
// on stderr says what was read, unless `quiet`), and (check_outputs) the outputs checked: every
// refusal that needs no device.
RenderSetup prepareRender(const RenderOptions& o, bool check_outputs = true, bool quiet = false);
// The backend --backend and --device name.
std::unique_ptr<RenderBackend> makeRenderBackend(const RenderOptions& o);
// Writes the image and the stats, prints the summary (and --calibrate's fit); `t0`: when the
// run began, for the wall time.
void writeRenderOutputs(const RenderOptions& o, const Scene& scene, RenderResult& result,
                        std::chrono::steady_clock::time_point t0);

// render --mpi, on every rank (mpi_render.cpp; without MPI an InputError saying so).
int runRenderOnRanks(const RenderOptions& o);

}  // namespace fracvol::cli
