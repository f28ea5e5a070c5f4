// Bricks: the id mapping round-trips, the pool holds exactly the lattice's
// voxels (apron included), bricked sampling is bit-identical to flat
// trilinear sampling everywhere, and both backends count touched bricks.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "host/common/error.h"
#include "host/render/brick_pool.h"
#include "host/render/frame_params.h"
#include "host/render/macro_grid.h"
#include "kernels/shared/raycast.h"
#include "tests/test_support.h"

namespace fracvol {
namespace {

using Dims = std::array<int, 3>;

std::size_t flatIndex(const Dims& d, int x, int y, int z) {
    return std::size_t(x) + std::size_t(d[0]) * (std::size_t(y) + std::size_t(d[1]) * z);
}

// A random lattice with random periods and its flat per-voxel gradients.
HostLattice randomLattice(Dims dims, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-1, 2);
    auto l = test::syntheticLattice(dims, [&](int, int, int) { return u(rng); });
    for (auto& p : l.periods) p = static_cast<std::uint8_t>(rng() % 7);
    l.gradients.resize(l.values.size());
    for (int z = 0; z < dims[2]; ++z)
        for (int y = 0; y < dims[1]; ++y)
            for (int x = 0; x < dims[0]; ++x)
                l.gradients[flatIndex(dims, x, y, z)] =
                    shared::fv_voxel_gradient(l.values.data(), dims[0], dims[1], dims[2], x, y, z);
    return l;
}

// The unbricked reconstruction (the flat layout this project had before
// bricks): same expressions, flat strides.
template <typename T>
T flatTrilinear(const std::vector<T>& a, const Dims& d, float4 p) {
    float tx, ty, tz;
    const int ix = shared::fv_cell_axis(p.x, d[0], &tx);
    const int iy = shared::fv_cell_axis(p.y, d[1], &ty);
    const int iz = shared::fv_cell_axis(p.z, d[2], &tz);
    const std::size_t sx = 1, sy = d[0], sz = std::size_t(d[0]) * d[1];
    const T* v = a.data() + flatIndex(d, ix, iy, iz);
    auto lerp = [](T x, T y, float t) { return x + (y - x) * t; };
    T x00 = lerp(v[0], v[sx], tx), x10 = lerp(v[sy], v[sy + sx], tx);
    T x01 = lerp(v[sz], v[sz + sx], tx), x11 = lerp(v[sz + sy], v[sz + sy + sx], tx);
    return lerp(lerp(x00, x10, ty), lerp(x01, x11, ty), tz);
}

int flatPeriod(const HostLattice& l, float4 p) {
    auto axis = [](float c, int n) { return std::clamp(int(std::floor(c + 0.5f)), 0, n - 1); };
    return l.periods[flatIndex(l.dims, axis(p.x, l.dims[0]), axis(p.y, l.dims[1]), axis(p.z, l.dims[2]))];
}

// Coordinates along one axis: every voxel, and around every brick border
// (exactly on it, just before and after, halfway), outside the box on both
// sides, and a few random ones.
std::vector<float> axisCoordinates(int n, int b, std::mt19937& rng) {
    std::vector<float> c;
    for (int i = 0; i < n; ++i) c.push_back(float(i));
    for (int k = 0; k * b <= n; ++k)
        for (float d : {-0.5f, -1e-3f, 0.0f, 1e-3f, 0.5f}) c.push_back(float(k * b) + d);
    for (float d : {-0.7f, -1e-4f, float(n - 1) + 1e-4f, float(n - 1) + 0.7f, float(n - 1) - 1e-4f}) c.push_back(d);
    std::uniform_real_distribution<float> u(0, float(n - 1));
    for (int i = 0; i < 8; ++i) c.push_back(u(rng));
    return c;
}

// Truth: linear index -> id -> index is the identity for every brick of every
// level; level-0 bricks partition the cells [0, n-2] per axis (brick b owns
// cells [b*B, (b+1)*B), the last one clipped).
TEST(BrickIdTest, MappingRoundTripsForAllBricks) {
    for (Dims d : {Dims{2, 2, 2}, Dims{9, 13, 7}, Dims{17, 17, 17}, Dims{33, 64, 65}, Dims{100, 37, 5}})
        for (int shift = 1; shift <= 6; ++shift) {
            const BrickLayout layout = brickLayout(d, 1 << shift);
            int total = 0;
            for (int level = 0; shared::fv_level_bricks(d[0], d[1], d[2], shift, level) > 0; ++level)
                total += shared::fv_level_bricks(d[0], d[1], d[2], shift, level);
            for (int i = 0; i < total; ++i) {
                const auto id = shared::fv_brick_id(i, d[0], d[1], d[2], shift);
                ASSERT_EQ(shared::fv_brick_index(id, d[0], d[1], d[2], shift), i)
                    << "dims " << d[0] << "x" << d[1] << "x" << d[2] << " B " << (1 << shift) << " level " << id.level;
                if (i < layout.count()) {
                    ASSERT_EQ(id.level, 0) << i;
                    ASSERT_EQ(i, id.x + layout.bricks[0] * (id.y + layout.bricks[1] * id.z));
                    const int ids[3] = {id.x, id.y, id.z};
                    for (int a = 0; a < 3; ++a) {
                        const int o = shared::fv_brick_origin(ids[a], shift, 0);
                        ASSERT_EQ(o, ids[a] << shift);
                        ASSERT_LE(o, d[a] - 2) << "a brick owns at least one cell, axis " << a;
                    }
                } else {
                    ASSERT_GT(id.level, 0) << i;
                }
            }
            for (int a = 0; a < 3; ++a) {
                EXPECT_GE(layout.bricks[a] << shift, d[a] - 1) << "bricks cover the cells, axis " << a;
                EXPECT_LT((layout.bricks[a] - 1) << shift, d[a] - 1) << "no empty brick, axis " << a;
            }
        }
}

// Truth: slot voxel (lx, ly, lz) of brick (bx, by, bz) holds the lattice's
// voxel (bx*B + lx, ...) clamped to the last one; the stored gradients are
// the lattice-wide central differences (so across brick borders too), packed.
TEST(BrickPoolTest, SlotsHoldTheLatticeVoxelsWithTheirApron) {
    for (Dims d : {Dims{19, 9, 17}, Dims{17, 33, 5}})
        for (int b : {4, 8}) {
            const auto l = randomLattice(d, 3u + b);
            const auto pool = buildBrickPool(l, b);
            const int e = b + 1;
            for (int brick = 0; brick < pool.layout.count(); ++brick) {
                const auto id = shared::fv_brick_id(brick, d[0], d[1], d[2], pool.layout.shift);
                const int slot = pool.page_table[brick];
                ASSERT_EQ(pool.slot_brick[slot], brick);
                for (int lz = 0; lz < e; ++lz)
                    for (int ly = 0; ly < e; ++ly)
                        for (int lx = 0; lx < e; ++lx) {
                            const std::size_t src =
                                flatIndex(d, std::min(id.x * b + lx, d[0] - 1), std::min(id.y * b + ly, d[1] - 1),
                                          std::min(id.z * b + lz, d[2] - 1));
                            const std::size_t dst = std::size_t(slot) * e * e * e + lx + e * (ly + e * lz);
                            ASSERT_EQ(pool.values[dst], l.values[src])
                                << "brick " << brick << " local " << lx << "," << ly << "," << lz;
                            ASSERT_EQ(pool.gradients[dst], shared::fv_pack_gradient(l.gradients[src]));
                            ASSERT_EQ(pool.periods[dst], l.periods[src]);
                        }
            }
        }
}

// Truth: a slot is flagged periodic exactly when one of its voxels, apron
// included, has a period; with a single such voxel on a brick corner, the
// bricks whose aprons hold it are flagged too, and the others are not.
TEST(BrickPoolTest, SlotsWithAPeriodAreFlaggedApronIncluded) {
    const Dims d{19, 9, 17};
    auto l = randomLattice(d, 5u);
    std::fill(l.periods.begin(), l.periods.end(), std::uint8_t(0));
    l.periods[flatIndex(d, 8, 4, 12)] = 3;  // the corner of bricks (2, 1, 3) at B = 4
    const auto pool = buildBrickPool(l, 4);
    const int e = 5, slot_voxels = e * e * e;
    int flagged = 0;
    for (int slot = 0; slot < pool.slots; ++slot) {
        bool any = false;
        for (int i = 0; i < slot_voxels; ++i) any = any || pool.periods[std::size_t(slot) * slot_voxels + i] > 0;
        EXPECT_EQ(pool.slot_periodic[slot] != 0, any) << "slot " << slot;
        flagged += any ? 1 : 0;
    }
    // x = 8 lies in bricks 1 and 2 along x, y = 4 in bricks 0 and 1, z = 12 in bricks 2 and 3
    EXPECT_EQ(flagged, 8);
    // free slots stay unflagged; the byte gathers' padding follows the slots
    EXPECT_EQ(pool.slot_periodic.size(), std::size_t(pool.slots) + FV_BYTE_GATHER_PAD);
    const auto roomy = buildBrickPool(l, 4, pool.layout.count() + 3);
    for (int slot = 0; slot < roomy.slots; ++slot)
        EXPECT_EQ(roomy.slot_periodic[slot], roomy.slot_brick[slot] < 0 ? 0 : pool.slot_periodic[slot])
            << "slot " << slot;
}

// The lattice's gradients as the pool stores them: packed and unpacked.
std::vector<float4> packedGradients(const HostLattice& l) {
    std::vector<float4> g(l.gradients.size());
    for (std::size_t i = 0; i < g.size(); ++i)
        g[i] = shared::fv_unpack_gradient(shared::fv_pack_gradient(l.gradients[i]));
    return g;
}

// Truth: the flat layout's trilinear value and (packed) gradient and nearest period,
// bit for bit, at every voxel, on and around every brick border, edge and
// corner, and outside the box (clamped), for B = 8 and 32, on lattices whose
// cell counts are and are not multiples of B.
TEST(BrickSamplingTest, BrickedEqualsFlatEverywhere) {
    for (Dims d : {Dims{37, 20, 41}, Dims{33, 17, 9}, Dims{65, 9, 34}})
        for (int b : {8, 32}) {
            const auto l = randomLattice(d, 17u + b);
            const auto pool = buildBrickPool(l, b);
            const auto packed = packedGradients(l);
            std::vector<std::uint8_t> touched(pool.layout.count(), 0);
            unsigned status = 0;
            const auto v = brickedView(pool, touched.data(), &status);
            std::mt19937 rng(b);
            const auto cx = axisCoordinates(d[0], b, rng), cy = axisCoordinates(d[1], b, rng),
                       cz = axisCoordinates(d[2], b, rng);
            long long checked = 0;
            for (float z : cz)
                for (float y : cy)
                    for (float x : cx) {
                        const float4 p{x, y, z, 0};
                        ASSERT_EQ(shared::fv_sample_value(&v, p), flatTrilinear(l.values, d, p))
                            << "B " << b << " at " << x << " " << y << " " << z;
                        const float4 g = shared::fv_sample_gradient(&v, p), h = flatTrilinear(packed, d, p);
                        ASSERT_EQ(g.x, h.x) << "B " << b << " at " << x << " " << y << " " << z;
                        ASSERT_EQ(g.y, h.y) << "B " << b << " at " << x << " " << y << " " << z;
                        ASSERT_EQ(g.z, h.z) << "B " << b << " at " << x << " " << y << " " << z;
                        ASSERT_EQ(shared::fv_nearest_period(&v, p), flatPeriod(l, p))
                            << "B " << b << " at " << x << " " << y << " " << z;
                        // the brick fv_touch flags is the one whose slot the sample reads
                        int last = -1;
                        const shared::FvCell cell = shared::fv_locate(&v, p);
                        shared::fv_touch(&v, &cell, &last);
                        ASSERT_EQ(pool.page_table[last], cell.base / pool.layout.slotVoxels())
                            << "B " << b << " at " << x << " " << y << " " << z;
                        ++checked;
                    }
            EXPECT_GT(checked, 10000);
            EXPECT_EQ(status, 0u);
            for (int i = 0; i < pool.layout.count(); ++i) EXPECT_EQ(touched[i], 1) << "brick " << i;
        }
}

// Truth: at a voxel on a brick border, the sampled gradient is the central
// difference of its two neighbours, which lie in different bricks (as packed).
TEST(BrickSamplingTest, GradientsAcrossBrickBordersAreCentralDifferences) {
    const Dims d{41, 23, 30};
    const auto l = randomLattice(d, 5);
    for (int b : {8, 32}) {
        const auto pool = buildBrickPool(l, b);
        const auto v = brickedView(pool);
        for (int z = 1; z < d[2] - 1; ++z)
            for (int y = 1; y < d[1] - 1; ++y)
                for (int x = b; x < d[0] - 1; x += b) {
                    const float4 g = shared::fv_sample_gradient(&v, float4{float(x), float(y), float(z), 0});
                    const auto at = [&](int i, int j, int k) { return l.values[flatIndex(d, i, j, k)]; };
                    const float4 central{(at(x + 1, y, z) - at(x - 1, y, z)) / 2.0f,
                                         (at(x, y + 1, z) - at(x, y - 1, z)) / 2.0f,
                                         (at(x, y, z + 1) - at(x, y, z - 1)) / 2.0f, 0.0f};
                    const float4 h = shared::fv_unpack_gradient(shared::fv_pack_gradient(central));
                    ASSERT_EQ(g.x, h.x) << "B " << b << " voxel " << x << "," << y << "," << z;
                    ASSERT_EQ(g.y, h.y);
                    ASSERT_EQ(g.z, h.z);
                }
    }
}

// Truth: the per-brick min/max (the macro grid at the brick shift) bound
// every voxel the brick stores inside the lattice, and are attained.
TEST(BrickPoolTest, BrickMinMaxIsTheMacroGridAtTheBrickShift) {
    const Dims d{21, 18, 35};
    const auto l = randomLattice(d, 9);
    const auto pool = buildBrickPool(l, 8);
    const auto g = buildMacroGrid(l.values, d, pool.layout.shift);
    ASSERT_EQ(g.size(), std::size_t(pool.layout.count()));
    const int e = 9;
    for (int brick = 0; brick < pool.layout.count(); ++brick) {
        float lo = INFINITY, hi = -INFINITY;
        for (int i = 0; i < e * e * e; ++i) {
            lo = std::min(lo, pool.values[std::size_t(brick) * e * e * e + i]);
            hi = std::max(hi, pool.values[std::size_t(brick) * e * e * e + i]);
        }
        EXPECT_EQ(g.minmax[2 * brick], lo) << "brick " << brick;
        EXPECT_EQ(g.minmax[2 * brick + 1], hi) << "brick " << brick;
    }
}

// Truth: a page-table entry of -1 makes the sampler set the missing bit
// (and still read valid memory); a pool smaller than the lattice is refused.
TEST(BrickPoolTest, MissingBricksAreReportedAndSmallPoolsRefused) {
    const Dims d{20, 20, 20};
    const auto l = randomLattice(d, 1);
    auto pool = buildBrickPool(l, 8);
    unsigned status = 0;
    const auto v = brickedView(pool, nullptr, &status);
    shared::fv_sample_value(&v, float4{3, 3, 3, 0});
    EXPECT_EQ(status, 0u);
    pool.page_table[0] = -1;
    shared::fv_sample_value(&v, float4{3, 3, 3, 0});
    EXPECT_EQ(status, FV_STATUS_BRICK_MISSING);
    EXPECT_THROW(buildBrickPool(l, 8, pool.layout.count() - 1), InputError);
    EXPECT_THROW(brickLayout(d, 12), InputError);
    EXPECT_THROW(brickLayout(d, 128), InputError);
    EXPECT_EQ(buildBrickPool(l, 8, pool.layout.count() + 3).slots, pool.layout.count() + 3);
}

Image renderWith(RenderBackend& b, const Scene& s) {
    Image img;
    b.render(makeRenderParams(s), bakeTransferFunction(s.transfer), periodPalette(s.transfer), img, {});
    return img;
}

// Truth: the image does not depend on B (bit-identical), on either backend;
// both count the same bricks touched; a frame that looks through every
// voxel column touches every brick.
TEST(BrickRenderTest, ImagesAreIndependentOfBrickSizeAndBricksAreCounted) {
    Scene s = test::smallDefaultScene(48, 40);
    s.shading.model = ShadingModel::Phong;
    auto cl = test::openclBackend();
    auto ref = test::referenceBackend();
    ref->generateFractal(makeFractalParams(s.fractal, s.lattice));
    cl->setLattice(ref->readLattice());
    Image base;
    for (int b : {8, 16, 32, 64}) {
        for (RenderBackend* be : {cl.get(), ref.get()}) {
            be->configureBricks(b);
            Image img;
            const auto st =
                be->render(makeRenderParams(s), bakeTransferFunction(s.transfer), periodPalette(s.transfer), img, {});
            EXPECT_GT(st.bricks_touched, 0u) << be->name() << " B " << b;
            EXPECT_LE(st.bricks_touched, st.bricks) << be->name() << " B " << b;
            if (be == ref.get()) {
                if (base.rgba.empty()) base = img;
                ASSERT_EQ(img.rgba, base.rgba) << "twin, B " << b;
            }
        }
        // the kernel and the twin touch the same bricks
        Image a;
        const auto sa =
            cl->render(makeRenderParams(s), bakeTransferFunction(s.transfer), periodPalette(s.transfer), a, {});
        const auto sb =
            ref->render(makeRenderParams(s), bakeTransferFunction(s.transfer), periodPalette(s.transfer), a, {});
        EXPECT_EQ(sa.bricks_touched, sb.bricks_touched) << "B " << b;
    }
    // OpenCL at B = 8 and 64: bit-identical images
    cl->configureBricks(8);
    const Image c8 = renderWith(*cl, s);
    cl->configureBricks(64);
    const Image c64 = renderWith(*cl, s);
    EXPECT_EQ(c8.rgba, c64.rgba);
    EXPECT_THROW(cl->configureBricks(24), InputError);
    EXPECT_THROW(cl->configureBricks(8, 3), InputError) << "a pool smaller than the lattice";
    EXPECT_EQ(renderWith(*cl, s).rgba, c64.rgba) << "a refused configuration changes nothing";

    const Dims d{30, 21, 40};
    const Scene syn = test::syntheticScene(d, 0.05);
    cl->setLattice(test::syntheticLattice(d, [](int x, int y, int z) { return float(x + y + z); }));
    cl->configureBricks(8);
    Image img;
    const auto st =
        cl->render(makeRenderParams(syn), bakeTransferFunction(syn.transfer), periodPalette(syn.transfer), img, {});
    EXPECT_EQ(st.bricks, std::uint64_t(4 * 3 * 5));
    EXPECT_EQ(st.bricks_touched, st.bricks);
}

// Truth: a packed gradient keeps each component to within 1/255 of the
// largest one (8-bit mantissas under a shared exponent), so its direction to
// within sqrt(3)/255 rad (0.4 degrees); zero stays exactly zero, NaN and
// infinities become zero, gradients beyond 2^7 saturate.
TEST(PackedGradientTest, ComponentsWithinOnePart255OfTheLargest) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> unit(-1.0f, 1.0f), expo(-20.0f, 6.0f);
    double worst_angle = 0;
    for (int i = 0; i < 200000; ++i) {
        const float s = std::exp2(expo(rng));
        const float4 g{unit(rng) * s, unit(rng) * s, unit(rng) * s, 0.0f};
        const float4 h = shared::fv_unpack_gradient(shared::fv_pack_gradient(g));
        const float m = std::max({std::fabs(g.x), std::fabs(g.y), std::fabs(g.z)});
        ASSERT_LE(std::fabs(h.x - g.x), m / 255) << i;
        ASSERT_LE(std::fabs(h.y - g.y), m / 255) << i;
        ASSERT_LE(std::fabs(h.z - g.z), m / 255) << i;
        ASSERT_EQ(h.w, 0.0f);
        const double c = shared::dot(g, h) / (shared::length(g) * shared::length(h));
        worst_angle = test::worseOf(worst_angle, std::acos(std::clamp(c, -1.0, 1.0)));  // NaN fails
    }
    EXPECT_LE(worst_angle, std::sqrt(3.0) / 255);
    const auto roundTrip = [](float4 g) { return shared::fv_unpack_gradient(shared::fv_pack_gradient(g)); };
    for (const float4 g :
         {float4{0, 0, 0, 0}, float4{NAN, 1, 0, 0}, float4{INFINITY, 0, 0, 0}, float4{1e-9f, 0, 0, 0}}) {
        const float4 h = roundTrip(g);
        EXPECT_EQ(h.x, 0.0f);
        EXPECT_EQ(h.y, 0.0f);
        EXPECT_EQ(h.z, 0.0f);
    }
    EXPECT_EQ(roundTrip(float4{1000, 0, 0, 0}).x, 255.0f / 256.0f * 128.0f);
    EXPECT_EQ(roundTrip(float4{-0.5f, 0.25f, 0, 0}).x, -0.5f);
    EXPECT_EQ(roundTrip(float4{-0.5f, 0.25f, 0, 0}).y, 0.25f);
    // the packet ray caster's decoding pieces give the same components
    for (int i = 0; i < 100000; ++i) {
        const float m = std::exp2(expo(rng));
        const std::uint32_t w = shared::fv_pack_gradient(float4{unit(rng) * m, unit(rng) * m, unit(rng) * m, 0.0f});
        const float4 h = shared::fv_unpack_gradient(w);
        const float scale = shared::fv_gradient_scale_lanes(w);
        ASSERT_EQ(scale * (shared::fv_gradient_biased_lanes(w, 0) - FV_GRADIENT_BIAS), h.x) << i;
        ASSERT_EQ(scale * (shared::fv_gradient_biased_lanes(w, 1) - FV_GRADIENT_BIAS), h.y) << i;
        ASSERT_EQ(scale * (shared::fv_gradient_biased_lanes(w, 2) - FV_GRADIENT_BIAS), h.z) << i;
    }
}

}  // namespace
}  // namespace fracvol
