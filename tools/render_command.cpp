#include "tools/render_command.h"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>

#include "host/common/atomic_file.h"
#include "host/common/error.h"
#include "host/common/progress_bar.h"
#include "host/distrib/scheduler.h"
#include "host/distrib/sim_clock.h"
#include "topology/generators.h"
#include "host/image/image_io.h"
#include "host/render/render_job.h"
#include "host/scene/scene_json.h"
#include "host/volume/volume_scene.h"
#include "tools/cluster_options.h"
#include "tools/lod_render.h"
#include "tools/render_steps.h"
#include "tools/scene_options.h"

namespace fracvol::cli {
namespace {

// The nodes' options, parsed as `fracvol simulate` parses them (tools/cluster_options.h).
distrib::ClusterConfig clusterConfig(const RenderOptions& o) {
    return cli::clusterConfig(ClusterOptionText{o.nodes, o.tile, o.cache_mb, o.topology, o.schedule, o.network,
                                                o.work_scale});
}

// Two outputs at one path would overwrite each other (the image with JSON).
void checkDistinctOutputs(const std::string& output, const std::string& stats_json) {
    if (!stats_json.empty() && sameOutputFile(output, stats_json))
        throw InputError("--stats-json " + quotedPath(stats_json) + ": the same file as --output " + quotedPath(output));
}

}  // namespace

RenderSetup prepareRender(const RenderOptions& o, bool check_outputs, bool quiet) {
    std::vector<std::string> sets = o.sets;
    // --volume first, so that a --set of volume.* still applies on top of it
    if (!o.volume.empty()) {
        sets.insert(sets.begin(), {"volume.source=file", "volume.path=" + nlohmann::json(o.volume).dump()});
    }
    RenderSetup setup{sceneFromOptions(o.scene_file, sets, o.width, o.height), clusterConfig(o), nullptr};
    if (check_outputs) {
        // everything that can be refused is refused before the long work starts: the outputs here,
        // the frame and lattice sizes by renderScene before it makes anything
        checkDistinctOutputs(o.output, o.stats_json);
        checkOutputWritable(o.output);
        if (!o.stats_json.empty()) checkCanCreateBeside(o.stats_json, "--stats-json");
    }
    if (setup.scene.volume.source == VolumeSource::File) {
        const volume::LoadedVolume loaded = volume::loadSceneVolume(setup.scene);
        setup.scene = loaded.scene.scene;
        setup.source = loaded.source;
        if (!quiet && !o.quiet) std::fprintf(stderr, "fracvol: %s\n", volume::describeLoaded(loaded).c_str());
    }
    return setup;
}

RenderResult renderSetup(const RenderSetup& setup, RenderBackend& backend, bool show_progress,
                         const NodesRenderer& renderer) {
    if (setup.source) return renderScene(setup.scene, *setup.source, backend, show_progress, setup.cluster, renderer);
    return renderScene(setup.scene, backend, show_progress, setup.cluster, renderer);
}

std::unique_ptr<RenderBackend> makeRenderBackend(const RenderOptions& o) {
    return makeBackend(o.backend, deviceSelector(o.backend, o.device));
}

void writeRenderOutputs(const RenderOptions& o, const Scene& scene, RenderResult& result,
                        std::chrono::steady_clock::time_point t0) {
    const auto since = [](std::chrono::steady_clock::time_point t) {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
    };
    const auto& bg = scene.render.background;
    const auto t_write = std::chrono::steady_clock::now();
    writeImage(o.output, result.image, {float(bg[0]), float(bg[1]), float(bg[2])});
    result.output_seconds = since(t_write);
    result.wall_seconds = since(t0);  // from the scene read to the image in place
    if (!o.stats_json.empty()) writeTextFileAtomically(o.stats_json, "--stats-json", statsJson(result));
    if (!o.quiet) {
        std::fprintf(stderr, "fracvol: wrote %s: %s\n", o.output.c_str(), summaryLine(result).c_str());
        std::fputs(nodeTable(result).c_str(), stderr);
    }
    if (o.calibrate) {
        const auto& c = result.cluster;
        const distrib::WorkCosts fit = distrib::fitWorkCosts(c.tile_counts, c.tile_seconds, c.iterations, c.produce_real_s);
        std::printf("work costs %s\n", distrib::describeWorkCosts(fit).c_str());
    }
}

namespace {

int run(const RenderOptions& o) {
    if (wantsLodRender(o)) return runLodRender(o);
    if (o.mpi) return runRenderOnRanks(o);
    if (o.route_over_topology || o.mpi_timeout || o.cores_per_rank)
        throw InputError(std::string(o.route_over_topology ? "--route-over-topology"
                                     : o.mpi_timeout       ? "--mpi-timeout"
                                                           : "--cores-per-rank") +
                         ": only with --mpi (under mpirun)");
    const auto t0 = std::chrono::steady_clock::now();
    const RenderSetup setup = prepareRender(o);
    if (setup.scene.render.lod) return runLodRender(o);
    auto backend = makeRenderBackend(o);
    const bool progress = !o.quiet && stderrIsTerminal();
    RenderResult result = renderSetup(setup, *backend, progress);
    writeRenderOutputs(o, setup.scene, result, t0);
    return 0;
}

}  // namespace

std::function<int()> addRenderCommand(CLI::App& app) {
    auto o = std::make_shared<RenderOptions>();
    auto* sub = app.add_subcommand("render", "Render a scene (the built-in default scene without SCENE) to an image");
    sub->add_option("scene", o->scene_file, "Scene file (JSON, see docs/scene.md); keys it omits keep their defaults");
    sub->add_option("--volume", o->volume, "Render this scanner or simulation volume instead of the fractal: NRRD, "
                                           "NIfTI, MetaImage, DICOM directory, TIFF stack, VTK, SLC, VolPack or raw "
                                           "NAME_WxHxD_TYPE.raw (docs/formats.md); sets volume.source and volume.path");
    sub->add_option("-o,--output", o->output, "Output image: .png (8-bit sRGB over the background) or .exr "
                                               "(float RGBA premultiplied + Z depth)")
        ->capture_default_str();
    sub->add_option("--width", o->width, "Image width in pixels (overrides render.width)");
    sub->add_option("--height", o->height, "Image height in pixels (overrides render.height)");
    sub->add_option("--set", o->sets, "Override a scene key: --set render.step=0.25 (repeatable; value is JSON or a "
                                      "plain string)")
        ->allow_extra_args(false);  // one value per --set, so a scene file after it stays positional
    sub->add_option("--device", o->device, "OpenCL device: index or name substring (see 'fracvol devices')");
    sub->add_option("--backend", o->backend, "opencl (the kernels) or reference (the plain C++ twin)")
        ->capture_default_str();
    sub->add_option("--stats-json", o->stats_json, "Also write the run's figures (times, samples, iterations) as JSON");
    sub->add_flag("-q,--quiet", o->quiet, "No progress bar and no summary line");
    // the "Fractal Volumes" paper's parallel renderer (docs/nodes.md)
    sub->add_option("--nodes", o->nodes, "Virtual nodes that render the tiles (default 1); they share the device "
                                         "and run in simulated time");
    sub->add_option("--topology", o->topology, "How the nodes are wired: " + topology::kindNameList())
        ->capture_default_str();
    sub->add_option("--schedule", o->schedule, "dynamic (tiles on demand, next to the node's last), static "
                                               "(contiguous blocks) or interleaved (round robin)")
        ->capture_default_str();
    sub->add_option("--tile", o->tile, "Tile edge in pixels (default 32)");
    sub->add_option("--cache-mb", o->cache_mb, "Brick cache per node in MiB (default: the whole volume, as memory "
                                               "allows; in levels, --lod: 1024); it must hold what one tile needs");
    sub->add_option("--network", o->network, "Link model of the simulated time: cluster (100 Gb/s) or transputer "
                                             "(T800 links, 1.7 MB/s)")
        ->capture_default_str();
    sub->add_option("--work-scale", o->work_scale, "Simulated nodes compute this many times slower than one core "
                                                   "of this machine (default 1; about 1000 for Transputers)");
    sub->add_flag("--calibrate", o->calibrate, "Print the work costs fitted to this render's tile times (the "
                                               "simulated time's model) on stdout");
    // the nodes as MPI ranks (docs/mpi.md)
    sub->add_flag("--mpi", o->mpi, "Under 'mpirun -np P': each rank is a node with its own device and cache; "
                                   "rank 0 writes the image and the stats (docs/mpi.md)");
    sub->add_flag("--route-over-topology", o->route_over_topology,
                  "With --mpi: send each message hop by hop along --topology through the ranks between "
                  "(default: MPI routes it, the hops are counted on the topology)");
    sub->add_option("--mpi-timeout", o->mpi_timeout, "With --mpi: seconds a rank waits without any message "
                                                     "before it names the rank that stopped answering and ends "
                                                     "the job with exit code 1 (default 30)");
    sub->add_option("--cores-per-rank", o->cores_per_rank, "With --mpi: CPU cores each rank's OpenCL device "
                                                           "uses (default: this host's cores shared among its "
                                                           "ranks; sets POCL_MAX_PTHREAD_COUNT)");
    // multi-resolution renders and zoom sequences (docs/lod.md)
    sub->add_flag("--lod", o->lod, "Render in levels (render.lod): bricks of every resolution made on demand as the "
                                   "view needs them, within --cache-mb; lattice.dims is then virtual (up to 2^30 "
                                   "per axis); with --volume, the file's levels are filtered from its voxels "
                                   "(docs/lod.md)");
    sub->add_option("--frames", o->frames, "Frames of a sequence (with --camera-path or --zoom-to/--zoom); -o "
                                           "takes a printf pattern (frames/zoom_%04d.png), else _%04d goes before "
                                           "the extension");
    sub->add_option("--camera-path", o->camera_path, "Key frames of eye, target, up and fov_deg (JSON, "
                                                     "docs/lod.md), interpolated over --frames");
    sub->add_option("--zoom-to", o->zoom_to, "X,Y,Z: zoom into this scene point (it keeps its place in the image)");
    sub->add_option("--zoom", o->zoom, "Magnification over the sequence (with --zoom-to), e.g. 1e4; below 1 zooms out");
    sub->add_flag("--resume", o->resume, "Continue an interrupted sequence from its first missing frame (the same "
                                         "scene and options; the files come out the same)");
    sub->add_option("--store", o->store, "Directory of bricks kept on disk (the paper's central storage): a later "
                                         "frame or run reads a brick instead of making it");
    sub->add_option("--host-cache-mb", o->host_cache_mb, "Host memory budget in MiB (on a CPU device the brick pool "
                                                         "of --cache-mb lives in it too)");
    return [o] { return run(*o); };
}

}  // namespace fracvol::cli
