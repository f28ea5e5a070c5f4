// Empty-space skipping: the macro grid's bounds are true, a jump never passes
// a sample of another cell, and skipping on or off gives the same image.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <utility>

#include "host/common/error.h"
#include "host/image/image_io.h"
#include "host/render/brick_pool.h"
#include "host/render/frame_params.h"
#include "host/render/macro_grid.h"
#include "host/render/opencl_backend.h"
#include "host/scene/scene_json.h"
#include "kernels/shared/macro_grid.h"
#include "kernels/shared/raycast.h"
#include "kernels/shared/raycast_lanes.h"
#include "tests/test_support.h"

namespace fracvol {
namespace {

// A smooth field in [-2.5, 2.5] with a little noise: large regions on either
// side of any level, as a scanner volume or a fractal field has.
HostLattice smoothLattice(std::array<int, 3> dims, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> noise(-0.05f, 0.05f);
    return test::syntheticLattice(dims, [&](int x, int y, int z) {
        return std::sin(0.31f * float(x)) + std::cos(0.23f * float(y)) + 0.5f * std::sin(0.37f * float(z)) + noise(rng);
    });
}

HostLattice randomLattice(std::array<int, 3> dims, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-1, 2);
    return test::syntheticLattice(dims, [&](int, int, int) { return u(rng); });
}

// Brute force: min and max over voxels [c*m, c*m + m] per axis of cell
// (cx, cy, cz), clipped to the lattice (the truth for every level).
std::pair<float, float> voxelRange(const HostLattice& l, int m, int cx, int cy, int cz) {
    const auto& d = l.dims;
    float lo = INFINITY, hi = -INFINITY;
    for (int z = cz * m; z <= std::min(cz * m + m, d[2] - 1); ++z)
        for (int y = cy * m; y <= std::min(cy * m + m, d[1] - 1); ++y)
            for (int x = cx * m; x <= std::min(cx * m + m, d[0] - 1); ++x) {
                const float v = l.values[x + std::size_t(d[0]) * (y + std::size_t(d[1]) * z)];
                lo = std::min(lo, v);
                hi = std::max(hi, v);
            }
    return {lo, hi};
}

// The run tests' fixture: sparse spheres in 37^3, 23^2 jittered rays.
constexpr int kRunTestN = 37;
Scene runTestScene() {
    Scene s = test::sparseSpheresScene(kRunTestN, 23);
    s.render.jitter = true;
    return s;
}

// Truth: min/max of cell c are the min/max over voxels [c*M, c*M + M] (clipped
// to the lattice), exhaustively; every voxel lies in some cell's range.
TEST(MacroGridTest, MinMaxAreExactBoundsOfTheCellsVoxels) {
    for (auto dims : {std::array<int, 3>{9, 13, 7}, {17, 17, 17}, {5, 6, 33}, {2, 2, 2}})
        for (int shift = 1; shift <= 3; ++shift) {
            const auto l = randomLattice(dims, 7u + shift);
            const auto g = buildMacroGrid(l.values, dims, shift);
            const int m = 1 << shift;
            for (int cz = 0; cz < g.cells[2]; ++cz)
                for (int cy = 0; cy < g.cells[1]; ++cy)
                    for (int cx = 0; cx < g.cells[0]; ++cx) {
                        const std::size_t i = cx + std::size_t(g.cells[0]) * (cy + std::size_t(g.cells[1]) * cz);
                        const auto [lo, hi] = voxelRange(l, m, cx, cy, cz);
                        ASSERT_EQ(g.minmax[2 * i], lo) << "cell " << cx << "," << cy << "," << cz << " shift " << shift;
                        ASSERT_EQ(g.minmax[2 * i + 1], hi) << "cell " << cx << "," << cy << "," << cz << " shift " << shift;
                    }
            // the cells cover the lattice: the last one reaches voxel n-1
            for (int a = 0; a < 3; ++a) EXPECT_GE(g.cells[a] * m, dims[a] - 1) << "axis " << a;
        }
}

// Truth: a trilinear sample anywhere (faces, edges, cell borders included)
// lies within [min, max] of the macro cell fv_macro_cell names for it.
TEST(MacroGridTest, EverySampleLiesWithinItsCellsBounds) {
    const std::array<int, 3> dims{19, 11, 14};
    auto l = randomLattice(dims, 11);
    l.gradients.assign(l.values.size(), float4{});
    for (int shift = 1; shift <= 3; ++shift) {
        const auto g = buildMacroGrid(l.values, dims, shift);
        const HostBrickPool pool = buildBrickPool(l, 8);
        shared::FvVolumeView v = brickedView(pool);
        v.macro_shift = shift;
        v.cells_x = g.cells[0];
        v.cells_y = g.cells[1];
        std::mt19937 rng(5);
        std::uniform_real_distribution<float> ux(-0.5f, 18.5f), uy(-0.5f, 10.5f), uz(-0.5f, 13.5f);
        std::uniform_int_distribution<int> snap(0, 3);
        for (int i = 0; i < 20000; ++i) {
            float4 p{ux(rng), uy(rng), uz(rng), 0};
            // land exactly on cell borders a quarter of the time
            if (snap(rng) == 0) p.x = float(int(p.x) & ~((1 << shift) - 1));
            const auto c = shared::fv_macro_cell(&v, p);
            const float s = shared::fv_sample_value(&v, p);
            ASSERT_GE(s, g.minmax[2 * c.index] - 1e-6f) << p.x << " " << p.y << " " << p.z << " shift " << shift;
            ASSERT_LE(s, g.minmax[2 * c.index + 1] + 1e-6f) << p.x << " " << p.y << " " << p.z << " shift " << shift;
        }
    }
}

// Truth: fv_macro_run's k_end is such that every sample from k to k_end, in
// either direction, is in the cell of sample k (checked sample by sample), and
// it usually reaches beyond k (the skip is worth something).
TEST(MacroGridTest, RunsNeverLeaveTheirCell) {
    const int n = kRunTestN;
    const HostLattice l = test::sparseSpheresLattice(n);
    Scene s = runTestScene();
    // shifts 4 and 5 are the coarse levels of 4 and 8 voxel cells
    for (int shift = 1; shift <= 5; ++shift) {
        s.render.macro_cell = 1 << shift;
        const FvRenderParams P = makeRenderParams(s);
        const auto cells = macroCells(l.dims, shift);
        shared::FvVolumeView v{};  // fv_macro_cell reads only dims and the macro fields
        v.dims_x = v.dims_y = v.dims_z = n;
        v.macro_shift = shift;
        v.cells_x = cells[0];
        v.cells_y = cells[1];
        long long runs = 0, longer = 0;
        for (int py = 0; py < P.height; ++py)
            for (int px = 0; px < P.width; ++px) {
                const shared::FvRay r = shared::fv_camera_ray(&P, px, py);
                if (!(r.t_in <= r.t_out)) continue;
                const int k0 = shared::fv_first_sample(&r), k1 = shared::fv_last_sample(&r);
                auto cell = [&](int k) {
                    // the position the march samples at, which fv_macro_run verifies
                    return shared::fv_macro_cell(&v, shared::fv_ray_at(&r, shared::fv_sample_t_in(&r, P.step, k, k0, k1)))
                        .index;
                };
                for (int k = k0; k <= k1; ++k)
                    for (int dir : {1, -1}) {
                        const auto c = shared::fv_macro_cell(
                            &v, shared::fv_ray_at(&r, shared::fv_sample_t_in(&r, P.step, k, k0, k1)));
                        const int e = shared::fv_macro_run(&v, &r, P.step, k, k0, k1, dir, c, shift, cells[0], cells[1]);
                        ASSERT_TRUE(dir > 0 ? (e >= k && e <= k1) : (e <= k && e >= k0)) << "k " << k << " end " << e;
                        for (int j = std::min(k, e); j <= std::max(k, e); ++j)
                            ASSERT_EQ(cell(j), c.index) << "pixel " << px << "," << py << " k " << k << " dir " << dir
                                                        << " end " << e << " sample " << j << " shift " << shift;
                        ++runs;
                        longer += e != k;
                    }
            }
        EXPECT_GT(double(longer), 0.5 * runs) << "shift " << shift;
    }
}

// Truth: every run the packets skip (fv_classify_next_run_lanes, here with the
// twin's one lane per packet) holds only samples whose positions, as the march
// computes them, lie in empty fine cells, checked sample by sample; and some
// runs through cubes of empty cells reach past the first cell.
TEST(MacroGridTest, PacketRunsSkipOnlySamplesInEmptyCells) {
    const int n = kRunTestN;
    const HostLattice l = test::sparseSpheresLattice(n);
    Scene s = runTestScene();
    for (int shift = 1; shift <= 3; ++shift) {
        s.render.macro_cell = 1 << shift;
        const FvRenderParams P = makeRenderParams(s);
        const MacroGrid g = buildMacroGrid(l.values, l.dims, shift);
        const auto occ = macroOccupancy(g, bakeTransferFunction(s.transfer), P);
        shared::FvVolumeView base{};
        base.dims_x = base.dims_y = base.dims_z = n;
        const shared::FvVolumeView v = skippingView(base, g, occ.data(), nullptr);
        auto cell = [&](const shared::FvRayLanes& r, int k) {
            const float t = shared::fv_sample_t_lanes(&r, k, P.step);
            const auto c = shared::fv_voxel_cell_lanes(&v, r.ox + r.dx * t, r.oy + r.dy * t, r.oz + r.dz * t);
            return (c.x >> shift) + g.cells[0] * ((c.y >> shift) + g.cells[1] * (c.z >> shift));
        };
        long long empty_runs = 0, past_one_cell = 0;
        for (int py = 0; py < P.height; ++py)
            for (int px = 0; px < P.width; ++px) {
                const shared::FvRayLanes r = shared::fv_camera_ray_lanes(&P, px, py, 1);
                if (!r.hit) continue;
                shared::FvSkipLanes sk{};
                sk.skip_to = -(1 << 30);
                sk.skip_from = sk.skip_to + 1;
                sk.horizon = r.k0 - 1;
                shared::FvPixelLanes out{};
                while (sk.horizon < r.k1) {
                    const int j = sk.horizon + 1;
                    shared::fv_classify_next_run_lanes(&v, &r, P.step, 1, &sk, &out);
                    ASSERT_GE(sk.horizon, j) << "pixel " << px << "," << py;
                    ASSERT_LE(sk.horizon, r.k1);
                    if (sk.skip_to != sk.horizon || sk.skip_to < j) continue;  // a non-empty run
                    ++empty_runs;
                    for (int k = j; k <= sk.horizon; ++k)
                        ASSERT_EQ(occ[cell(r, k)], 0) << "pixel " << px << "," << py << " run " << j << ".."
                                                      << sk.horizon << " sample " << k << " shift " << shift;
                    past_one_cell += cell(r, j) != cell(r, sk.horizon);
                }
            }
        EXPECT_GT(empty_runs, 1000) << "shift " << shift;
        // a run confined to one cell never passes its border; a cube's run may
        EXPECT_GT(double(past_one_cell), 0.05 * empty_runs) << "shift " << shift;
    }
}

// Truth: emptiness follows the transfer function alone: the same grid is
// empty where opacity is zero over the cell's range and not empty as soon as
// any value in the range gets opacity.
TEST(MacroGridTest, TransferFunctionChangeFlipsEmptiness) {
    const std::array<int, 3> dims{16, 16, 16};
    // values 0.2..0.3 in the corner block x, y, z < 8, 0 elsewhere
    const auto l = test::syntheticLattice(dims, [](int x, int y, int z) {
        return x < 8 && y < 8 && z < 8 ? 0.2f + 0.1f * float(x) / 7.0f : 0.0f;
    });
    const auto g = buildMacroGrid(l.values, dims, 2);  // 4 cells per axis
    Scene s = test::syntheticScene(dims, 0.1);
    s.transfer.points = {{0.0, {0, 0, 0, 0}}, {0.5, {1, 1, 1, 0}}, {0.6, {1, 1, 1, 0.5}}, {1.0, {1, 1, 1, 0.5}}};
    const auto p = makeRenderParams(s);
    auto occ_a = macroOccupancy(g, bakeTransferFunction(s.transfer), p);
    // 64 fine cells, 1 coarse cell, then 64 distance bytes (SkipDistanceTest)
    ASSERT_EQ(occ_a.size(), 64u + 1u + 64u);
    for (std::size_t i = 0; i < 65; ++i) EXPECT_EQ(occ_a[i], 0) << "opacity is zero below 0.5: everything empty";
    s.transfer.points = {{0.0, {0, 0, 0, 0}}, {0.1, {1, 1, 1, 0}}, {0.25, {1, 1, 1, 0.5}}, {1.0, {1, 1, 1, 0}}};
    auto occ_b = macroOccupancy(g, bakeTransferFunction(s.transfer), p);
    for (int cz = 0; cz < 4; ++cz)
        for (int cy = 0; cy < 4; ++cy)
            for (int cx = 0; cx < 4; ++cx) {
                // cells 0 and 1 read voxels 0..8 and so touch the block; voxel 8 is 0 but cell 2 starts at 8
                const bool touches = cx < 2 && cy < 2 && cz < 2;
                EXPECT_EQ(occ_b[cx + 4 * (cy + 4 * cz)], touches ? 1 : 0) << cx << "," << cy << "," << cz;
            }
    // the coarse level (one cell of 4^3 fine cells here) is the OR of its fine cells
    EXPECT_EQ(occ_a[64], 0);
    EXPECT_EQ(occ_b[64], 1);
    // a NaN makes its cell non-empty whatever the transfer function
    auto nan_lattice = l;
    nan_lattice.values[15 + 16 * (15 + 16 * 15)] = NAN;
    const auto gn = buildMacroGrid(nan_lattice.values, dims, 2);
    EXPECT_EQ(macroOccupancy(gn, bakeTransferFunction(s.transfer), p)[63], 1);
}

// Truth: the sub-cell level holds the exact min/max of cells of
// 1 << fv_sub_shift voxels (the same function as every level), and each fine
// cell's mask has bit sx + n (sy + n sz) set exactly when that sub-cell is
// non-empty under the transfer function (brute force over the lattice's
// voxels); a transfer-function change flips the bits.
TEST(MacroGridTest, SubCellMasksFollowTheSubCellsVoxels) {
    for (auto dims : {std::array<int, 3>{21, 13, 10}, {17, 17, 17}, {40, 9, 6}})
        for (int shift = 1; shift <= 4; ++shift) {
            const auto l = smoothLattice(dims, 3u + shift);
            const auto g = buildMacroGrid(l.values, dims, shift);
            const int bits = shared::fv_sub_bits(shift), sub = shared::fv_sub_shift(shift);
            if (bits == 0) {
                EXPECT_TRUE(g.sub_minmax.empty()) << "cells of 2 voxels have no sub-cells";
                continue;
            }
            EXPECT_EQ(g.sub_minmax, buildMacroGrid(l.values, dims, sub).minmax) << "shift " << shift;
            long long set = 0, clear = 0;
            for (double threshold : {0.0, 1.5}) {
                Scene s = test::syntheticScene(dims, 0.1);
                s.transfer.domain = {-3, 3};
                // opacity only above the threshold
                s.transfer.points = {{-3.0, {1, 1, 1, 0}}, {threshold, {1, 1, 1, 0}}, {3.0, {1, 1, 1, 1}}};
                const auto lut = bakeTransferFunction(s.transfer);
                const auto p = makeRenderParams(s);
                const LutRangeTable table(lut, p);
                const auto masks = subCellMasks(g, lut, p);
                ASSERT_EQ(masks.size(), FV_SUB_MASK_WORDS * g.size());
                const int n = 1 << bits, m = 1 << sub;
                for (int z = 0; z < g.sub_cells[2]; ++z)
                    for (int y = 0; y < g.sub_cells[1]; ++y)
                        for (int x = 0; x < g.sub_cells[0]; ++x) {
                            const auto [lo, hi] = voxelRange(l, m, x, y, z);
                            const std::size_t fine =
                                (x >> bits) + std::size_t(g.cells[0]) * ((y >> bits) + std::size_t(g.cells[1]) * (z >> bits));
                            const int bit = (x % n) + n * ((y % n) + n * (z % n));
                            const bool on = (masks[FV_SUB_MASK_WORDS * fine + bit / 32] >> (bit % 32)) & 1u;
                            ASSERT_EQ(on, !table.empty(lo, hi))
                                << "sub-cell " << x << "," << y << "," << z << " shift " << shift << " threshold " << threshold;
                            (on ? set : clear)++;
                        }
            }
            // both kinds of bit occur, so the comparison above decides something
            EXPECT_GT(set, 0) << "shift " << shift;
            EXPECT_GT(clear, 0) << "shift " << shift;
        }
}

// Truth: a distance byte is the Chebyshev distance (in fine cells, capped) to
// the nearest cell of the other class, plus 128 for a non-empty cell, checked
// against brute force on random grids from all empty to all full; so the
// cube of cells within distance - 1 is all of the cell's class.
TEST(SkipDistanceTest, DistancesAreTheChebyshevDistanceToTheOtherClass) {
    std::mt19937 rng(17);
    for (auto n : {std::array<int, 3>{7, 5, 9}, {12, 12, 12}, {1, 1, 1}, {30, 3, 2}})
        for (double density : {0.0, 0.02, 0.3, 0.9, 1.0}) {
            std::bernoulli_distribution full(density);
            std::vector<std::uint8_t> occ(static_cast<std::size_t>(n[0]) * n[1] * n[2]);
            for (auto& o : occ) o = full(rng) ? 1 : 0;
            const auto d = skipDistances(occ, n);
            ASSERT_EQ(d.size(), occ.size());
            for (int z = 0; z < n[2]; ++z)
                for (int y = 0; y < n[1]; ++y)
                    for (int x = 0; x < n[0]; ++x) {
                        const std::size_t i = x + std::size_t(n[0]) * (y + std::size_t(n[1]) * z);
                        int best = FV_DISTANCE_MAX;
                        for (int qz = 0; qz < n[2]; ++qz)
                            for (int qy = 0; qy < n[1]; ++qy)
                                for (int qx = 0; qx < n[0]; ++qx) {
                                    const std::size_t j = qx + std::size_t(n[0]) * (qy + std::size_t(n[1]) * qz);
                                    if ((occ[j] != 0) == (occ[i] != 0)) continue;
                                    best = std::min(best, std::max({std::abs(qx - x), std::abs(qy - y), std::abs(qz - z)}));
                                }
                        const int expected = (occ[i] ? FV_DISTANCE_NON_EMPTY : 0) + best;
                        ASSERT_EQ(int(d[i]), expected) << "cell " << x << "," << y << "," << z << " density " << density;
                    }
        }
}

// Truth: a sample whose trilinear cell lies in a sub-cell with a clear bit
// classifies to extinction 0, so not taking it cannot change the image;
// random positions, borders included, on a lattice with a narrow visible band.
TEST(MacroGridTest, SamplesInEmptySubCellsAreInvisible) {
    const std::array<int, 3> dims{26, 19, 23};
    auto l = smoothLattice(dims, 29);
    l.gradients.assign(l.values.size(), float4{});
    Scene s = test::syntheticScene(dims, 0.1);
    s.transfer.domain = {-3, 3};
    // a narrow visible band: most sub-cells hold none of it
    s.transfer.points = {{-3.0, {1, 1, 1, 0}}, {0.9, {1, 1, 1, 0}}, {1.0, {1, 1, 1, 1}}, {1.1, {1, 1, 1, 0}}, {3.0, {1, 1, 1, 0}}};
    const auto lut = bakeTransferFunction(s.transfer);
    const auto p = makeRenderParams(s);
    const auto words = packLut(lut);
    const HostBrickPool pool = buildBrickPool(l, 8);
    const shared::FvVolumeView v = brickedView(pool);
    for (int shift = 2; shift <= 4; ++shift) {
        const auto g = buildMacroGrid(l.values, dims, shift);
        const auto masks = subCellMasks(g, lut, p);
        const int bits = shared::fv_sub_bits(shift), sub = shared::fv_sub_shift(shift), n = 1 << bits;
        std::mt19937 rng(5 + shift);
        std::uniform_real_distribution<float> ux(-0.5f, 25.5f), uy(-0.5f, 18.5f), uz(-0.5f, 22.5f);
        std::uniform_int_distribution<int> snap(0, 3);
        long long in_empty = 0;
        for (int i = 0; i < 30000; ++i) {
            float4 q{ux(rng), uy(rng), uz(rng), 0};
            if (snap(rng) == 0) q.y = float(int(q.y) & ~((1 << sub) - 1));  // on sub-cell borders
            auto cell = [](float c, int size) { return std::min(int(std::clamp(c, 0.0f, float(size - 1))), size - 2); };
            const int ix = cell(q.x, dims[0]) >> sub, iy = cell(q.y, dims[1]) >> sub, iz = cell(q.z, dims[2]) >> sub;
            const std::size_t fine =
                (ix >> bits) + std::size_t(g.cells[0]) * ((iy >> bits) + std::size_t(g.cells[1]) * (iz >> bits));
            const int bit = (ix % n) + n * ((iy % n) + n * (iz % n));
            if ((masks[FV_SUB_MASK_WORDS * fine + bit / 32] >> (bit % 32)) & 1u) continue;
            ++in_empty;
            const float value = shared::fv_sample_value(&v, q);
            ASSERT_EQ(shared::fv_classify(&p, words.data(), value).w, 0.0f)
                << q.x << " " << q.y << " " << q.z << " value " << value << " shift " << shift;
        }
        EXPECT_GT(in_empty, 1000) << "shift " << shift;
    }
}

TEST(MacroGridTest, SceneKeysRoundTripAndAreValidated) {
    Scene s = defaultScene();
    EXPECT_TRUE(s.render.skip_empty);
    EXPECT_EQ(s.render.macro_cell, 8);
    s.render.skip_empty = false;
    s.render.macro_cell = 4;
    const Scene back = sceneFromJson(sceneToJson(s), defaultScene(), "test");
    EXPECT_FALSE(back.render.skip_empty);
    EXPECT_EQ(back.render.macro_cell, 4);
    for (const char* bad : {"render.macro_cell=6", "render.macro_cell=1", "render.macro_cell=128",
                            "render.skip_empty=3"}) {
        try {
            applySceneOverrides(defaultScene(), {bad});
            ADD_FAILURE() << bad << " was accepted";
        } catch (const InputError& e) {
            const std::string what = e.what();
            EXPECT_NE(what.find("render."), std::string::npos) << bad << ": " << what;
        }
    }
}

class SkippingTest : public ::testing::TestWithParam<std::string> {
protected:
    std::unique_ptr<RenderBackend> backend() {
        return GetParam() == "opencl" ? test::openclBackend() : test::referenceBackend();
    }
    // Renders s with skipping off and on (same backend and lattice) and checks
    // the truth: every channel within 1e-6 and identical depth; returns the stats.
    std::pair<FrameStats, FrameStats> compareOnOff(RenderBackend& b, Scene s, const std::string& what) {
        Image off, on;
        s.render.skip_empty = false;
        const auto lut = bakeTransferFunction(s.transfer);
        const auto pal = periodPalette(s.transfer);
        const FrameStats so = b.render(makeRenderParams(s), lut, pal, off, {});
        s.render.skip_empty = true;
        const FrameStats sn = b.render(makeRenderParams(s), lut, pal, on, {});
        const auto d = test::compareImages(on, off, 1e-6);
        EXPECT_LE(d.max_abs, 1e-6) << what << ": mean " << d.mean_abs << "; "
                                   << (d.max_abs <= 1e-6 ? "" : test::writeFailureImages("skip_" + what, on, off));
        std::size_t depth_mismatch = 0;
        for (std::size_t i = 0; i < on.depth.size(); ++i) depth_mismatch += !(on.depth[i] == off.depth[i]);
        EXPECT_EQ(depth_mismatch, 0u) << what;
        EXPECT_EQ(so.samples_skipped, 0u) << what;
        EXPECT_LE(sn.samples, so.samples) << what;
        EXPECT_GE(sn.samples + sn.samples_skipped, so.samples) << what << ": skipped samples are ones not taken";
        double alpha = 0;
        for (std::size_t i = 3; i < off.rgba.size(); i += 4) alpha += off.rgba[i];
        EXPECT_GT(alpha, 5.0) << what << ": the scene must show something";
        return {so, sn};
    }
};

TEST_P(SkippingTest, SameImageOnDefaultAndExampleScenes) {
    auto b = backend();
    std::vector<std::pair<std::string, Scene>> scenes{{"default", defaultScene()}};
    for (const char* name : {"julia", "mandelbrot", "rotated_slice", "isosurface", "mip"})
        scenes.emplace_back(name, loadSceneFile(std::string(FRACVOL_SOURCE_DIR) + "/examples/" + name + ".json",
                                                defaultScene()));
    for (auto& [name, scene] : scenes) {
        scene.lattice.dims = {56, 48, 52};  // not multiples of the cell sizes
        scene.render.width = 48;
        scene.render.height = 40;
        b->generateFractal(makeFractalParams(scene.fractal, scene.lattice));
        for (int m : {4, 8}) {
            for (auto order : {CompositeOrder::FrontToBack, CompositeOrder::BackToFront}) {
                Scene s = scene;
                s.render.macro_cell = m;
                s.render.order = order;
                s.render.jitter = order == CompositeOrder::BackToFront;
                const std::string what = name + "_m" + std::to_string(m) +
                                         (order == CompositeOrder::FrontToBack ? "_ftb" : "_btf");
                const auto [off, on] = compareOnOff(*b, s, what);
                if (s.render.mode == RenderMode::Mip) {
                    EXPECT_EQ(on.samples, off.samples) << what << ": MIP takes every sample";
                } else {
                    EXPECT_GT(on.samples_skipped, 0u) << what << ": the fractal box has empty corners";
                    EXPECT_LT(on.samples, off.samples) << what;
                }
            }
        }
    }
}

// The sparse volume: same image, and far fewer samples.
TEST_P(SkippingTest, SparseSpheresSameImageFarFewerSamples) {
    auto b = backend();
    const int n = 96;
    b->setLattice(test::sparseSpheresLattice(n));
    for (auto order : {CompositeOrder::FrontToBack, CompositeOrder::BackToFront}) {
        for (int m : {4, 8, 16}) {
            Scene s = test::sparseSpheresScene(n, 64);
            s.render.order = order;
            s.render.macro_cell = m;
            const std::string what =
                "spheres_m" + std::to_string(m) + (order == CompositeOrder::FrontToBack ? "_ftb" : "_btf");
            const auto [off, on] = compareOnOff(*b, s, what);
            EXPECT_LT(double(on.samples), 0.2 * off.samples) << what;
        }
    }
    // a transfer-function change on the same lattice re-derives emptiness: now
    // only values above 0.6 are visible, so more is skipped, still exactly
    Scene s = test::sparseSpheresScene(n, 64);
    const auto [off_a, on_a] = compareOnOff(*b, s, "spheres_tf_a");
    s.transfer.points = {{0.0, {0, 0, 0, 0}}, {0.6, {1, 1, 1, 0}}, {1.0, {1, 1, 1, 0.9}}};
    const auto [off_b, on_b] = compareOnOff(*b, s, "spheres_tf_b");
    EXPECT_LT(on_b.samples, on_a.samples);
}

// Isosurface mode skips the cells that cannot hold the iso value, taking the
// first and last sample of each such run: the first sign change, and so the
// bisection and the depth, stay those of skipping off. A ramp along x puts the
// surface at x = 20.3 (0.3 voxels into a cell for M = 4) and 27.9 (0.1 voxels
// before the end of one for M = 4), so on many rays the sign changes right
// between the last sample of a skipped run and the next one.
TEST_P(SkippingTest, IsosurfaceSkippingFindsTheSameHits) {
    auto b = backend();
    const int n = 48;
    b->setLattice(test::syntheticLattice({n, n, n}, [&](int x, int, int) { return float(x) / float(n - 1); }));
    for (int m : {4, 8})
        for (float x_iso : {20.3f, 27.9f}) {
            Scene s = test::sparseSpheresScene(n, 48);
            s.render.mode = RenderMode::Isosurface;
            s.render.iso_value = x_iso / float(n - 1);
            s.render.macro_cell = m;
            s.render.jitter = true;
            const std::string what = "iso_ramp_m" + std::to_string(m) + "_x" + std::to_string(int(10 * x_iso));
            const auto [off, on] = compareOnOff(*b, s, what);
            EXPECT_GT(on.samples_skipped, 0u) << what;
            EXPECT_LT(on.samples, off.samples) << what;
        }
}

// A volume with no empty cell: the backends march without the skipping
// lookups (anyEmptyCell), so the image and the samples are those of skipping
// off and no cell is looked up; one empty corner turns the lookups back on.
TEST_P(SkippingTest, DenseVolumeMarchesWithoutLookups) {
    auto b = backend();
    const int n = 40;
    b->setLattice(test::denseLattice(n));
    const Scene s = test::denseScene(n, 32);
    const auto [off, on] = compareOnOff(*b, s, "dense");
    EXPECT_EQ(on.samples, off.samples);
    EXPECT_EQ(on.cells_visited, 0u);
    b->setLattice(test::denseLatticeWithEmptyCorner(n));
    const auto [hoff, hon] = compareOnOff(*b, test::denseSceneWithEmptyCorner(n, 32), "dense_with_an_empty_corner");
    EXPECT_GT(hon.cells_visited, 0u);
}

// The one decision both backends take: skip only with skip_empty and some
// empty fine cell, and hand over the occupancy only then.
// The skipping tables are derived once per transfer function: the cache gives
// the same tables as deriving them afresh, keeps them while only the camera
// moves, and derives them again when the transfer function or the mode changes.
TEST(MacroGridTest, SkippingTablesAreReusedUntilTheTransferFunctionChanges) {
    const int n = 24;
    const auto corner = test::denseLatticeWithEmptyCorner(n);
    Scene s = test::denseSceneWithEmptyCorner(n, 8);
    auto p = makeRenderParams(s);
    auto lut = bakeTransferFunction(s.transfer);
    MacroGrid g = buildMacroGrid(corner.values, corner.dims, p.macro_shift);
    auto fresh = [&](const std::vector<FvLutEntry>& l, const FvRenderParams& q) {
        const auto occ = frameOccupancy(g, l, q);
        return FrameSkipping{occ, occ.empty() ? std::vector<std::uint32_t>{} : subCellMasks(g, l, q)};
    };
    auto expect_fresh = [&](const FrameSkipping& t, const char* what) {
        const FrameSkipping f = fresh(lut, p);
        EXPECT_EQ(t.occupancy, f.occupancy) << what;
        EXPECT_EQ(t.sub_masks, f.sub_masks) << what;
    };
    expect_fresh(g.skipping.get(g, lut, p), "first frame");
    EXPECT_FALSE(g.skipping.get(g, lut, p).sub_masks.empty());
    EXPECT_EQ(g.skipping.computed(), 1);
    p.eye.x += 3.0f;  // the camera moves: the same tables
    g.skipping.get(g, lut, p);
    EXPECT_EQ(g.skipping.computed(), 1);
    // a transfer function with no opacity at all: everything empty now
    for (auto& e : lut) e.w = 0.0f;
    const FrameSkipping& dark = g.skipping.get(g, lut, p);
    EXPECT_EQ(g.skipping.computed(), 2);
    expect_fresh(dark, "transfer function changed");
    EXPECT_EQ(dark.occupancy[0], 0);
    lut = bakeTransferFunction(s.transfer);
    p.mode = FV_MODE_ISOSURFACE;  // another mode: its own occupancy, no masks (per pixel)
    const FrameSkipping& iso = g.skipping.get(g, lut, p);
    EXPECT_EQ(g.skipping.computed(), 3);
    expect_fresh(iso, "mode changed");
    EXPECT_TRUE(iso.sub_masks.empty());
    p.skip_empty = 0;
    EXPECT_TRUE(g.skipping.get(g, lut, p).occupancy.empty());
    EXPECT_EQ(g.skipping.computed(), 4);
}

TEST(MacroGridTest, FrameSkipsOnlyWithAnEmptyCell) {
    const int n = 24;
    const auto dense = test::denseLattice(n), corner = test::denseLatticeWithEmptyCorner(n);
    const Scene s = test::denseSceneWithEmptyCorner(n, 8);  // its corner is empty, the rest is not
    auto p = makeRenderParams(s);
    const auto lut = bakeTransferFunction(s.transfer);
    const MacroGrid gd = buildMacroGrid(dense.values, dense.dims, p.macro_shift);
    const MacroGrid gc = buildMacroGrid(corner.values, corner.dims, p.macro_shift);
    EXPECT_TRUE(frameOccupancy(gd, lut, p).empty());
    const auto fc = frameOccupancy(gc, lut, p);
    EXPECT_FALSE(fc.empty());
    EXPECT_EQ(fc, macroOccupancy(gc, lut, p));
    p.skip_empty = 0;
    EXPECT_TRUE(frameOccupancy(gc, lut, p).empty());
}

// Isosurface occupancy: a cell matters when its [min, max] may hold the iso
// value (bounds included, with a float margin); a NaN cell always does.
TEST(MacroGridTest, IsoOccupancyIsTheRangeTest) {
    EXPECT_TRUE(isoOutside(0.6f, 0.2f, 0.5f));
    EXPECT_TRUE(isoOutside(0.1f, 0.2f, 0.5f));
    EXPECT_FALSE(isoOutside(0.5f, 0.2f, 0.5f));
    EXPECT_FALSE(isoOutside(0.2f, 0.2f, 0.5f));
    EXPECT_FALSE(isoOutside(0.35f, 0.2f, 0.5f));
    EXPECT_FALSE(isoOutside(0.5f + 1e-7f, 0.2f, 0.5f)) << "within the rounding margin";
    EXPECT_TRUE(isoOutside(0.5f + 1e-4f, 0.2f, 0.5f)) << "past the margin";
    EXPECT_FALSE(isoOutside(1e30f, -std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity()));
    // through macroOccupancy: a ramp along x, iso inside one column of cells
    const int n = 33;
    const HostLattice l = test::syntheticLattice({n, n, n}, [&](int x, int, int) { return float(x); });
    const MacroGrid g = buildMacroGrid(l.values, l.dims, 3);
    Scene s = test::syntheticScene(l.dims, 0.1);
    s.render.mode = RenderMode::Isosurface;
    s.render.iso_value = 13.5;  // cell x = 1 holds voxels 8..16
    const auto occ = macroOccupancy(g, bakeTransferFunction(s.transfer), makeRenderParams(s));
    for (int cz = 0; cz < g.cells[2]; ++cz)
        for (int cy = 0; cy < g.cells[1]; ++cy)
            for (int cx = 0; cx < g.cells[0]; ++cx)
                EXPECT_EQ(occ[cx + std::size_t(g.cells[0]) * (cy + std::size_t(g.cells[1]) * cz)], cx == 1 ? 1 : 0)
                    << cx << " " << cy << " " << cz;
    // the coarse cell (4 fine cells per axis, so one here) is mixed: of its
    // fine cells only those at x = 1 are non-empty
    const auto c = coarseCells(g);
    for (int cz = 0; cz < c[2]; ++cz)
        for (int cy = 0; cy < c[1]; ++cy)
            for (int cx = 0; cx < c[0]; ++cx)
                EXPECT_EQ(occ[g.size() + cx + std::size_t(c[0]) * (cy + std::size_t(c[1]) * cz)], cx == 0 ? 1 : 0)
                    << "coarse " << cx << " " << cy << " " << cz;
}

// The packets classify cells ahead of the march, for several lanes per lookup
// (FV_CLASSIFY_AHEAD_VOXELS). That changes when a lane's cells are looked up,
// never which samples it takes: against the kernel built to look up only on
// demand, the image is bit for bit the same, and so are the samples taken and
// skipped (early termination included: an interval classified past the point
// where a ray turned opaque does not count as skipped).
TEST(ClassifyAheadTest, SameSamplesAsLookingUpOnDemand) {
    OpenClBackend ahead("", ""), on_demand("", "-DFV_CLASSIFY_AHEAD_VOXELS=0.0f");
    auto check = [&](const Scene& s, const std::string& what) {
        const auto rp = makeRenderParams(s);
        const auto lut = bakeTransferFunction(s.transfer);
        const auto pal = periodPalette(s.transfer);
        Image a, b;
        const FrameStats sa = ahead.render(rp, lut, pal, a, {});
        const FrameStats sb = on_demand.render(rp, lut, pal, b, {});
        EXPECT_EQ(a.rgba, b.rgba) << what;
        EXPECT_EQ(a.depth, b.depth) << what;
        EXPECT_EQ(sa.samples, sb.samples) << what;
        EXPECT_EQ(sa.samples_skipped, sb.samples_skipped) << what;
        EXPECT_GT(sb.samples_skipped, 0u) << what;
        // the same cells in the same order per ray, only sooner, and past
        // early termination at most a few more
        EXPECT_GE(sa.cells_visited, sb.cells_visited) << what;
        return std::make_pair(sa, sb);
    };
    const int n = 96;
    const HostLattice spheres = test::sparseSpheresLattice(n);
    ahead.setLattice(spheres);
    on_demand.setLattice(spheres);
    for (int m : {4, 8, 16}) {
        Scene s = test::sparseSpheresScene(n, 64);
        s.render.macro_cell = m;
        check(s, "spheres_m" + std::to_string(m));
    }
    // a thin opaque slab in empty space: rays turn opaque in it with the empty
    // cells behind it already classified
    const HostLattice slab = test::syntheticLattice(
        {n, n, n}, [&](int, int, int z) { return std::abs(2 * z - (n - 1)) <= 3 ? 1.0f : 0.0f; });
    ahead.setLattice(slab);
    on_demand.setLattice(slab);
    for (int m : {4, 8}) {
        Scene s = test::sparseSpheresScene(n, 64);
        s.transfer.points = {{0.0, {0, 0, 0, 0}}, {0.5, {1, 1, 1, 0}}, {1.0, {1, 1, 1, 0.999}}};
        s.render.macro_cell = m;
        const auto [sa, sb] = check(s, "slab_m" + std::to_string(m));
        EXPECT_GT(sa.cells_visited, sb.cells_visited) << "some rays must stop with cells classified ahead";
        Image img;
        const auto with_ert = ahead.render(makeRenderParams(s), bakeTransferFunction(s.transfer), {}, img, {});
        s.render.early_termination = 1.0;
        const auto without = ahead.render(makeRenderParams(s), bakeTransferFunction(s.transfer), {}, img, {});
        EXPECT_LT(with_ert.samples, without.samples) << "the slab must stop rays early";
    }
    Scene scene = test::smallDefaultScene(64, 64);
    const HostLattice fractal = test::fractalLattice(scene);
    ahead.setLattice(fractal);
    on_demand.setLattice(fractal);
    for (int m : {4, 8})
        for (bool jitter : {false, true}) {
            Scene s = scene;
            s.render.macro_cell = m;
            s.render.jitter = jitter;
            ASSERT_LT(s.render.early_termination, 1.0f);
            check(s, "default_m" + std::to_string(m) + (jitter ? "_jitter" : ""));
        }
}

// End to end: --set render.skip_empty=false|true give the same EXR, and the
// statistics say what was skipped; a bad macro_cell is refused (exit 2).
TEST(SkippingCliTest, SetSkipEmptyGivesTheSameImageAndReportsStats) {
    namespace fs = std::filesystem;
    const fs::path dir = fs::temp_directory_path() / ("fracvol_skip_cli_" + std::to_string(getpid()));
    fs::create_directories(dir);
    auto run = [](const std::string& args) {
        FILE* p = popen((std::string(FRACVOL_BINARY) + " " + args + " 2>&1").c_str(), "r");
        std::string out;
        char buf[4096];
        while (std::size_t n = fread(buf, 1, sizeof buf, p)) out.append(buf, n);
        const int status = pclose(p);
        return std::make_pair(WIFEXITED(status) ? WEXITSTATUS(status) : -1, out);
    };
    const std::string small = "render --set lattice.dims=[40,40,40] --width 32 --height 32 --quiet";
    nlohmann::json stats[2];
    Image img[2];
    for (int on = 0; on < 2; ++on) {
        const std::string exr = (dir / ("s" + std::to_string(on) + ".exr")).string();
        const std::string js = (dir / ("s" + std::to_string(on) + ".json")).string();
        const auto [code, out] = run(small + " --set render.skip_empty=" + (on ? "true" : "false") + " -o " + exr +
                                     " --stats-json " + js);
        ASSERT_EQ(code, 0) << out;
        std::ifstream(js) >> stats[on];
        img[on] = readExr(exr);
    }
    EXPECT_EQ(stats[0]["samples_skipped"], 0);
    EXPECT_GT(stats[1]["samples_skipped"].get<double>(), 0.0);
    EXPECT_GT(stats[1]["cells_visited"].get<double>(), 0.0);
    EXPECT_LT(stats[1]["samples"].get<double>(), stats[0]["samples"].get<double>());
    EXPECT_LE(test::compareImages(img[0], img[1], 1e-6).max_abs, 1e-6);
    const auto [code, out] = run(small + " --set render.macro_cell=12 -o " + (dir / "bad.png").string());
    EXPECT_EQ(code, 2) << out;
    EXPECT_NE(out.find("render.macro_cell"), std::string::npos) << out;
    EXPECT_FALSE(fs::exists(dir / "bad.png"));
    fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Backends, SkippingTest, ::testing::Values("opencl", "reference"),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace fracvol
