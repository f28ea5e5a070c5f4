// The parallel renderer (host/distrib/cluster_render.h) end to end: images bit-identical to the
// single-node render whatever the nodes, network, schedule, tile and cache; the cache-too-small
// refusal; the trace replay against the render it replays; the tile frustum against the bricks
// the ray casters actually touch; dynamic against static scheduling; the traffic accounting; and
// bad configurations.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <functional>
#include <map>
#include <numeric>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "host/common/error.h"
#include "host/distrib/cluster_render.h"
#include "host/distrib/owner.h"
#include "host/distrib/scheduler.h"
#include "host/reference/reference_backend.h"
#include "host/render/brick_pool.h"
#include "host/render/frame_params.h"
#include "host/render/macro_grid.h"
#include "host/render/tile_bricks.h"
#include "host/render/tiles.h"
#include "tests/test_support.h"
#include "topology/generators.h"

namespace fracvol {
namespace {

using distrib::ClusterConfig;
using distrib::ClusterReport;
using distrib::MessageKind;
using distrib::Schedule;
using topology::Kind;

// The scene every OpenCL case renders: the default scene (default transfer function, camera and
// view) on a 64^3 lattice in bricks of 8 (512 bricks), 96x80 pixels. The fractal fills the middle
// of the frame, with background around it.
constexpr int kLattice = 64;
constexpr int kBrick = 8;
Scene clusterScene() {
    Scene s = test::smallDefaultScene(kLattice, 96);
    s.render.height = 80;
    s.lattice.brick_size = kBrick;
    return s;
}

struct Frame {
    FvFractalParams fractal;
    FvRenderParams params;
    std::vector<FvLutEntry> lut;
    std::vector<float4> palette;
};
Frame frameOf(const Scene& s) {
    return {makeFractalParams(s.fractal, s.lattice), makeRenderParams(s), bakeTransferFunction(s.transfer),
            periodPalette(s.transfer)};
}

std::string describe(const ClusterConfig& c) {
    std::ostringstream os;
    os << "nodes " << c.nodes << " topology " << topology::kindName(c.topology) << " schedule "
       << distrib::scheduleName(c.schedule) << " tile " << c.tile << " cache_bytes " << c.cache_bytes;
    return os.str();
}

// Bit-identity of colour and depth, as bytes (so -0 vs 0 and NaN payloads count too).
bool sameBits(const Image& a, const Image& b) {
    return a.width == b.width && a.height == b.height && a.rgba.size() == b.rgba.size() &&
           a.depth.size() == b.depth.size() && !a.rgba.empty() &&
           std::memcmp(a.rgba.data(), b.rgba.data(), a.rgba.size() * sizeof(float)) == 0 &&
           std::memcmp(a.depth.data(), b.depth.data(), a.depth.size() * sizeof(float)) == 0;
}
std::string firstDifference(const Image& a, const Image& b) {
    if (a.width != b.width || a.height != b.height || a.rgba.size() != b.rgba.size() ||
        a.depth.size() != b.depth.size())
        return "sizes differ: " + std::to_string(a.width) + "x" + std::to_string(a.height) + " vs " +
               std::to_string(b.width) + "x" + std::to_string(b.height);
    std::size_t differing = 0, first = a.depth.size();
    for (std::size_t i = 0; i < a.depth.size(); ++i) {
        const bool d = std::memcmp(&a.rgba[4 * i], &b.rgba[4 * i], 4 * sizeof(float)) != 0 ||
                       std::memcmp(&a.depth[i], &b.depth[i], sizeof(float)) != 0;
        if (d && differing++ == 0) first = i;
    }
    if (differing == 0) return "no difference";
    std::ostringstream os;
    const std::size_t i = first;
    os << differing << " pixels differ; first at (" << i % a.width << ", " << i / a.width << "): rgba "
       << a.rgba[4 * i] << " " << a.rgba[4 * i + 1] << " " << a.rgba[4 * i + 2] << " " << a.rgba[4 * i + 3] << " depth "
       << a.depth[i] << " vs " << b.rgba[4 * i] << " " << b.rgba[4 * i + 1] << " " << b.rgba[4 * i + 2] << " "
       << b.rgba[4 * i + 3] << " depth " << b.depth[i];
    return os.str();
}

ClusterReport renderWith(RenderBackend& backend, const ClusterConfig& c, const Frame& f, Image& out) {
    return distrib::renderOnNodes(backend, c, FractalBrickSource(f.fractal), f.params, f.lut, f.palette, out);
}

std::unique_ptr<RenderBackend> clusterBackend() {
    auto b = test::openclBackend();
    b->configureBricks(kBrick);
    return b;
}

// 1. Truth: each pixel is rendered once from the same bricks whichever node renders it, and the
// bricks produced by id are bit-identical to the flat lattice's (tests/brick_source_test.cpp), so
// every configuration gives the very bits of today's single-node render (generateFractal, then
// RenderBackend::render on pool 0). First the N=1 default render against that flat render, then:
//   - N=1 with every tile size (8, 64, 6, 13) and every topology that exists for one node;
//   - for N in {2, 5, 16, 63}, every topology kind that exists for N, once each; these runs
//     take, in turn (index i over all N > 1 runs), schedule i % 3 (static, interleaved,
//     dynamic) and tile (i / 2) % 4 of {8, 64, 6, 13}, with the default cache for even i and
//     the smallest cache a tile allows (max_tile_bricks x brick_bytes of the N=1 run with that
//     tile) for odd i; (schedule, tile, cache) repeats with period 24 in i and there are more
//     than 24 runs, so every combination of the three meets N > 1 at least once (checked).
// The smallest caches must evict somewhere (else they would not test the LRU path).
TEST(ClusterRender, EveryConfigurationRendersTheSingleNodeImageBitForBit) {
    const Scene s = clusterScene();
    const Frame f = frameOf(s);

    Image flat;
    {
        auto b = clusterBackend();
        b->generateFractal(f.fractal);
        b->render(f.params, f.lut, f.palette, flat, {});
    }
    double alpha = 0;
    std::size_t background = 0;
    for (std::size_t i = 3; i < flat.rgba.size(); i += 4) {
        alpha += flat.rgba[i];
        if (flat.rgba[i] == 0) ++background;
    }
    ASSERT_GT(alpha, 0.05 * flat.width * flat.height) << "the fractal must show";
    ASSERT_GT(background, 0u) << "the fractal must fill only part of the image";

    auto backend = clusterBackend();
    Image single;
    const ClusterReport base = renderWith(*backend, ClusterConfig{}, f, single);
    ASSERT_TRUE(sameBits(single, flat)) << "N=1 default vs flat render(): " << firstDifference(single, flat);

    const std::array<int, 4> tile_sizes{8, 64, 6, 13};
    std::map<int, std::uint64_t> min_cache;
    for (int t : tile_sizes) {
        ClusterConfig c;
        c.tile = t;
        Image img;
        const ClusterReport r = renderWith(*backend, c, f, img);
        min_cache[t] = std::uint64_t(r.max_tile_bricks) * r.brick_bytes;
        EXPECT_TRUE(sameBits(img, flat)) << describe(c) << ": " << firstDifference(img, flat);
    }
    for (Kind k : topology::allKinds()) {
        if (!topology::exists(k, 1) || k == Kind::kAmp) continue;
        ClusterConfig c;
        c.topology = k;
        Image img;
        renderWith(*backend, c, f, img);
        EXPECT_TRUE(sameBits(img, flat)) << describe(c) << ": " << firstDifference(img, flat);
    }

    const std::array<Schedule, 3> schedules{Schedule::kStatic, Schedule::kInterleaved, Schedule::kDynamic};
    std::uint64_t small_cache_evictions = 0;
    int runs = 0, i = 0;
    std::set<std::string> combos;
    for (int N : {2, 5, 16, 63}) {
        for (Kind k : topology::allKinds()) {
            if (!topology::exists(k, N)) continue;
            ClusterConfig c;
            c.nodes = N;
            c.topology = k;
            c.schedule = schedules[i % 3];
            c.tile = tile_sizes[(i / 2) % 4];
            c.cache_bytes = i % 2 ? min_cache[c.tile] : 0;
            combos.insert(std::to_string(i % 3) + "/" + std::to_string(c.tile) + "/" + std::to_string(i % 2));
            ++i;
            Image img;
            ClusterReport r;
            ASSERT_NO_THROW(r = renderWith(*backend, c, f, img)) << describe(c);
            ++runs;
            EXPECT_TRUE(sameBits(img, flat)) << describe(c) << ": " << firstDifference(img, flat);
            if (c.cache_bytes) {
                EXPECT_EQ(std::uint64_t(r.slots), std::uint64_t(r.max_tile_bricks)) << describe(c);
                for (const auto& n : r.nodes) small_cache_evictions += n.evictions;
            }
        }
    }
    EXPECT_EQ(combos.size(), 24u) << "schedule x tile x cache combinations with N > 1";
    EXPECT_GT(small_cache_evictions, 0u) << "the smallest caches never evicted: the LRU path went untested";
    std::printf("bit-identity: %d multi-node runs, %llu evictions with the smallest caches, %d bricks\n", runs,
                static_cast<unsigned long long>(small_cache_evictions), base.bricks);
}

// 1b. Truth: as 1, for the isosurface march with skipping (its own occupancy: cells that cannot
// hold the iso value) on 4 AMP nodes and on one node with the smallest cache, where a brick that
// tileBricks leaves out is not resident by accident: the same bits as the flat render, no
// missing-brick error.
TEST(ClusterRender, IsosurfaceWithSkippingRendersTheSingleNodeImage) {
    Scene s = clusterScene();
    s.render.mode = RenderMode::Isosurface;
    s.render.iso_value = 0.9;
    const Frame f = frameOf(s);
    ASSERT_EQ(f.params.skip_empty, 1);
    Image flat;
    {
        auto b = clusterBackend();
        b->generateFractal(f.fractal);
        b->render(f.params, f.lut, f.palette, flat, {});
    }
    auto backend = clusterBackend();
    ClusterConfig one;
    one.tile = 16;
    Image img;
    const ClusterReport rec = renderWith(*backend, one, f, img);
    EXPECT_TRUE(sameBits(img, flat)) << describe(one) << ": " << firstDifference(img, flat);
    std::vector<ClusterConfig> configs(2);
    configs[0].nodes = 4;
    configs[0].tile = 16;
    configs[1].tile = 16;
    configs[1].cache_bytes = std::uint64_t(rec.max_tile_bricks) * rec.brick_bytes;
    for (const ClusterConfig& c : configs) {
        try {
            renderWith(*backend, c, f, img);
            EXPECT_TRUE(sameBits(img, flat)) << describe(c) << ": " << firstDifference(img, flat);
        } catch (const std::exception& e) {
            ADD_FAILURE() << describe(c) << ": " << e.what();
        }
    }
}

// 2. Truth: the smallest cache that holds one tile's bricks is max_tile_bricks x brick_bytes; a byte
// less holds one brick fewer, and renderOnNodes (and simulateOnNodes) refuse it before any tile
// with an InputError naming --cache-mb and the budget that would do ("%.2f MiB" of that size).
TEST(ClusterRender, OneByteBelowTheSmallestCacheIsRefusedNamingTheBudget) {
    const Frame f = frameOf(clusterScene());
    auto backend = clusterBackend();
    ClusterConfig c;
    c.tile = 16;
    Image img;
    const ClusterReport first = renderWith(*backend, c, f, img);
    const std::uint64_t need = std::uint64_t(first.max_tile_bricks) * first.brick_bytes;
    ASSERT_GT(first.max_tile_bricks, 1);
    char budget[32];
    std::snprintf(budget, sizeof budget, "%.2f MiB", need / double(1 << 20));

    c.nodes = 4;
    c.topology = Kind::kRing;
    c.cache_bytes = need;
    EXPECT_NO_THROW(renderWith(*backend, c, f, img)) << describe(c);
    c.cache_bytes = need - 1;
    for (int which = 0; which < 2; ++which) {
        try {
            if (which == 0)
                renderWith(*backend, c, f, img);
            else
                distrib::simulateOnNodes(c, first.trace);
            ADD_FAILURE() << (which ? "simulateOnNodes" : "renderOnNodes") << " accepted " << describe(c)
                          << " (needs " << need << " bytes)";
        } catch (const InputError& e) {
            const std::string m = e.what();
            EXPECT_NE(m.find("--cache-mb"), std::string::npos) << m;
            EXPECT_NE(m.find(budget), std::string::npos) << "expected the budget " << budget << " in: " << m;
        }
    }
}

void expectSameRun(const ClusterReport& sim, const ClusterReport& ren, const std::string& what) {
    EXPECT_EQ(sim.messages, ren.messages) << what;
    EXPECT_EQ(sim.bytes, ren.bytes) << what;
    EXPECT_EQ(sim.hop_bytes, ren.hop_bytes) << what;
    EXPECT_EQ(sim.makespan_s, ren.makespan_s) << what;
    EXPECT_EQ(sim.efficiency, ren.efficiency) << what;
    EXPECT_EQ(sim.imbalance, ren.imbalance) << what;
    EXPECT_EQ(sim.comm_share, ren.comm_share) << what;
    EXPECT_EQ(sim.iterations, ren.iterations) << what;
    EXPECT_EQ(sim.slots, ren.slots) << what;
    EXPECT_EQ(sim.max_tile_bricks, ren.max_tile_bricks) << what;
    EXPECT_EQ(sim.bricks_needed, ren.bricks_needed) << what;
    for (std::size_t k = 0; k < distrib::kMessageKindCount; ++k) {
        EXPECT_EQ(sim.kinds[k].messages, ren.kinds[k].messages) << what << " kind " << k;
        EXPECT_EQ(sim.kinds[k].bytes, ren.kinds[k].bytes) << what << " kind " << k;
    }
    ASSERT_EQ(sim.nodes.size(), ren.nodes.size()) << what;
    for (std::size_t n = 0; n < sim.nodes.size(); ++n) {
        const auto &a = sim.nodes[n], &b = ren.nodes[n];
        const std::string w = what + " node " + std::to_string(n);
        EXPECT_EQ(a.tiles, b.tiles) << w;
        EXPECT_EQ(a.hits, b.hits) << w;
        EXPECT_EQ(a.misses, b.misses) << w;
        EXPECT_EQ(a.evictions, b.evictions) << w;
        EXPECT_EQ(a.produced, b.produced) << w;
        EXPECT_EQ(a.served, b.served) << w;
        EXPECT_EQ(a.bricks_requested, b.bricks_requested) << w;
        EXPECT_EQ(a.work.samples, b.work.samples) << w;
        EXPECT_EQ(a.render_s, b.render_s) << w;
        EXPECT_EQ(a.produce_s, b.produce_s) << w;
        EXPECT_EQ(a.wait_s, b.wait_s) << w;
        EXPECT_EQ(a.finish_s, b.finish_s) << w;
        EXPECT_EQ(a.traffic.bytes_sent, b.traffic.bytes_sent) << w;
        EXPECT_EQ(a.traffic.hop_bytes, b.traffic.hop_bytes) << w;
    }
}

// A configuration of `nodes` nodes wired as `kind`, handing tiles out by `schedule`, each with a
// cache of `cache_bytes` (0: the default).
ClusterConfig nodesConfig(int nodes, Kind kind, Schedule schedule, std::uint64_t cache_bytes = 0) {
    ClusterConfig c;
    c.nodes = nodes;
    c.topology = kind;
    c.schedule = schedule;
    c.cache_bytes = cache_bytes;
    return c;
}

// 3. Truth: a trace holds every figure the simulation reads (per tile counts and bricks, per brick
// iterations) and none depends on the nodes, so simulateOnNodes(config, trace of an N=1 render)
// counts and times exactly what renderOnNodes(config) does: equal integers and equal doubles
// (the same operations in the same order).
TEST(ClusterRender, ReplayOfTheSingleNodeTraceMatchesTheRender) {
    const Frame f = frameOf(clusterScene());
    auto backend = clusterBackend();
    ClusterConfig one;
    one.tile = 16;
    Image img;
    const ClusterReport rec = renderWith(*backend, one, f, img);
    const std::vector<ClusterConfig> configs{
        nodesConfig(8, Kind::kAmp, Schedule::kDynamic), nodesConfig(16, Kind::kMesh, Schedule::kStatic),
        // small: it evicts
        nodesConfig(7, Kind::kRing, Schedule::kInterleaved, std::uint64_t(rec.max_tile_bricks + 3) * rec.brick_bytes)};
    for (ClusterConfig c : configs) {
        c.tile = one.tile;
        const ClusterReport ren = renderWith(*backend, c, f, img);
        const ClusterReport sim = distrib::simulateOnNodes(c, rec.trace);
        expectSameRun(sim, ren, describe(c));
        if (c.cache_bytes) {
            std::uint64_t ev = 0;
            for (const auto& n : ren.nodes) ev += n.evictions;
            EXPECT_GT(ev, 0u) << describe(c) << ": the small cache must evict";
        }
    }
}

// 4. Truth: tileBricks is conservative: every brick a ray of the tile reads (TileCounts.touched,
// rendered with every brick resident) is among the tile's bricks, for perspective views from
// outside and from inside the volume, orthographic views, every march (front-to-back packets,
// back-to-front, MIP, isosurface), skipping on and off, jitter on and off. The twin renders
// each frame once in tiles of 8; a 16-pixel tile's touched set is the union of its four 8-tiles'
// (a ray's samples do not depend on the tiling), so both sizes are checked from one render.
struct FrustumCase {
    std::string name;
    std::function<void(Scene&)> edit;
};

TEST(ClusterRender, TileFrustumNeverMissesATouchedBrick) {
    const std::vector<FrustumCase> cameras{
        {"perspective_outside", [](Scene&) {}},
        {"perspective_inside",
         [](Scene& s) {
             s.camera.eye = {0.35, -1.2, 0.9};  // inside the box [-1.5, 1.5]^3
             s.camera.target = {0, 0, 0};
             s.camera.fov_deg = 80;
         }},
        {"orthographic", [](Scene& s) { s.camera.projection = Projection::Orthographic; }},
    };
    const std::vector<FrustumCase> marches{
        {"packets_skip", [](Scene&) {}},
        {"packets_noskip_jitter",
         [](Scene& s) {
             s.render.skip_empty = false;
             s.render.jitter = true;
         }},
        {"backtofront_skip_jitter",
         [](Scene& s) {
             s.render.order = CompositeOrder::BackToFront;
             s.render.jitter = true;
         }},
        {"backtofront_noskip", [](Scene& s) {
             s.render.order = CompositeOrder::BackToFront;
             s.render.skip_empty = false;
         }},
        {"mip_jitter",
         [](Scene& s) {
             s.render.mode = RenderMode::Mip;
             s.render.jitter = true;
         }},
        {"isosurface_skip", [](Scene& s) {
             s.render.mode = RenderMode::Isosurface;
             s.render.iso_value = 0.9;
         }},
        {"isosurface_noskip_jitter", [](Scene& s) {
             s.render.mode = RenderMode::Isosurface;
             s.render.iso_value = 0.9;
             s.render.skip_empty = false;
             s.render.jitter = true;
         }},
    };
    Scene base = test::smallDefaultScene(48, 64);
    base.render.height = 48;
    base.lattice.brick_size = kBrick;
    ReferenceBackend ref;
    ref.configureBricks(kBrick);
    ref.generateFractal(makeFractalParams(base.fractal, base.lattice));
    const BrickLayout layout = brickLayout(base.lattice.dims, kBrick);
    std::vector<int> page_table, slot_brick;
    residentAll(layout, layout.count(), page_table, slot_brick);

    for (const auto& cam : cameras)
        for (const auto& march : marches) {
            Scene s = base;
            cam.edit(s);
            march.edit(s);
            const std::string name = cam.name + "/" + march.name;
            const FvRenderParams p = makeRenderParams(s);
            const auto lut = bakeTransferFunction(s.transfer);
            const auto pal = periodPalette(s.transfer);
            const FrameSkipping none;
            const FrameSkipping& skipping =
                p.skip_empty ? ref.latticeMacroGrid(p.macro_shift).skipping.get(ref.latticeMacroGrid(p.macro_shift), lut, p)
                             : none;
            const auto may = bricksThatMaySample(layout, skipping, p);
            const std::vector<std::uint8_t> all(std::size_t(layout.count()), 1);
            ref.beginFrame(p, lut, pal, skipping);
            const auto tiles8 = cutIntoTiles(p.width, p.height, 8);
            std::vector<std::vector<int>> touched8;
            std::uint64_t any_touched = 0;
            for (const Tile& t : tiles8) {
                touched8.push_back(ref.renderTile(t, 0, page_table).touched);
                any_touched += touched8.back().size();
            }
            Image img;
            ref.finishFrame(img);
            EXPECT_GT(any_touched, 0u) << name << ": no ray touched a brick";
            for (int size : {8, 16}) {
                double ratio_sum = 0, named = 0, touched_total = 0;
                int ratio_tiles = 0, missed = 0, frustum_missed = 0, may_missed = 0;
                for (const Tile& t : cutIntoTiles(p.width, p.height, size)) {
                    std::vector<std::uint8_t> in(std::size_t(layout.count()), 0);
                    for (std::size_t k = 0; k < tiles8.size(); ++k) {
                        const Tile& u = tiles8[k];
                        if (u.x >= t.x && u.x < t.x + t.width && u.y >= t.y && u.y < t.y + t.height)
                            for (int b : touched8[k]) in[b] = 1;
                    }
                    const std::vector<int> set = tileBricks(p, layout, t, may);
                    std::vector<std::uint8_t> named_set(std::size_t(layout.count()), 0);
                    for (int b : set) named_set[b] = 1;
                    // the frustum alone (every brick may sample), to tell its misses from may_sample's
                    std::vector<std::uint8_t> in_frustum(std::size_t(layout.count()), 0);
                    for (int b : tileBricks(p, layout, t, all)) in_frustum[b] = 1;
                    int touched = 0;
                    for (int b = 0; b < layout.count(); ++b) {
                        if (!in[b]) continue;
                        ++touched;
                        if (!in_frustum[b]) ++frustum_missed;
                        if (!may[b]) ++may_missed;
                        if (!named_set[b] && missed++ < 3)
                            ADD_FAILURE() << name << " tile " << size << " at (" << t.x << ", " << t.y << ") "
                                          << t.width << "x" << t.height << ": brick " << b << " ("
                                          << b % layout.bricks[0] << ", " << b / layout.bricks[0] % layout.bricks[1]
                                          << ", " << b / (layout.bricks[0] * layout.bricks[1])
                                          << ") touched but not in tileBricks (" << set.size()
                                          << " named); in the frustum " << int(in_frustum[b]) << ", may_sample "
                                          << int(may[b]);
                    }
                    named += set.size();
                    touched_total += touched;
                    if (touched > 0) {
                        ratio_sum += double(set.size()) / touched;
                        ++ratio_tiles;
                    }
                }
                EXPECT_EQ(missed, 0) << name << " tile " << size << ": " << frustum_missed
                                     << " (tile, touched brick) pairs outside the frustum, " << may_missed
                                     << " touched bricks bricksThatMaySample calls empty";
                std::printf("frustum %-42s tile %2d: mean |tileBricks|/|touched| %.2f over %d tiles (totals %.0f / %.0f)\n",
                            name.c_str(), size, ratio_tiles ? ratio_sum / ratio_tiles : 0.0, ratio_tiles, named,
                            touched_total);
            }
        }
}

// 5. Truth (the paper's argument for demand-driven scheduling): the default scene's work is
// concentrated where the fractal is, so static blocks of tiles leave some of 16 AMP nodes with
// far more work than others, while dynamic hands the next tile to whichever node is free: its
// imbalance (max / mean work) is lower. One recorded trace, two simulations.
TEST(ClusterRender, DynamicSchedulingBalancesBetterThanStaticOnTheDefaultScene) {
    Scene s = defaultScene();
    s.render.width = 384;
    s.render.height = 384;
    const Frame f = frameOf(s);
    auto backend = test::openclBackend();
    backend->configureBricks(s.lattice.brick_size);
    Image img;
    const ClusterReport rec = renderWith(*backend, ClusterConfig{}, f, img);
    ClusterConfig c;
    c.nodes = 16;
    c.topology = Kind::kAmp;
    c.schedule = Schedule::kStatic;
    const ClusterReport st = distrib::simulateOnNodes(c, rec.trace);
    c.schedule = Schedule::kDynamic;
    const ClusterReport dy = distrib::simulateOnNodes(c, rec.trace);
    std::printf("default scene 384x384, 16 AMP nodes: static efficiency %.3f imbalance %.3f makespan %.4f s; "
                "dynamic efficiency %.3f imbalance %.3f makespan %.4f s\n",
                st.efficiency, st.imbalance, st.makespan_s, dy.efficiency, dy.imbalance, dy.makespan_s);
    for (const ClusterReport* r : {&st, &dy}) {
        std::uint64_t misses = 0;
        double wait = 0, work = 0;
        for (const auto& n : r->nodes) {
            misses += n.misses;
            wait += n.wait_s;
            work += n.render_s + n.produce_s;
        }
        std::printf("  %s: comm share %.3f, brick misses %llu, brick bytes %llu, work %.4f s, wait %.4f s\n",
                    r == &st ? "static" : "dynamic", r->comm_share, static_cast<unsigned long long>(misses),
                    static_cast<unsigned long long>(r->kinds[std::size_t(MessageKind::kBrickReply)].bytes), work, wait);
    }
    EXPECT_LT(dy.imbalance, st.imbalance) << "static " << st.imbalance << " dynamic " << dy.imbalance;
}

// 6. Truth, from the code (cluster_render.cpp): a message from a node to itself is neither sent
// nor counted; every counted message adds its bytes once to its kind, to its sender's bytes_sent
// and to report.bytes, and hops x bytes to hop_bytes, where each of its hops adds its bytes to one
// link. A brick request and its reply are sent for each miss of a brick another node owns (a miss
// of its own block is produced from central storage, no message), the owner counting it as served.
// Tile requests and assignments are one per tile plus a final one per node, results one per tile,
// minus node 0's (it runs the scheduler and gathers the image). With a cache holding every brick
// nothing is evicted, so an owner never misses its own block and produces nothing after the
// start: replies == the misses, produced == the bricks.
TEST(ClusterRender, TrafficAccountingAddsUp) {
    const Frame f = frameOf(clusterScene());
    auto backend = clusterBackend();
    ClusterConfig one;
    one.tile = 16;
    Image img;
    const ClusterReport rec = renderWith(*backend, one, f, img);
    const std::vector<ClusterConfig> configs{
        nodesConfig(6, Kind::kMesh, Schedule::kStatic), nodesConfig(5, Kind::kAmp, Schedule::kDynamic),
        nodesConfig(7, Kind::kRing, Schedule::kStatic, std::uint64_t(rec.max_tile_bricks + 2) * rec.brick_bytes)};
    for (ClusterConfig c : configs) {
        c.tile = one.tile;
        const ClusterReport r = renderWith(*backend, c, f, img);
        const std::string w = describe(c);
        const int N = c.nodes;
        std::uint64_t kind_bytes = 0, kind_messages = 0, kind_hop = 0;
        for (const auto& k : r.kinds) {
            kind_bytes += k.bytes;
            kind_messages += k.messages;
            kind_hop += k.hop_bytes;
        }
        EXPECT_EQ(kind_bytes, r.bytes) << w;
        EXPECT_EQ(kind_messages, r.messages) << w;
        EXPECT_EQ(kind_hop, r.hop_bytes) << w;
        std::uint64_t sent = 0, sent_messages = 0, received = 0, node_hop = 0, misses = 0, served = 0, produced = 0,
                      owned = 0, evictions = 0;
        int tiles = 0;
        std::uint64_t rays_not_0 = 0;
        for (const auto& n : r.nodes) {
            sent += n.traffic.bytes_sent;
            sent_messages += n.traffic.messages_sent;
            received += n.traffic.bytes_received;
            node_hop += n.traffic.hop_bytes;
            misses += n.misses;
            served += n.served;
            produced += n.produced;
            owned += n.bricks_owned;
            evictions += n.evictions;
            tiles += n.tiles;
            if (n.id != 0) rays_not_0 += n.work.rays;
            EXPECT_EQ(n.hits + n.misses, n.bricks_requested) << w << " node " << n.id;
        }
        EXPECT_EQ(sent, r.bytes) << w;
        EXPECT_EQ(received, r.bytes) << w;
        EXPECT_EQ(sent_messages, r.messages) << w;
        EXPECT_EQ(node_hop, r.hop_bytes) << w;
        std::uint64_t link_bytes = 0;
        for (const auto& l : r.links) link_bytes += l.bytes;
        EXPECT_EQ(link_bytes, r.hop_bytes) << w;
        EXPECT_EQ(tiles, r.tiles) << w;
        EXPECT_EQ(owned, std::uint64_t(r.bricks)) << w;

        const auto& req = r.kinds[std::size_t(MessageKind::kBrickRequest)];
        const auto& rep = r.kinds[std::size_t(MessageKind::kBrickReply)];
        const auto& treq = r.kinds[std::size_t(MessageKind::kTileRequest)];
        const auto& tass = r.kinds[std::size_t(MessageKind::kTileAssignment)];
        const auto& tres = r.kinds[std::size_t(MessageKind::kTileResult)];
        EXPECT_EQ(rep.messages, served) << w;
        EXPECT_EQ(req.messages, rep.messages) << w;
        EXPECT_EQ(req.bytes, req.messages * distrib::kMessageHeaderBytes) << w;
        EXPECT_EQ(rep.bytes, rep.messages * (distrib::kMessageHeaderBytes + r.brick_bytes)) << w;
        EXPECT_LE(rep.messages, misses) << w;
        const std::uint64_t own_misses = misses - rep.messages;
        // the node's own block: produced again for each own miss; the owners' productions for
        // others come on top
        EXPECT_GE(produced, owned + own_misses) << w;
        if (c.cache_bytes == 0) {
            EXPECT_EQ(evictions, 0u) << w;
            EXPECT_EQ(rep.messages, misses) << w << ": with every brick cached, every miss is someone else's brick";
            EXPECT_EQ(produced, std::uint64_t(r.bricks)) << w;
            if (c.schedule == Schedule::kStatic) {
                // from first principles: a static node's tiles are fixed (assignedTiles); without
                // evictions it misses each distinct brick of them once, and fetches those it does
                // not own
                distrib::TileScheduler plan(c.schedule, (r.trace.width + c.tile - 1) / c.tile,
                                            (r.trace.height + c.tile - 1) / c.tile, N);
                std::uint64_t expected = 0;
                for (int n = 0; n < N; ++n) {
                    std::vector<std::uint8_t> seen(std::size_t(r.bricks), 0);
                    std::uint64_t node_misses = 0;
                    for (int t : plan.assignedTiles(n))
                        for (int b : rec.trace.tile_bricks[std::size_t(t)])
                            if (!seen[b] && distrib::ownerOf(b, r.bricks, N) != n) {  // its own: resident
                                seen[b] = 1;
                                ++node_misses;
                            }
                    EXPECT_EQ(r.nodes[n].misses, node_misses) << w << " node " << n;
                    expected += node_misses;
                }
                EXPECT_EQ(rep.messages, expected) << w;
            }
        } else {
            EXPECT_GT(evictions, 0u) << w << ": the small cache must evict";
        }
        const std::uint64_t per_node_extra = std::uint64_t(N);  // each node's last request gets -1
        const std::uint64_t node0 = std::uint64_t(r.nodes[0].tiles) + 1;
        EXPECT_EQ(treq.messages, std::uint64_t(r.tiles) + per_node_extra - node0) << w;
        EXPECT_EQ(tass.messages, treq.messages) << w;
        EXPECT_EQ(treq.bytes, treq.messages * distrib::kMessageHeaderBytes) << w;
        EXPECT_EQ(tres.messages, std::uint64_t(r.tiles - r.nodes[0].tiles)) << w;
        EXPECT_EQ(tres.bytes, tres.messages * distrib::kMessageHeaderBytes + rays_not_0 * 20) << w;
    }
}

// 7. Truth: configurations that cannot run are refused before any work with an InputError that
// names the option to change: --nodes 0, --topology hypercube with --nodes 12 (not a power of
// two), --tile 0, --cache-mb smaller than one brick.
// Truth: at start every brick is produced exactly once. With the static schedule each node makes
// its own block and delivers nothing; with the dynamic one a node that has finished its block
// makes bricks of others and delivers each to its owner (one brick-delivery message of a brick's
// bytes each), which balances the start at least as well, and the image is the same either way.
TEST(ClusterRender, DynamicStartProducesEachBrickOnceAndDeliversToItsOwner) {
    const Frame f = frameOf(clusterScene());
    auto backend = clusterBackend();
    ClusterConfig one;
    one.tile = 16;
    Image single;
    const ClusterReport rec = renderWith(*backend, one, f, single);
    double imbalance[2] = {0, 0};
    for (const Schedule schedule : {Schedule::kStatic, Schedule::kDynamic}) {
        ClusterConfig c = nodesConfig(8, Kind::kAmp, schedule);
        c.tile = one.tile;
        const ClusterReport r = distrib::simulateOnNodes(c, rec.trace);
        std::uint64_t made = 0;
        for (const auto& n : r.nodes) made += n.start_produced;
        EXPECT_EQ(made, std::uint64_t(r.bricks)) << distrib::scheduleName(schedule);
        const auto& delivery = r.kinds[std::size_t(distrib::MessageKind::kBrickDelivery)];
        if (schedule == Schedule::kStatic) {
            EXPECT_EQ(delivery.messages, 0u);
        } else {
            EXPECT_GT(delivery.messages, 0u) << "8 nodes of unequal blocks: someone steals";
            EXPECT_LE(delivery.messages, std::uint64_t(r.bricks));
            EXPECT_EQ(delivery.bytes, delivery.messages * (distrib::kMessageHeaderBytes + r.brick_bytes));
        }
        imbalance[schedule == Schedule::kDynamic] = r.start_imbalance;
        Image img;
        renderWith(*backend, c, f, img);
        EXPECT_EQ(0, std::memcmp(img.rgba.data(), single.rgba.data(), single.rgba.size() * sizeof(float)))
            << distrib::scheduleName(schedule);
    }
    EXPECT_LE(imbalance[1], imbalance[0]) << "dynamic start " << imbalance[1] << ", static " << imbalance[0];
}

TEST(ClusterRender, BadConfigurationsNameTheOption) {
    const Frame f = frameOf(clusterScene());
    ReferenceBackend ref;
    ref.configureBricks(kBrick);
    const BrickLayout layout = brickLayout({kLattice, kLattice, kLattice}, kBrick);
    struct Bad {
        std::string option;
        ClusterConfig config;
    };
    std::vector<Bad> bad(4);
    bad[0] = {"--nodes", {}};
    bad[0].config.nodes = 0;
    bad[1] = {"--topology", {}};
    bad[1].config.nodes = 12;
    bad[1].config.topology = Kind::kHypercube;
    bad[2] = {"--tile", {}};
    bad[2].config.tile = 0;
    bad[3] = {"--cache-mb", {}};
    bad[3].config.cache_bytes = distrib::brickBytes(layout) - 1;
    for (const Bad& b : bad) {
        for (int which = 0; which < 2; ++which) {
            try {
                Image img;
                if (which == 0)
                    distrib::checkClusterConfig(b.config, layout, ref.memory());
                else
                    distrib::renderOnNodes(ref, b.config, FractalBrickSource(f.fractal), f.params, f.lut, f.palette, img);
                ADD_FAILURE() << (which ? "renderOnNodes" : "checkClusterConfig") << " accepted " << describe(b.config);
            } catch (const InputError& e) {
                EXPECT_NE(std::string(e.what()).find(b.option), std::string::npos)
                    << describe(b.config) << ": expected " << b.option << " in: " << e.what();
            }
        }
    }
}

}  // namespace
}  // namespace fracvol
