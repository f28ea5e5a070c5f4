// The multi-resolution renderer (docs/lod.md): levels, bricks made on demand, budgets, the store,
// deep zoom in double.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "host/common/error.h"
#include "host/lod/lod_renderer.h"
#include "host/lod/empty_bricks.h"
#include "host/render/lod_device.h"
#include "host/render/macro_grid.h"
#include "host/render/render_job.h"
#include "host/scene/scene.h"
#include "kernels/shared/lod.h"
#include "tests/oracle/quaternion_oracle.h"
#include "tests/test_support.h"

namespace fracvol::lod {
namespace {

namespace fs = std::filesystem;

// The default scene's fractal, small.
Scene smallScene(int size = 64, int dims = 129) {
    Scene s = defaultScene();
    s.render.width = size;
    s.render.height = size;
    s.render.lod = true;
    s.lattice.dims = {dims, dims, dims};
    s.lattice.brick_size = 16;
    return s;
}

std::unique_ptr<LodDevice> openclDevice() { return makeLodDevice("opencl", ""); }

Image renderWith(LodDevice& device, const Scene& scene, std::uint64_t budget, LodFrameStats* st = nullptr,
                 BrickStore* store = nullptr, int tile = 32, int probe = 4) {
    LodOptions o;
    o.cache_bytes = budget;
    o.store = store;
    o.tile = tile;
    o.probe_misses = probe;
    LodRenderer r(device, scene, o);
    return r.render(scene.camera, st);
}

bool sameBytes(const Image& a, const Image& b) { return test::sameColourBytes(a, b); }

double coverage(const Image& img) { return test::meanAlpha(img); }

std::uint64_t slotBytes(const Scene& s) { return bytesPerSlot(s.lattice.brick_size); }

struct TempDir {
    fs::path path;
    TempDir() {
        char tmpl[] = "/tmp/fracvol_lod_XXXXXX";
        path = mkdtemp(tmpl);
    }
    ~TempDir() { fs::remove_all(path); }
};

// --- the level rule ---

TEST(LodLevelTest, LevelFollowsThePixelFootprint) {
    Scene s = smallScene(200, 1025);
    for (double bias : {0.0, 1.0, -1.5}) {
        s.render.lod_bias = bias;
        const Pyramid p = makePyramid({1025, 1025, 1025}, 16);
        const LodFrame f = makeLodFrame(s, p);
        // independently: a pixel spans 2 tan(fov/2) / height radians; level 0 voxel 3/1024
        const double alpha = 2 * std::tan(s.camera.fov_deg * std::numbers::pi / 360) / s.render.height;
        const double h0 = 3.0 / 1024;
        for (double t = 0.01; t < 200; t *= 1.07) {
            const double footprint = t * alpha;
            const int expect = std::clamp(int(std::floor(std::log2(footprint / h0) + bias)), 0, p.levels - 1);
            const int got = levelAt(f, t);
            // at a boundary float rounding of lod_scale may tip it either way
            const double frac = std::log2(footprint / h0) + bias - std::floor(std::log2(footprint / h0) + bias);
            if (frac < 1e-5 || frac > 1 - 1e-5) continue;
            ASSERT_EQ(got, expect) << "t " << t << " bias " << bias;
            // the kernel's function agrees with the host's
            ASSERT_EQ(shared::fv_lod_level_at(&f.lod, float(t)), got) << "t " << t;
        }
    }
}

TEST(LodLevelTest, PyramidEndsWithOneBrick) {
    const Pyramid p = makePyramid({65536, 65536, 65536}, 32);
    EXPECT_EQ(p.levels, 12);  // 65535 / 32 = 2^11 bricks at level 0, halved 11 times
    const Dims64 last = p.bricks(p.levels - 1);
    EXPECT_EQ(last, (Dims64{1, 1, 1}));
    const Dims64 before = p.bricks(p.levels - 2);
    EXPECT_EQ(before, (Dims64{2, 2, 2}));
    // non-cubic, not a power of two
    const Pyramid q = makePyramid({1000, 400, 130}, 16);
    EXPECT_EQ(q.bricks(0), (Dims64{63, 25, 9}));
    EXPECT_EQ(q.levels, 7);
    EXPECT_EQ(q.bricks(q.levels - 1), (Dims64{1, 1, 1}));
    // a thin axis ends the pyramid where it would drop below two voxels
    const Pyramid thin = makePyramid({1000, 70, 3}, 16);
    EXPECT_EQ(thin.levels, 2);
    EXPECT_EQ(thin.dims(1), (Dims64{500, 35, 2}));
}

TEST(LodLevelTest, BiasMakesCoarserBricks) {
    auto device = openclDevice();
    Scene s = smallScene(64, 257);
    LodFrameStats fine, coarse;
    renderWith(*device, s, 64 << 20, &fine);
    s.render.lod_bias = 2;
    renderWith(*device, s, 64 << 20, &coarse);
    EXPECT_LT(coarse.bricks_used * 4, fine.bricks_used) << fine.bricks_used << " vs " << coarse.bricks_used;
}

// --- the two devices ---

TEST(LodRenderTest, TwinAndOpenClAgree) {
    const Scene scene = smallScene(48, 129);
    auto twin = makeLodDevice("reference", "");
    auto cl = openclDevice();
    LodFrameStats st_twin, st_cl;
    const Image a = renderWith(*twin, scene, 64 << 20, &st_twin);
    const Image b = renderWith(*cl, scene, 64 << 20, &st_cl);
    EXPECT_GT(coverage(a), 0.2);
    EXPECT_EQ(st_twin.bricks_used, st_cl.bricks_used);
    // the kernels' native exp/rsqrt against the host's: 1e-2 at most, most pixels far closer
    const test::ImageDiff d = test::compareImages(a, b, 2e-3);
    EXPECT_GE(d.fraction_within, 0.99) << test::writeFailureImages("lod_twin", a, b);
    EXPECT_LT(d.max_abs, 2e-2);
}

TEST(LodRenderTest, BricksOfBothDevicesAreIdentical) {
    Scene s = smallScene(16, 300);
    auto twin = makeLodDevice("reference", "");
    auto cl = openclDevice();
    LodOptions o;
    o.cache_bytes = 16 << 20;
    LodRenderer rt(*twin, s, o), rc(*cl, s, o);
    for (const BrickKey key : {BrickKey{0, 0, 0, 0}, BrickKey{0, 9, 3, 18}, BrickKey{2, 2, 4, 1}, BrickKey{4, 0, 0, 0}}) {
        for (bool f64 : {false, true}) {
            LodBrickJob j = rt.jobFor(key, 1);
            j.f64 = f64;
            const FractalParams64 p64 = fractalParams64(s.fractal);
            const LodProduced a = twin->produce(makeFractalParams(s.fractal, s.lattice), p64, {j});
            const LodProduced b = cl->produce(makeFractalParams(s.fractal, s.lattice), p64, {j});
            std::vector<std::uint8_t> sa(twin->slotBytes()), sb(cl->slotBytes());
            twin->readSlot(1, sa.data());
            cl->readSlot(1, sb.data());
            // float: the same fma-free expressions on both sides; double: the same IEEE operations
            const std::size_t voxels = sa.size() / 9;
            std::size_t value_diff = 0;
            for (std::size_t v = 0; v < voxels; ++v) {
                float x, y;
                std::memcpy(&x, sa.data() + 4 * v, 4);
                std::memcpy(&y, sb.data() + 4 * v, 4);
                if (x != y) ++value_diff;
            }
            // log() differs between the device's libm and the host's in the last bits
            EXPECT_LE(value_diff, voxels / 100) << "brick L" << key.level << " f64 " << f64;
            EXPECT_EQ(a.cell_minmax.size(), b.cell_minmax.size());
        }
    }
}

// --- ray-guided production: the image does not depend on the budget or the order ---

TEST(LodRenderTest, ImageIsTheSameForEveryBudgetTileAndOrder) {
    auto device = openclDevice();
    const Scene s = smallScene(64, 257);
    LodFrameStats all;
    const Image reference = renderWith(*device, s, 256 << 20, &all);
    ASSERT_GT(coverage(reference), 0.2);
    ASSERT_GT(all.bricks_used, 50u);
    // every brick resident at once, half of them (tiles of 16), and the smallest budget that
    // renders tiles of 8 (halved until refused)
    for (const auto& [slots, tile] : {std::pair<std::uint64_t, int>{all.bricks_used, 32}, {all.bricks_used / 2, 16}}) {
        LodFrameStats st;
        const Image img = renderWith(*device, s, slots * slotBytes(s), &st, nullptr, tile);
        EXPECT_TRUE(sameBytes(img, reference)) << slots << " slots, tiles of " << tile;
    }
    // budgets shrunk until refused, for tiles of 8 and 5 and probing depths (so other orders of
    // arrival): the same bytes at every budget that renders, down to about one tile's bricks (the
    // least budget that renders depends on the order of arrival, so each combination finds its own)
    for (const auto& [tile, probe] : {std::pair<int, int>{8, 4}, {8, 1}, {8, 64}, {5, 3}}) {
        std::uint64_t slots = all.bricks_used, smallest = slots;
        while (slots >= 2) {
            slots = slots * 3 / 4;
            try {
                LodFrameStats st;
                const Image img = renderWith(*device, s, slots * slotBytes(s), &st, nullptr, tile, probe);
                EXPECT_TRUE(sameBytes(img, reference)) << slots << " slots, tile " << tile << " probe " << probe;
                EXPECT_GT(st.evictions, 0u) << slots << " slots";
                smallest = slots;
            } catch (const InputError& e) {
                EXPECT_NE(std::string(e.what()).find("--cache-mb"), std::string::npos) << e.what();
                EXPECT_NE(std::string(e.what()).find("needs at least"), std::string::npos) << e.what();
                break;
            }
        }
        EXPECT_LT(smallest, all.bricks_used / 4) << "tile " << tile << " probe " << probe
                                                 << ": the minimum is one tile's bricks, not the frame's";
    }
}

TEST(LodRenderTest, ResumedRaysGiveTheBitsOfUninterruptedOnes) {
    // made on demand, the rays stop at each miss and go on from there in a later pass; with every
    // brick resident (the same frame again) each ray is cast once from the eye: the same bytes
    auto device = openclDevice();
    const Scene s = smallScene(64, 257);
    for (const bool whole_frame : {true, false}) {
        LodOptions o;
        o.cache_bytes = 256 << 20;
        o.whole_frame_first = whole_frame;
        LodRenderer r(*device, s, o);
        LodFrameStats made, resident;
        const Image a = r.render(s.camera, &made);
        const Image b = r.render(s.camera, &resident);
        EXPECT_GT(made.passes, whole_frame ? 2u : 2u * 4u) << "rays stopped and went on";
        EXPECT_EQ(resident.produced, 0u);
        EXPECT_EQ(resident.passes, whole_frame ? 1u : 4u) << "one pass a tile (4 tiles of 32)";
        EXPECT_EQ(made.samples, resident.samples);
        EXPECT_TRUE(sameBytes(a, b)) << (whole_frame ? "whole frame" : "tiles");
    }
}

TEST(LodRenderTest, TheHostCacheServesEvictedBricksWithTheSameImage) {
    auto device = openclDevice();
    const Scene s = smallScene(64, 257);
    LodFrameStats all;
    const Image reference = renderWith(*device, s, 256 << 20, &all);
    // a pool of a third of the frame's bricks: tiles evict bricks that later tiles and frames need
    const std::uint64_t pool = all.bricks_used / 3 * slotBytes(s);
    LodOptions o;
    o.cache_bytes = pool;
    o.tile = 8;
    o.host_bytes = pool + kScratchBytes + (64 << 20);  // room for the page table and every brick on the host
    LodRenderer cached(*device, s, o);
    LodFrameStats first, second;
    EXPECT_TRUE(sameBytes(cached.render(s.camera, &first), reference));
    EXPECT_TRUE(sameBytes(cached.render(s.camera, &second), reference));
    EXPECT_GT(first.evictions, 0u);
    EXPECT_GT(second.from_host, second.bricks_used / 2) << "the second frame copies back what the first evicted";
    EXPECT_LT(second.produced, first.produced / 4);
    EXPECT_LE(cached.hostCache().bytes(), cached.hostCache().capacity());
    // with room on the host for a few bricks only, the same frames make most of them again
    o.host_bytes = pool + kScratchBytes + (1 << 20);
    LodRenderer uncached(*device, s, o);
    LodFrameStats again;
    (void)uncached.render(s.camera);
    EXPECT_TRUE(sameBytes(uncached.render(s.camera, &again), reference));
    EXPECT_LT(again.from_host * 4, second.from_host);
    EXPECT_GT(again.produced, second.produced);
}

TEST(LodRenderTest, SkippingEmptyCellsDoesNotChangeTheImage) {
    auto device = openclDevice();
    Scene s = smallScene(64, 257);
    LodFrameStats with, without;
    const Image a = renderWith(*device, s, 64 << 20, &with);
    s.render.skip_empty = false;
    const Image b = renderWith(*device, s, 64 << 20, &without);
    EXPECT_TRUE(sameBytes(a, b));
    EXPECT_GT(with.skipped, with.samples / 4);
    EXPECT_EQ(without.skipped, 0u);
}

TEST(LodRenderTest, BudgetBelowOneBrickIsRefused) {
    auto device = openclDevice();
    const Scene s = smallScene(32, 129);
    try {
        renderWith(*device, s, 3 * slotBytes(s));
        FAIL() << "three slots cannot hold a tile's bricks";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("raise --cache-mb to at least"), std::string::npos) << e.what();
    }
}

// --- zoom: a zoomed view is the full-resolution view cropped ---

TEST(LodRenderTest, ZoomedRenderEqualsTheCroppedFullRender) {
    auto device = openclDevice();
    Scene full = smallScene(192, 513);
    Scene zoomed = full;
    zoomed.render.width = zoomed.render.height = 48;
    // a quarter of the field of view, a quarter of the pixels: the same rays and footprints
    zoomed.camera.fov_deg = 360 / std::numbers::pi * std::atan(std::tan(full.camera.fov_deg * std::numbers::pi / 360) / 4);
    const Image a = renderWith(*device, full, 512 << 20);
    const Image b = renderWith(*device, zoomed, 512 << 20);
    Image crop;
    crop.width = crop.height = 48;
    crop.rgba.resize(4 * 48 * 48);
    crop.depth.assign(48 * 48, INFINITY);
    for (int y = 0; y < 48; ++y)
        for (int x = 0; x < 48; ++x)
            for (int c = 0; c < 4; ++c) crop.rgba[4 * (x + 48 * y) + c] = a.rgba[4 * ((72 + x) + 192 * (72 + y)) + c];
    EXPECT_GT(coverage(b), 0.5);
    // the rays differ by float rounding of their directions only
    const test::ImageDiff d = test::compareImages(crop, b, 1e-2);
    EXPECT_GE(d.fraction_within, 0.98) << test::writeFailureImages("lod_zoom_crop", crop, b);
    EXPECT_LT(d.mean_abs, 2e-3);
}

TEST(LodRenderTest, LevelZeroMatchesTheFlatRenderer) {
    // where every sample takes level 0, the image is the flat lattice's within the differences
    // of the sample grid (anchored at the eye vs at the shell) and of the voxel positions' rounding
    Scene s = smallScene(96, 97);
    s.render.lod = false;
    auto backend = test::openclBackend();
    const RenderResult flat = renderScene(s, *backend, false);
    s.render.lod = true;
    auto device = openclDevice();
    const Image lod = renderWith(*device, s, 64 << 20);
    // measured: 94 % of pixels within 0.05, mean 0.005 (halving render.step moves the flat image
    // by about half as much)
    const test::ImageDiff d = test::compareImages(flat.image, lod, 0.05);
    EXPECT_GE(d.fraction_within, 0.90) << test::writeFailureImages("lod_flat", flat.image, lod);
    EXPECT_LT(d.mean_abs, 0.01);
}

// --- the store ---

TEST(LodStoreTest, ColdAndWarmStoreGiveTheSameImage) {
    auto device = openclDevice();
    const Scene s = smallScene(48, 257);
    TempDir dir;
    const Image none = renderWith(*device, s, 64 << 20);
    LodFrameStats cold, warm;
    Image a, b;
    {
        BrickStore store(dir.path, LodRenderer::storeKey(s, true));
        a = renderWith(*device, s, 64 << 20, &cold, &store);
        EXPECT_EQ(store.stats().writes, cold.produced);
    }
    {
        BrickStore store(dir.path, LodRenderer::storeKey(s, true));
        b = renderWith(*device, s, 64 << 20, &warm, &store);
        EXPECT_EQ(store.stats().rejected, 0u);
    }
    EXPECT_GT(cold.produced, 20u);
    EXPECT_EQ(cold.from_store, 0u);
    EXPECT_EQ(warm.produced, 0u);
    EXPECT_EQ(warm.from_store, cold.produced);
    EXPECT_TRUE(sameBytes(none, a));
    EXPECT_TRUE(sameBytes(a, b));

    // damaged bricks: a flipped payload byte, a truncated file, a brick of another scene
    std::vector<fs::path> files;
    for (const auto& e : fs::recursive_directory_iterator(dir.path))
        if (e.is_regular_file() && e.path().extension() == ".fvb") files.push_back(e.path());
    ASSERT_GE(files.size(), 3u);
    {
        std::fstream f(files[0], std::ios::in | std::ios::out | std::ios::binary);
        f.seekp(1000);
        char c = 0;
        f.read(&c, 1);
        c ^= 0x40;
        f.seekp(1000);
        f.write(&c, 1);
    }
    fs::resize_file(files[1], fs::file_size(files[1]) / 2);
    Scene other = s;
    other.fractal.c[0] += 0.01;
    {
        // a brick of another fractal under this one's name
        TempDir other_dir;
        BrickStore other_store(other_dir.path, LodRenderer::storeKey(other, true));
        renderWith(*device, other, 64 << 20, nullptr, &other_store);
        fs::path foreign;
        for (const auto& e : fs::recursive_directory_iterator(other_store.directory()))
            if (e.path().filename() == files[2].filename()) foreign = e.path();
        ASSERT_FALSE(foreign.empty());
        fs::copy_file(foreign, files[2], fs::copy_options::overwrite_existing);
    }
    BrickStore store(dir.path, LodRenderer::storeKey(s, true));
    std::vector<std::string> warnings;
    store.setWarningSink([&](const std::string& w) { warnings.push_back(w); });
    LodFrameStats healed;
    const Image c = renderWith(*device, s, 64 << 20, &healed, &store);
    EXPECT_TRUE(sameBytes(a, c));
    EXPECT_EQ(store.stats().rejected, 3u);
    EXPECT_EQ(warnings.size(), 3u);
    EXPECT_EQ(healed.produced, 3u);
    EXPECT_EQ(healed.from_store, cold.produced - 3);
}

TEST(LodStoreTest, StoreKeyNamesWhatBricksDependOn) {
    Scene s = smallScene();
    const std::string k = LodRenderer::storeKey(s, true);
    Scene camera_moved = s;
    camera_moved.camera.eye[0] += 1;
    camera_moved.render.width = 17;
    camera_moved.transfer.points.front().rgba[3] = 0.5;
    EXPECT_EQ(LodRenderer::storeKey(camera_moved, true), k) << "the view does not change a brick";
    for (int change = 0; change < 5; ++change) {
        Scene t = s;
        if (change == 0) t.fractal.c[1] += 1e-9;
        if (change == 1) t.lattice.dims[2] += 1;
        if (change == 2) t.lattice.brick_size = 32;
        if (change == 3) t.fractal.precision = FractalPrecision::Double;
        if (change == 4) t.fractal.max_iterations += 1;
        EXPECT_NE(LodRenderer::storeKey(t, true), k) << "change " << change;
    }
    // auto makes float bricks on a device without doubles: another key
    EXPECT_NE(LodRenderer::storeKey(s, false), k);
    Scene f = s;
    f.fractal.precision = FractalPrecision::Float;
    EXPECT_EQ(LodRenderer::storeKey(f, false), LodRenderer::storeKey(f, true));
}

// --- bricks proved empty without making them ---

TEST(LodEmptyBrickTest, ProvedEmptyBricksHoldOnlyInvisibleValues) {
    Scene s = smallScene(16, 1025);
    s.transfer.points = {{0.0, {0.2, 0.5, 1.0, 0.0}}, {0.84, {0.3, 0.7, 1.0, 0.0}}, {0.9, {1.0, 0.7, 0.3, 0.6}},
                         {1.0, {1.0, 1.0, 1.0, 1.0}}};
    const double visible = lowestVisibleValue(cellEmptinessTest(bakeTransferFunction(s.transfer), makeRenderParams(s)));
    EXPECT_NEAR(visible, 0.84, 0.002);
    const FractalParams64 p64 = fractalParams64(s.fractal);
    const EmptyBrickTest test(s.fractal, p64, visible);
    ASSERT_TRUE(test.enabled());
    auto twin = makeLodDevice("reference", "");
    LodOptions o;
    o.cache_bytes = 16 << 20;
    LodRenderer r(*twin, s, o);
    int proved = 0, unproved = 0;
    // every brick of level 2 (8^3 of them at B = 16) and a band of level 0
    std::vector<BrickKey> keys;
    for (std::int64_t z = 0; z < 8; ++z)
        for (std::int64_t y = 0; y < 8; ++y)
            for (std::int64_t x = 0; x < 8; ++x) keys.push_back({2, x, y, z});
    for (std::int64_t x = 0; x < 64; ++x) keys.push_back({0, x, 30, 33});
    for (const BrickKey& key : keys) {
        LodBrickJob job = r.jobFor(key, 0);
        std::array<double, 3> lo, hi;
        for (int a = 0; a < 3; ++a) {
            lo[a] = job.reals[a] + job.bounds[a] * job.reals[3 + a];
            hi[a] = job.reals[a] + job.bounds[3 + a] * job.reals[3 + a];
        }
        const bool empty = test.provesEmpty(lo, hi);
        (empty ? proved : unproved)++;
        if (!empty) continue;
        // made anyway, in float as the kernels would: no voxel reaches a visible value
        twin->produce(makeFractalParams(s.fractal, s.lattice), p64, {job});
        std::vector<std::uint8_t> bytes(twin->slotBytes());
        twin->readSlot(0, bytes.data());
        float vmax = 0;
        for (std::size_t v = 0; v < bytes.size() / 9; ++v) {
            float x;
            std::memcpy(&x, bytes.data() + 4 * v, 4);
            vmax = std::max(vmax, x);
        }
        ASSERT_LT(vmax, visible) << "brick L" << key.level << " " << key.x << " " << key.y << " " << key.z;
    }
    EXPECT_GT(proved, 100);   // most of the box is far from the set
    EXPECT_GT(unproved, 20);  // the set's own bricks are not
    // blocks: a block proved empty at once holds only bricks proved empty one by one (the interval
    // over a block contains each brick's), and blocks around the set are not proved
    const Pyramid p = makePyramid({1025, 1025, 1025}, 16);
    const FractalLodSource source(s, p, true, visible);
    int blocks_proved = 0, blocks_not = 0;
    for (std::int64_t bz = 0; bz < 8; bz += 2)
        for (std::int64_t by = 0; by < 8; by += 2)
            for (std::int64_t bx = 0; bx < 8; bx += 2) {
                const bool block = source.provedEmptyBlock(2, {bx, by, bz}, {bx + 1, by + 1, bz + 1});
                (block ? blocks_proved : blocks_not)++;
                if (!block) continue;
                for (std::int64_t z = bz; z < bz + 2; ++z)
                    for (std::int64_t y = by; y < by + 2; ++y)
                        for (std::int64_t x = bx; x < bx + 2; ++x)
                            ASSERT_TRUE(source.provedEmpty({2, x, y, z})) << x << " " << y << " " << z;
            }
    EXPECT_GT(blocks_proved, 0);
    EXPECT_GT(blocks_not, 0);
}

// --- deep zoom: double where float cannot place the voxels ---

TEST(LodDeepZoomTest, FloatBricksCollapseAndDoubleBricksAgreeWithTheOracle) {
    Scene s = smallScene(16, 1 << 30);  // level-0 spacing 3 / 2^30, 2.8e-9
    s.lattice.brick_size = 16;
    s.fractal.max_iterations = 200;  // escape counts that vary on the scale of the brick
    auto device = openclDevice();
    LodOptions o;
    o.cache_bytes = 8 << 20;
    LodRenderer r(*device, s, o);
    // a brick on the boundary of the 200-iteration set (bisected along the default camera's
    // central ray in double): its escape counts run from 43 to 200 within the brick
    const double p[3] = {0.22397574963751243, -0.54749627689169733, 0.79635822093337749};
    const double h = 3.0 / double((1 << 30) - 1);
    BrickKey key{0, 0, 0, 0};
    key.x = std::int64_t((p[0] + 1.5) / h) / 16;
    key.y = std::int64_t((p[1] + 1.5) / h) / 16;
    key.z = std::int64_t((p[2] + 1.5) / h) / 16;
    LodBrickJob auto_job = r.jobFor(key, 0);
    EXPECT_TRUE(auto_job.f64) << "auto takes double at this spacing";
    EXPECT_FALSE(r.jobFor(BrickKey{20, 0, 0, 0}, 0).f64) << "and float at a coarse level";

    const FractalParams64 p64 = fractalParams64(s.fractal);
    const int e = 17, max_it = s.fractal.max_iterations;
    struct Result {
        double plateau = 0, agree = 0;
    };
    auto check = [&](bool f64) {
        LodBrickJob j = auto_job;
        j.f64 = f64;
        device->produce(makeFractalParams(s.fractal, s.lattice), p64, {j});
        std::vector<std::uint8_t> bytes(device->slotBytes());
        device->readSlot(0, bytes.data());
        std::size_t escaped = 0, equal_neighbour = 0, agree = 0, total = 0;
        for (int z = 0; z < e; ++z)
            for (int y = 0; y < e; ++y)
                for (int x = 0; x < e; ++x) {
                    float v;
                    std::memcpy(&v, bytes.data() + 4 * (x + e * (y + e * z)), 4);
                    const oracle::Quat q{j.reals[0] + (x + 1) * j.reals[3], j.reals[1] + (y + 1) * j.reals[4],
                                         j.reals[2] + (z + 1) * j.reals[5], 0};
                    const oracle::Orbit orb =
                        oracle::orbit(true, q, {s.fractal.c[0], s.fractal.c[1], s.fractal.c[2], s.fractal.c[3]},
                                      max_it, s.fractal.bailout, 0, 1e-3, 0.0);
                    const int count = v >= 1.0f ? max_it : int(std::ceil(double(v) * (max_it + 1))) - 1;
                    ++total;
                    if (count == (orb.escaped ? orb.iterations : max_it)) ++agree;
                    if (x > 0 && v < 1.0f) {
                        ++escaped;
                        float w;
                        std::memcpy(&w, bytes.data() + 4 * (x - 1 + e * (y + e * z)), 4);
                        if (w == v) ++equal_neighbour;
                    }
                }
        Result res;
        res.plateau = escaped ? double(equal_neighbour) / double(escaped) : 0;
        res.agree = double(agree) / double(total);
        return res;
    };
    const Result f32 = check(false), f64 = check(true);
    // float: neighbouring voxels 2.8e-9 apart land on the same float coordinate (ulp 6e-8): blocks
    EXPECT_GT(f32.plateau, 0.5) << "float plateau " << f32.plateau;
    EXPECT_LT(f64.plateau, 0.02) << "double plateau " << f64.plateau;
    EXPECT_GE(f64.agree, 0.995) << "double agrees with the oracle on " << f64.agree;
    EXPECT_LT(f32.agree, f64.agree);
}

TEST(LodDeepZoomTest, DeepFramesNeedDouble) {
    // frames 1e2 and 1e6 times closer to the boundary than the default camera, on a 2^30 lattice:
    // at 1e2 float and double agree, at 1e6 float places the voxels on a few float coordinates
    // and draws blocks (docs/images/deep_zoom_float.png against deep_zoom_double.png), which double does not
    Scene s = smallScene(32, 1 << 30);
    s.fractal.max_iterations = 200;
    const Vec3 p{0.22397574963751243, -0.54749627689169733, 0.79635822093337749};
    const Scene start = s;
    auto device = openclDevice();
    for (const double zoom : {1e2, 1e6}) {
        for (int a = 0; a < 3; ++a) {
            s.camera.eye[a] = p[a] + (start.camera.eye[a] - p[a]) / zoom;
            s.camera.target[a] = p[a] + (start.camera.target[a] - p[a]) / zoom;
        }
        s.fractal.precision = FractalPrecision::Auto;
        LodFrameStats st;
        const Image dbl = renderWith(*device, s, 64 << 20, &st);
        EXPECT_GT(coverage(dbl), 0.3);
        s.fractal.precision = FractalPrecision::Float;
        LodFrameStats st_float;
        const Image flt = renderWith(*device, s, 64 << 20, &st_float);
        EXPECT_EQ(st_float.double_bricks, 0u);
        const test::ImageDiff d = test::compareImages(dbl, flt, 0.02);
        if (zoom < 1e3) {
            // near the eye the levels are fine enough to take double; further out float
            EXPECT_LT(st.double_bricks, st.produced) << "auto keeps float where it suffices";
            EXPECT_GE(d.fraction_within, 0.99);
        } else {
            EXPECT_EQ(st.double_bricks, st.produced) << "auto takes double at this depth";
            EXPECT_GT(d.mean_abs, 0.02);
            EXPECT_LT(d.fraction_within, 0.5) << test::writeFailureImages("lod_deep_float", dbl, flt);
        }
    }
}

}  // namespace
}  // namespace fracvol::lod
