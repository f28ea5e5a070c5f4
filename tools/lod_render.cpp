#include "tools/lod_render.h"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "host/common/error.h"
#include "host/common/progress_bar.h"
#include "host/image/image_io.h"
#include "host/lod/camera_path.h"
#include "host/lod/frame_files.h"
#include "host/lod/lod_renderer.h"
#include "host/scene/scene_json.h"
#include "host/volume/volume_scene.h"
#include "tools/cluster_options.h"
#include "tools/scene_options.h"

namespace fracvol::cli {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string fileText(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

}  // namespace

bool wantsLodRender(const RenderOptions& o) {
    return o.lod || o.frames || o.camera_path || o.zoom_to || o.zoom || o.resume || !o.store.empty() ||
           o.host_cache_mb.has_value();
}

int runLodRender(const RenderOptions& o) {
    const auto t0 = Clock::now();
    if (o.mpi || o.nodes) throw InputError(std::string(o.mpi ? "--mpi" : "--nodes") +
                                           ": the multi-resolution renderer (render.lod) runs on one node for now");
    std::vector<std::string> sets = o.sets;
    // --volume first, so that a --set of volume.* still applies on top of it
    if (!o.volume.empty())
        sets.insert(sets.begin(), {"volume.source=file", "volume.path=" + nlohmann::json(o.volume).dump()});
    sets.push_back("render.lod=true");  // last: the options that ask for levels win
    Scene scene = sceneFromOptions(o.scene_file, sets, o.width, o.height);
    std::optional<lod::LodFileVolume> file;
    if (scene.volume.source == VolumeSource::File) {
        const volume::LoadedVolume loaded = volume::loadSceneVolume(scene);
        scene = loaded.scene.scene;
        file = lod::LodFileVolume{loaded.volume, loaded.scene.window};
        if (!o.quiet) std::fprintf(stderr, "fracvol: %s\n", volume::describeLoaded(loaded).c_str());
    }

    const int frames = o.frames ? lod::parseFrameCount(*o.frames, "--frames") : 1;
    if (o.zoom_to.has_value() != o.zoom.has_value())
        throw InputError(o.zoom_to ? "--zoom-to needs --zoom FACTOR" : "--zoom needs --zoom-to X,Y,Z");
    if (o.zoom_to && o.camera_path) throw InputError("--camera-path and --zoom-to: give one of them");
    if (frames > 1 && !o.zoom_to && !o.camera_path)
        throw InputError("--frames " + std::to_string(frames) + ": a sequence needs --camera-path or --zoom-to/--zoom");
    std::optional<lod::CameraPath> path;
    if (o.camera_path) path = lod::readCameraPath(*o.camera_path, scene.camera);
    Vec3 zoom_point{};
    double zoom_factor = 1;
    if (o.zoom_to) {
        zoom_point = lod::parseVec3(*o.zoom_to, "--zoom-to");
        zoom_factor = lod::parseZoomFactor(*o.zoom, "--zoom");
    }
    const auto cameraOf = [&](int i) {
        if (path) return lod::cameraAt(*path, i, frames);
        if (o.zoom_to) return lod::zoomCamera(scene.camera, zoom_point, zoom_factor, i, frames);
        return scene.camera;
    };

    const lod::FramePattern pattern(o.output, frames);
    checkOutputWritable(pattern.pathOf(0));
    // what makes the files of a sequence: --resume continues only the same sequence
    std::string fingerprint = sceneJsonText(scene) + "\nframes " + std::to_string(frames);
    if (o.zoom_to) fingerprint += "\nzoom-to " + *o.zoom_to + " zoom " + *o.zoom;
    if (o.camera_path) fingerprint += "\ncamera-path " + fileText(*o.camera_path);
    int first = 0;
    if (o.resume) {
        lod::checkResumable(pattern, fingerprint, frames);
        first = lod::firstMissingFrame(pattern, frames);
    }

    lod::LodOptions options;
    if (o.cache_mb) options.cache_bytes = cacheBytesOption("--cache-mb", *o.cache_mb);
    if (o.tile) options.tile = wholeNumber("--tile", *o.tile, 1, 4096);
    if (o.host_cache_mb) options.host_bytes = cacheBytesOption("--host-cache-mb", *o.host_cache_mb);
    auto device = makeLodDevice(o.backend, deviceSelector(o.backend, o.device));
    std::optional<lod::BrickStore> store;
    if (!o.store.empty()) {
        store.emplace(o.store, file ? lod::fileStoreKey(*file->volume, file->window, scene.lattice.brick_size)
                                    : lod::fractalStoreKey(scene, device->supportsDouble()));
        options.store = &*store;
    }
    // every camera of the sequence is checked before the first frame (a zoom too deep for double)
    for (int i = first; i < frames; ++i) (void)cameraOf(i);
    lod::LodRenderer renderer(*device, scene, options, file ? &*file : nullptr);
    const double setup_seconds = since(t0);
    if (frames > 1 && !o.resume) lod::writeSequenceManifest(pattern, fingerprint, frames);
    if (!o.quiet) {
        std::fprintf(stderr,
                     "fracvol: levels: %d (level 0 %lld x %lld x %lld voxels, bricks of %d^3), cache %d slots "
                     "(%.0f MiB) on %s%s\n",
                     renderer.pyramid().levels, (long long)renderer.pyramid().dims0[0],
                     (long long)renderer.pyramid().dims0[1], (long long)renderer.pyramid().dims0[2],
                     renderer.pyramid().brickSize(), renderer.slots(), double(options.cache_bytes) / 1048576.0,
                     device->deviceName().c_str(), store ? (", store " + o.store).c_str() : "");
        if (const lod::FileLevels* levels = renderer.fileLevels())
            std::fprintf(stderr, "fracvol: the volume's %d coarser levels filtered in %.2f s (%.1f MiB, host)\n",
                         renderer.pyramid().levels - 1, levels->filterSeconds(), double(levels->bytes()) / 1048576.0);
        if (first > 0) std::fprintf(stderr, "fracvol: --resume: frames 0..%d are there, from frame %d on\n", first - 1, first);
    }
    const bool show_progress = !o.quiet && stderrIsTerminal();
    ProgressBar bar(frames > 1 ? "frames" : "render", show_progress);
    const auto& bg = scene.render.background;
    double render_seconds = 0, write_seconds = 0;
    std::uint64_t produced = 0, from_store = 0;
    for (int i = first; i < frames; ++i) {
        lod::LodFrameStats st;
        const double done = double(i - first), todo = double(frames - first);
        const Image image = renderer.render(cameraOf(i), &st, [&](double f) { bar.update((done + f) / todo); });
        render_seconds += st.seconds;
        produced += st.produced;
        from_store += st.from_store;
        const auto tw = Clock::now();
        writeImage(pattern.pathOf(i), image, {float(bg[0]), float(bg[1]), float(bg[2])});
        write_seconds += since(tw);
        if (!o.quiet) {
            bar.finish();
            const double reuse = st.bricks_used ? 100.0 * double(st.bricks_reused) / double(st.bricks_used) : 100.0;
            std::fprintf(stderr,
                         "fracvol: frame %d/%d %s: %llu bricks (%llu made%s, %llu from store, %llu from host cache, "
                         "%llu resident: %.0f %% reused), %llu proved empty, %llu evicted, %llu passes, %.3f s (make "
                         "%.3f, store and host cache %.3f, cast %.3f)\n",
                         i + 1, frames, pattern.pathOf(i).c_str(), (unsigned long long)st.bricks_used,
                         (unsigned long long)st.produced,
                         st.double_bricks ? (", " + std::to_string(st.double_bricks) + " in double").c_str() : "",
                         (unsigned long long)st.from_store, (unsigned long long)st.from_host,
                         (unsigned long long)st.bricks_reused, reuse,
                         (unsigned long long)st.proved_empty, (unsigned long long)st.evictions, (unsigned long long)st.passes, st.seconds,
                         st.produce_seconds, st.store_seconds, st.render_seconds);
        }
    }
    bar.finish();
    if (!o.quiet)
        std::fprintf(stderr,
                     "fracvol: %d frame%s in %.2f s: set-up %.2f s (%sdevice, kernels' first build), frames %.2f s, "
                     "writing %.2f s; %llu bricks made, %llu read from the store\n",
                     frames - first, frames - first == 1 ? "" : "s", since(t0), setup_seconds,
                     file ? "volume read, its levels filtered, " : "", render_seconds,
                     write_seconds, (unsigned long long)produced, (unsigned long long)from_store);
    return 0;
}

}  // namespace fracvol::cli
