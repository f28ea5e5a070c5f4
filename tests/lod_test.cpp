// The multi-resolution renderer (docs/lod.md): levels, bricks made on demand, budgets, the store.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "host/lod/lod_renderer.h"
#include "host/render/lod_device.h"
#include "host/scene/scene.h"

namespace fracvol::lod {
namespace {

Scene smallScene(int size = 96, int dims = 129) {
    Scene s = defaultScene();
    s.render.width = size;
    s.render.height = size;
    s.render.lod = true;
    s.lattice.dims = {dims, dims, dims};
    return s;
}

Image renderWith(LodDevice& device, const Scene& scene, std::uint64_t budget, LodFrameStats* st = nullptr,
                 BrickStore* store = nullptr) {
    LodOptions o;
    o.cache_bytes = budget;
    o.store = store;
    LodRenderer r(device, scene, o);
    return r.render(scene.camera, st);
}

std::size_t differing(const Image& a, const Image& b, float tol) {
    std::size_t n = 0;
    for (std::size_t i = 0; i < a.rgba.size(); ++i)
        if (!(std::fabs(a.rgba[i] - b.rgba[i]) <= tol)) ++n;
    return n;
}

TEST(LodRenderTest, SmokeTwinAndOpenCl) {
    const Scene scene = smallScene();
    auto twin = makeLodDevice("reference", "");
    auto cl = makeLodDevice("opencl", "");
    LodFrameStats st_twin, st_cl;
    const Image a = renderWith(*twin, scene, 256ull << 20, &st_twin);
    const Image b = renderWith(*cl, scene, 256ull << 20, &st_cl);
    double alpha = 0;
    for (std::size_t i = 3; i < a.rgba.size(); i += 4) alpha += a.rgba[i];
    std::printf("twin: produced %llu passes %llu samples %llu skipped %llu alpha %.1f; cl produced %llu passes %llu %.3fs\n",
                (unsigned long long)st_twin.produced, (unsigned long long)st_twin.passes,
                (unsigned long long)st_twin.samples, (unsigned long long)st_twin.skipped, alpha,
                (unsigned long long)st_cl.produced, (unsigned long long)st_cl.passes, st_cl.seconds);
    EXPECT_GT(alpha, 100.0);
    EXPECT_LT(differing(a, b, 2e-3f), a.rgba.size() / 100);
}

}  // namespace
}  // namespace fracvol::lod
