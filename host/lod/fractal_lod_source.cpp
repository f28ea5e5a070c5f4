#include "host/lod/fractal_lod_source.h"

#include <cfloat>
#include <cmath>
#include <sstream>

#include "host/render/frame_params.h"
#include "host/scene/scene_json.h"

namespace fracvol::lod {
namespace {

// Float is kept while a level's spacing spans at least this many float steps (ulps) of the
// largest slice coordinate of the brick; below it auto takes double (docs/lod.md).
constexpr double kFloatUlpsPerVoxel = 256.0;

}  // namespace

FractalParams64 fractalParams64(const FractalSettings& fractal) {
    FractalParams64 p{};
    const SliceFrame sf = sliceFrame(fractal.slice);
    for (std::size_t i = 0; i < 4; ++i) {
        p[i] = sf.origin[i];
        p[4 + i] = sf.u[i];
        p[8 + i] = sf.v[i];
        p[12 + i] = sf.w[i];
        p[16 + i] = fractal.c[i];
    }
    p[20] = fractal.bailout;
    p[21] = fractal.period_tolerance;
    return p;
}

std::string fractalStoreKey(const Scene& scene, bool device_has_double) {
    Scene key;
    key.fractal = scene.fractal;
    key.lattice = scene.lattice;
    std::ostringstream s;
    s << "fracvol multi-resolution bricks v1\n" << sceneJsonText(key) << "\n";
    // auto makes float bricks where the device has no doubles
    if (scene.fractal.precision == FractalPrecision::Auto) s << "double available: " << device_has_double << "\n";
    return s.str();
}

LodBrickJob fractalJob(const Scene& scene, const Pyramid& pyramid, const FractalParams64& params64,
                       bool device_has_double, const BrickKey& key, int slot) {
    LodBrickJob job;
    job.slot = slot;
    job.bounds = apronBounds(pyramid, key);
    const int B = pyramid.brickSize(), E = B + 3;
    const std::int64_t b[3] = {key.x, key.y, key.z};
    const auto& lat = scene.lattice;
    double corner_lo[3], corner_hi[3];
    double h_min = INFINITY;
    for (std::size_t a = 0; a < 3; ++a) {
        const std::int64_t o = b[a] * B;
        const double h = (lat.box_max[a] - lat.box_min[a]) / double(pyramid.dims0[a] - 1) * std::ldexp(1.0, key.level);
        job.reals[a] = lat.box_min[a] + double(o - 1) * h;
        job.reals[3 + a] = h;
        corner_lo[a] = job.reals[a];
        corner_hi[a] = corner_lo[a] + double(E) * h;
        h_min = std::min(h_min, h);
    }
    switch (scene.fractal.precision) {
        case FractalPrecision::Float: job.f64 = false; break;
        case FractalPrecision::Double: job.f64 = true; break;
        case FractalPrecision::Auto: {
            // the largest 4D coordinate over the brick's corners: float resolves it to ulp(r)
            double r = 0;
            for (int c = 0; c < 8; ++c) {
                const double p[3] = {(c & 1) ? corner_hi[0] : corner_lo[0], (c & 2) ? corner_hi[1] : corner_lo[1],
                                     (c & 4) ? corner_hi[2] : corner_lo[2]};
                for (std::size_t i = 0; i < 4; ++i)
                    r = std::max(r, std::fabs(params64[i] + p[0] * params64[4 + i] + p[1] * params64[8 + i] +
                                              p[2] * params64[12 + i]));
            }
            // and at least 1: the orbit's own values are of that order until they escape
            r = std::max(r, 1.0);
            job.f64 = h_min < kFloatUlpsPerVoxel * double(FLT_EPSILON) * r && device_has_double;
            break;
        }
    }
    return job;
}

FractalLodSource::FractalLodSource(const Scene& scene, const Pyramid& pyramid, bool device_has_double,
                                   double highest_empty_value)
    : scene_(scene), pyramid_(pyramid), device_has_double_(device_has_double),
      params_(makeFractalParams(scene.fractal, scene.lattice)), params64_(fractalParams64(scene.fractal)),
      empty_test_(scene.fractal, params64_, highest_empty_value) {}

bool FractalLodSource::provedEmpty(const BrickKey& key) const {
    if (!empty_test_.enabled()) return false;
    const LodBrickJob j = job(key, 0);
    std::array<double, 3> lo, hi;
    for (std::size_t a = 0; a < 3; ++a) {
        lo[a] = j.reals[a] + j.bounds[a] * j.reals[3 + a];
        hi[a] = j.reals[a] + j.bounds[3 + a] * j.reals[3 + a];
    }
    return empty_test_.provesEmpty(lo, hi);
}

bool FractalLodSource::provedEmptyBlock(int level, const Dims64& first, const Dims64& last) const {
    if (!empty_test_.enabled()) return false;
    const LodBrickJob a = job(BrickKey{level, first[0], first[1], first[2]}, 0);
    const LodBrickJob b = job(BrickKey{level, last[0], last[1], last[2]}, 0);
    std::array<double, 3> lo, hi;
    for (std::size_t i = 0; i < 3; ++i) {
        lo[i] = a.reals[i] + a.bounds[i] * a.reals[3 + i];
        hi[i] = b.reals[i] + b.bounds[3 + i] * b.reals[3 + i];
    }
    return empty_test_.provesEmpty(lo, hi);
}

LodMade FractalLodSource::make(LodDevice& device, const std::vector<BrickKey>& keys,
                               const std::vector<int>& slots) const {
    std::vector<LodBrickJob> jobs;
    LodMade made;
    for (std::size_t i = 0; i < keys.size(); ++i) {
        jobs.push_back(job(keys[i], slots[i]));
        if (jobs.back().f64) ++made.double_bricks;
    }
    made.produced = device.produce(params_, params64_, jobs);
    return made;
}

}  // namespace fracvol::lod
