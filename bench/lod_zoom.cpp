// The zoom benchmark of docs/lod.md (not a Google Benchmark: one sequence, frame by frame).
//   lod_zoom SCENE.json FRAMES X,Y,Z FACTOR [--cache-mb N] [--host-cache-mb N] [--store DIR] [--resident] [--first-frames K] [--from-frame F] [--resident-until F] [--probe N] [--tile N] [--backend B]
// Renders the --zoom-to sequence as `fracvol render` does and prints, per frame, its time, the
// bricks it made, read from the store and found resident, and the share of the frame's bricks
// that the previous frame had left resident. --resident renders every frame a second time
// straight after, its bricks then resident, and prints that time too: the cost of making
// bricks on demand is the ratio of the two.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <optional>
#include <string>

#include "host/common/error.h"
#include "host/lod/camera_path.h"
#include "host/lod/lod_renderer.h"
#include "host/scene/scene_json.h"

using namespace fracvol;

int main(int argc, char** argv) {
    if (argc < 5) {
        std::fprintf(stderr, "usage: lod_zoom SCENE.json FRAMES X,Y,Z FACTOR [--cache-mb N] [--host-cache-mb N] [--store DIR] [--resident] "
                             "[--first-frames K] [--from-frame F] [--backend opencl|reference]\n");
        return 2;
    }
    try {
        Scene scene = loadSceneFile(argv[1], defaultScene());
        scene.render.lod = true;
        const int frames = lod::parseFrameCount(argv[2]);
        const Vec3 point = lod::parseVec3(argv[3]);
        const double factor = lod::parseZoomFactor(argv[4]);
        lod::LodOptions options;
        std::string store_dir, backend = "opencl";
        bool resident = false;
        int first_frames = 0;  // render only K frames of the sequence (0: all)
        int from_frame = 0;    // starting at this one (with a cold cache)
        int resident_until = 1 << 30;  // --resident repeats frames before this one only
        for (int i = 5; i < argc; ++i) {
            if (!std::strcmp(argv[i], "--cache-mb") && i + 1 < argc) options.cache_bytes = std::stoull(argv[++i]) << 20;
            else if (!std::strcmp(argv[i], "--host-cache-mb") && i + 1 < argc) options.host_bytes = std::stoull(argv[++i]) << 20;
            else if (!std::strcmp(argv[i], "--store") && i + 1 < argc) store_dir = argv[++i];
            else if (!std::strcmp(argv[i], "--backend") && i + 1 < argc) backend = argv[++i];
            else if (!std::strcmp(argv[i], "--resident")) resident = true;
            else if (!std::strcmp(argv[i], "--first-frames") && i + 1 < argc) first_frames = std::stoi(argv[++i]);
            else if (!std::strcmp(argv[i], "--from-frame") && i + 1 < argc) from_frame = std::stoi(argv[++i]);
            else if (!std::strcmp(argv[i], "--resident-until") && i + 1 < argc) resident_until = std::stoi(argv[++i]);
            else if (!std::strcmp(argv[i], "--probe") && i + 1 < argc) options.probe_misses = std::stoi(argv[++i]);
            else if (!std::strcmp(argv[i], "--tile") && i + 1 < argc) options.tile = std::stoi(argv[++i]);
            else throw InputError(std::string("unknown option ") + argv[i]);
        }
        auto device = makeLodDevice(backend, "");
        std::optional<lod::BrickStore> store;
        if (!store_dir.empty()) {
            store.emplace(store_dir, lod::LodRenderer::storeKey(scene, device->supportsDouble()));
            options.store = &*store;
        }
        lod::LodRenderer renderer(*device, scene, options);
        std::printf("frame,seconds,made,from_store,bricks,reused_share,evictions,double,resident_seconds,make_s,store_s,"
                    "cast_s,passes,resident_cast_s,resident_passes,iterations,from_host\n");
        double total = 0, total_resident = 0, total_repeated = 0, reuse_sum = 0;
        int repeated = 0;
        const int start = std::clamp(from_frame, 0, frames - 1);
        const int rendered = first_frames > 0 ? std::min(first_frames, frames - start) : frames - start;
        for (int f = start; f < start + rendered; ++f) {
            const CameraSettings cam = lod::zoomCamera(scene.camera, point, factor, f, frames);
            lod::LodFrameStats st;
            renderer.render(cam, &st);
            double again = 0;
            lod::LodFrameStats st2;
            if (resident && f < resident_until) {
                renderer.render(cam, &st2);
                again = st2.seconds;
                if (st2.produced + st2.from_store > 0)
                    std::fprintf(stderr, "frame %d: %llu bricks did not stay resident for the repeat\n", f,
                                 (unsigned long long)(st2.produced + st2.from_store));
            }
            const double reuse = st.bricks_used ? double(st.bricks_reused) / double(st.bricks_used) : 1.0;
            std::printf("%d,%.4f,%llu,%llu,%llu,%.4f,%llu,%llu,%.4f,%.4f,%.4f,%.4f,%llu,%.4f,%llu,%llu,%llu\n", f, st.seconds,
                        (unsigned long long)st.produced, (unsigned long long)st.from_store,
                        (unsigned long long)st.bricks_used, reuse, (unsigned long long)st.evictions,
                        (unsigned long long)st.double_bricks, again, st.produce_seconds, st.store_seconds,
                        st.render_seconds, (unsigned long long)st.passes, st2.render_seconds,
                        (unsigned long long)st2.passes, (unsigned long long)st.iterations,
                        (unsigned long long)st.from_host);
            std::fflush(stdout);
            total += st.seconds;
            total_resident += again;
            if (resident && f < resident_until) {
                total_repeated += st.seconds;
                ++repeated;
            }
            if (f > start) reuse_sum += reuse;
        }
        std::printf("# frames %d of %d: %.2f s on demand (%.3f s a frame)", rendered, frames, total, total / rendered);
        if (resident && repeated)
            std::printf("; the %d frames repeated: %.2f s on demand, %.2f s resident (%.3f s a frame), ratio %.3f",
                        repeated, total_repeated, total_resident, total_resident / repeated,
                        total_repeated / total_resident);
        std::printf(", mean reuse of the previous frame's bricks %.3f\n",
                    rendered > 1 ? reuse_sum / (rendered - 1) : 1.0);
        if (store) {
            const auto s = store->stats();
            std::printf("# store: %llu hits, %llu missing, %llu rejected, %llu written\n", (unsigned long long)s.reads_hit,
                        (unsigned long long)s.reads_missing, (unsigned long long)s.rejected, (unsigned long long)s.writes);
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "lod_zoom: %s\n", e.what());
        return 2;
    }
    return 0;
}
