// Bricks produced by id (kernels/shared/brick_source.h: the fractal over a brick's apron block,
// the slot built from that block alone) against the slot the flat path builds from the whole
// lattice (generateFractal -> fv_voxel_gradients -> fv_build_bricks: pool 0, brick i in slot i).
//
// The claim is bit-identity: every voxel's value and period come from the same expressions of the
// same slice point (fv_fractal_apron vs fv_fractal_lattice, the twin's loops alike), every gradient
// is the same subtraction and division by 1 or 2 of the same two values, then fv_pack_gradient.
// So within one backend the tolerance is 0 bits for values, packed gradients, periods and the
// slot_periodic byte, whatever the order, batching and slots of the placements. Between the two
// backends the fractal itself differs at chaotic boundaries (tests/fractal_test.cpp's outlier
// budget); that comparison is made with the same budget.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "host/common/error.h"
#include "host/reference/reference_backend.h"
#include "host/render/brick_pool.h"
#include "host/render/frame_params.h"
#include "host/render/macro_grid.h"
#include "host/render/opencl_backend.h"
#include "kernels/shared/brick_source.h"
#include "tests/test_support.h"

namespace fracvol {
namespace {

using Dims = std::array<int, 3>;

struct Case {
    const char* name;
    Formula formula;
    FieldKind field;
    Dims dims;
    int brick;
};

// Dims not multiples of the brick size (partial edge bricks on every high face), a brick count
// above the OpenCL backend's batch of 32 for the smaller bricks, and single-brick lattices at the
// minimum sizes (2 voxels on an axis: one cell; the apron clamps on both sides).
const Case kCases[] = {
    {"julia_escape_37x29x41_B8", Formula::Julia, FieldKind::Escape, {37, 29, 41}, 8},
    {"julia_distance_37x29x41_B4", Formula::Julia, FieldKind::Distance, {37, 29, 41}, 4},
    {"julia_distance_37x29x41_B32", Formula::Julia, FieldKind::Distance, {37, 29, 41}, 32},
    {"mandelbrot_escape_64x64x64_B32", Formula::Mandelbrot, FieldKind::Escape, {64, 64, 64}, 32},
    {"mandelbrot_distance_64x64x64_B8", Formula::Mandelbrot, FieldKind::Distance, {64, 64, 64}, 8},
    {"julia_escape_3x5x2_B4", Formula::Julia, FieldKind::Escape, {3, 5, 2}, 4},
    {"mandelbrot_escape_2x2x2_B32", Formula::Mandelbrot, FieldKind::Escape, {2, 2, 2}, 32},
    {"mandelbrot_distance_2x3x2_B4", Formula::Mandelbrot, FieldKind::Distance, {2, 3, 2}, 4},
};

std::string describe(const Case& c) {
    return std::string(c.name) + " (" + (c.formula == Formula::Julia ? "julia" : "mandelbrot") + ", " +
           (c.field == FieldKind::Escape ? "escape" : "distance") + ", dims " + std::to_string(c.dims[0]) + "x" +
           std::to_string(c.dims[1]) + "x" + std::to_string(c.dims[2]) + ", B = " + std::to_string(c.brick) +
           ", max_period 16)";
}

FvFractalParams paramsOf(const Case& c) {
    FractalSettings f;
    f.formula = c.formula;
    f.field = c.field;
    f.max_iterations = 32;
    f.max_period = 16;  // periods on: the period bytes and slot_periodic are non-trivial
    LatticeSettings lat;
    lat.dims = c.dims;
    lat.brick_size = c.brick;
    if (c.formula == Formula::Mandelbrot) {
        // the main cardioid and the period-2 and -3 bulbs
        lat.box_min = {-2.0, -1.2, -1.2};
        lat.box_max = {0.6, 1.2, 1.2};
    }
    return makeFractalParams(f, lat);
}

std::uint32_t bits(float f) { return std::bit_cast<std::uint32_t>(f); }

std::string hex(std::uint32_t w) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "0x%08x", w);
    return buf;
}

// The flat pool (0) and the produced ones, read the same way on both backends.
HostBrickPool readPool(OpenClBackend& b, int id) { return b.readBrickPool(id); }
HostBrickPool readPool(ReferenceBackend& b, int id) { return b.brickPool(id); }
// The flat lattice's min/max per cell of 1 << shift voxels (MacroGrid::minmax layout).
std::vector<float> latticeMinMax(OpenClBackend& b, int shift) { return b.macroMinMax(shift); }
std::vector<float> latticeMinMax(ReferenceBackend& b, int shift) {
    const HostLattice l = b.readLattice();
    return buildMacroGrid(l.values, l.dims, shift).minmax;
}

// Slot `got_slot` of `got` against slot `want_slot` of `want`, voxel for voxel, 0 bits: counts
// the differing voxels and names the first.
struct SlotDiff {
    std::size_t voxels = 0;
    std::string first;
};
void compareSlot(const HostBrickPool& want, int want_slot, const HostBrickPool& got, int got_slot, int brick,
                 SlotDiff& d) {
    const BrickLayout& L = want.layout;
    const int e = shared::fv_slot_edge(L.shift), sv = L.slotVoxels();
    const std::size_t a = std::size_t(want_slot) * sv, b = std::size_t(got_slot) * sv;
    for (int l = 0; l < sv; ++l) {
        const float wv = want.values[a + l], gv = got.values[b + l];
        const std::uint32_t wg = want.gradients[a + l], gg = got.gradients[b + l];
        const int wp = want.periods[a + l], gp = got.periods[b + l];
        if (bits(wv) == bits(gv) && wg == gg && wp == gp) continue;
        if (d.voxels++ == 0) {
            const auto id = shared::fv_brick_id(brick, L.dims[0], L.dims[1], L.dims[2], L.shift);
            const int lx = l % e, ly = l / e % e, lz = l / e / e;
            const int vx = std::min((id.x << L.shift) + lx, L.dims[0] - 1),
                      vy = std::min((id.y << L.shift) + ly, L.dims[1] - 1),
                      vz = std::min((id.z << L.shift) + lz, L.dims[2] - 1);
            d.first = "brick " + std::to_string(brick) + " (" + std::to_string(id.x) + ", " + std::to_string(id.y) +
                      ", " + std::to_string(id.z) + "), flat slot " + std::to_string(want_slot) + " vs produced slot " +
                      std::to_string(got_slot) + ", local (" + std::to_string(lx) + ", " + std::to_string(ly) + ", " +
                      std::to_string(lz) + ") = lattice voxel (" + std::to_string(vx) + ", " + std::to_string(vy) +
                      ", " + std::to_string(vz) + "): value " + std::to_string(wv) + " [" + hex(bits(wv)) +
                      "] vs " + std::to_string(gv) + " [" + hex(bits(gv)) + "], gradient word " + hex(wg) + " vs " +
                      hex(gg) + ", period " + std::to_string(wp) + " vs " + std::to_string(gp);
        }
    }
}

// Produces `placements` into `pool` in batches of the given sizes (the rest in a last one).
void produceInBatches(RenderBackend& b, const FvFractalParams& p, int pool, const std::vector<BrickPlacement>& all,
                      const std::vector<std::size_t>& sizes, int cell_shift) {
    std::size_t first = 0;
    for (std::size_t s : sizes) {
        s = std::min(s, all.size() - first);
        if (s == 0) continue;
        b.produceFractalBricks(p, pool, {all.begin() + first, all.begin() + first + s}, cell_shift);
        first += s;
    }
    if (first < all.size()) b.produceFractalBricks(p, pool, {all.begin() + first, all.end()}, cell_shift);
}

struct PoolCounts {
    std::size_t period_voxels = 0, periodic_slots = 0, slots = 0;
};

// Truth (per backend): for every case, a pool of every brick produced into slot i = brick i, in a
// shuffled order and in batches of 1, ~1/3 and the rest, is pool 0 bit for bit (values, packed
// gradients, periods) with the same slot_periodic byte per slot; and a pool produced in reversed
// order into the slots of a random permutation holds, in slot perm[i], flat slot i bit for bit.
template <class Backend>
void producedEqualsFlat(Backend& b, PoolCounts& totals) {
    for (const Case& c : kCases) {
        SCOPED_TRACE(describe(c));
        const FvFractalParams p = paramsOf(c);
        b.configureBricks(c.brick);
        b.generateFractal(p);
        const HostBrickPool flat = readPool(b, 0);
        const BrickLayout layout = brickLayout(c.dims, c.brick);
        const int n = layout.count();
        EXPECT_EQ(flat.slots, n);
        EXPECT_EQ(flat.layout.bricks, layout.bricks);

        std::mt19937 rng(1234u + static_cast<unsigned>(n));
        std::vector<BrickPlacement> order(n);
        for (int i = 0; i < n; ++i) order[i] = {i, i};
        std::shuffle(order.begin(), order.end(), rng);
        const int same = b.createPool(layout, n);
        produceInBatches(b, p, same, order, {1, std::size_t(n) / 3}, layout.shift);

        std::vector<int> perm(n);
        std::iota(perm.begin(), perm.end(), 0);
        std::shuffle(perm.begin(), perm.end(), rng);
        if (n > 1 && perm[0] == 0) std::swap(perm[0], perm[1]);  // at least one brick off its index
        std::vector<BrickPlacement> moved(n);
        for (int i = 0; i < n; ++i) moved[i] = {n - 1 - i, perm[n - 1 - i]};  // reversed order
        const int permuted = b.createPool(layout, n);
        b.produceFractalBricks(p, permuted, moved, 1);

        const HostBrickPool got = readPool(b, same), got_perm = readPool(b, permuted);
        ASSERT_EQ(got.values.size(), flat.values.size());
        ASSERT_EQ(got_perm.values.size(), flat.values.size());
        SlotDiff d, dp;
        std::size_t flags = 0, flags_perm = 0;
        std::string first_flag, first_flag_perm;
        for (int i = 0; i < n; ++i) {
            compareSlot(flat, i, got, i, i, d);
            compareSlot(flat, i, got_perm, perm[i], i, dp);
            if (got.slot_periodic[i] != flat.slot_periodic[i] && flags++ == 0)
                first_flag = "slot " + std::to_string(i) + ": produced " + std::to_string(got.slot_periodic[i]) +
                             ", flat " + std::to_string(flat.slot_periodic[i]);
            if (got_perm.slot_periodic[perm[i]] != flat.slot_periodic[i] && flags_perm++ == 0)
                first_flag_perm = "brick " + std::to_string(i) + " in slot " + std::to_string(perm[i]) +
                                  ": produced " + std::to_string(got_perm.slot_periodic[perm[i]]) + ", flat " +
                                  std::to_string(flat.slot_periodic[i]);
            totals.periodic_slots += flat.slot_periodic[i] != 0;
        }
        for (int i = 0; i < n * layout.slotVoxels(); ++i) totals.period_voxels += flat.periods[i] != 0;
        totals.slots += n;
        EXPECT_EQ(d.voxels, 0u) << "slot i = brick i, shuffled, batches of 1, " << n / 3 << ", rest: " << d.voxels
                                << " of " << flat.values.size() << " voxels differ (tolerance 0 bits); first: "
                                << d.first;
        EXPECT_EQ(dp.voxels, 0u) << "permuted slots, reversed order: " << dp.voxels << " of " << flat.values.size()
                                 << " voxels differ (tolerance 0 bits); first: " << dp.first;
        EXPECT_EQ(flags, 0u) << flags << " slot_periodic bytes differ; first: " << first_flag;
        EXPECT_EQ(flags_perm, 0u) << flags_perm << " slot_periodic bytes differ (permuted); first: "
                                  << first_flag_perm;
    }
}

void expectNonTrivial(const PoolCounts& t) {
    std::printf("%zu voxels with a period in the flat pools; %zu of %zu slots periodic\n", t.period_voxels,
                t.periodic_slots, t.slots);
    // the periods were really compared: voxels with periods, and slots of both kinds
    EXPECT_GT(t.period_voxels, 0u);
    EXPECT_GT(t.periodic_slots, 0u);
    EXPECT_LT(t.periodic_slots, t.slots);
}

TEST(BrickSourceTest, OpenClProducedSlotsEqualTheFlatPoolBitForBit) {
    OpenClBackend cl("");
    std::printf("device: %s, kernel path %s\n", cl.deviceName().c_str(), cl.kernelPath().c_str());
    PoolCounts t;
    producedEqualsFlat(cl, t);
    expectNonTrivial(t);
}

TEST(BrickSourceTest, TwinProducedSlotsEqualTheFlatPoolBitForBit) {
    ReferenceBackend ref(2);
    PoolCounts t;
    producedEqualsFlat(ref, t);
    expectNonTrivial(t);
}

// Truth: the two backends' produced pools agree as their flat lattices do (fractal_test's
// FractalTwinTest): a voxel counts as differing when its value differs by more than 1e-5, its
// period differs, or its unpacked gradient differs by more than one quantum of the packed format
// (2^-8 of the larger component magnitude, plus the 1e-5 value tolerance); budget 0.1% of the
// voxels. The number of voxels that are not bit-identical is recorded, whatever it is.
TEST(BrickSourceTest, TwinAndOpenClProducedPoolsAgree) {
    OpenClBackend cl("");
    ReferenceBackend ref(2);
    for (const Case& c : kCases) {
        SCOPED_TRACE(describe(c));
        const FvFractalParams p = paramsOf(c);
        const BrickLayout layout = brickLayout(c.dims, c.brick);
        const int n = layout.count();
        // both need a lattice of these dims held for their pools (the pools' layout is the
        // caller's, but generate it anyway: it is the flat comparison's baseline)
        cl.configureBricks(c.brick);
        ref.configureBricks(c.brick);
        cl.generateFractal(p);
        ref.generateFractal(p);
        std::vector<BrickPlacement> all(n);
        for (int i = 0; i < n; ++i) all[i] = {i, n - 1 - i};
        const int pa = cl.createPool(layout, n), pb = ref.createPool(layout, n);
        const ProducedBricks ma = cl.produceFractalBricks(p, pa, all, layout.shift);
        const ProducedBricks mb = ref.produceFractalBricks(p, pb, all, layout.shift);
        EXPECT_GT(ma.iterations, 0u);
        EXPECT_EQ(ma.cell_minmax.size(), mb.cell_minmax.size());
        const HostBrickPool a = cl.readBrickPool(pa), &b = ref.brickPool(pb);
        ASSERT_EQ(a.values.size(), b.values.size());
        std::size_t not_identical = 0, differ = 0, value_bits = 0, gradient_words = 0, period_bytes = 0;
        std::string first;
        for (std::size_t i = 0; i < a.values.size(); ++i) {
            const bool vb = bits(a.values[i]) != bits(b.values[i]), gb = a.gradients[i] != b.gradients[i],
                       pb2 = a.periods[i] != b.periods[i];
            value_bits += vb;
            gradient_words += gb;
            period_bytes += pb2;
            if (!vb && !gb && !pb2) continue;
            ++not_identical;
            const float4 ga = shared::fv_unpack_gradient(a.gradients[i]),
                         gr = shared::fv_unpack_gradient(b.gradients[i]);
            const float m = std::max({std::fabs(ga.x), std::fabs(ga.y), std::fabs(ga.z), std::fabs(gr.x),
                                      std::fabs(gr.y), std::fabs(gr.z)});
            const float gtol = m * (1.0f / 256) + 1e-5f;
            const bool bad = std::fabs(a.values[i] - b.values[i]) > 1e-5f || pb2 || std::fabs(ga.x - gr.x) > gtol ||
                             std::fabs(ga.y - gr.y) > gtol || std::fabs(ga.z - gr.z) > gtol;
            if (bad && differ++ == 0) {
                const int sv = layout.slotVoxels();
                first = "slot " + std::to_string(i / sv) + " (brick " + std::to_string(n - 1 - int(i / sv)) +
                        ") voxel " + std::to_string(i % sv) + ": value " + std::to_string(a.values[i]) + " vs twin " +
                        std::to_string(b.values[i]) + ", gradient " + hex(a.gradients[i]) + " vs " +
                        hex(b.gradients[i]) + ", period " + std::to_string(a.periods[i]) + " vs " +
                        std::to_string(b.periods[i]);
            }
        }
        std::size_t flags = 0;
        for (int s = 0; s < n; ++s) flags += a.slot_periodic[s] != b.slot_periodic[s];
        std::printf("%s: OpenCL vs twin produced pool: %zu of %zu voxels not bit-identical (%zu values, %zu gradient "
                    "words, %zu periods), %zu outside tolerance, %zu of %d slot_periodic bytes differ\n",
                    c.name, not_identical, a.values.size(), value_bits, gradient_words, period_bytes, differ, flags, n);
        EXPECT_LE(differ, a.values.size() / 1000) << differ << " of " << a.values.size()
                                                  << " voxels outside tolerance (budget 0.1%); first: " << first;
        // a slot's flag follows its periods; a flip needs a period to differ in that slot
        EXPECT_LE(flags, period_bytes) << flags << " slot_periodic bytes differ";
    }
}

// Truth: ProducedBricks::cell_minmax, for every cell shift 1 .. the brick shift, holds per
// placement k (x fastest over the brick's (B >> cell_shift)^3 cells) the flat lattice's min/max of
// global cell (bx * per + cx, ...), bit for bit; exactly the cells whose global index reaches past
// the lattice's cell count on some axis are (+inf, -inf). Placements are shuffled, in batches.
template <class Backend>
void cellMinMaxEqualsTheLattices(Backend& b) {
    const Case cases[] = {kCases[0], kCases[1], kCases[3], kCases[5], kCases[6]};
    std::size_t past = 0, inside = 0;
    for (const Case& c : cases) {
        SCOPED_TRACE(describe(c));
        const FvFractalParams p = paramsOf(c);
        b.configureBricks(c.brick);
        b.generateFractal(p);
        const BrickLayout layout = brickLayout(c.dims, c.brick);
        const int n = layout.count();
        std::vector<BrickPlacement> order(n);
        std::mt19937 rng(99u + static_cast<unsigned>(n));
        std::vector<int> perm(n);
        std::iota(perm.begin(), perm.end(), 0);
        std::shuffle(perm.begin(), perm.end(), rng);
        for (int i = 0; i < n; ++i) order[i] = {i, perm[i]};
        std::shuffle(order.begin(), order.end(), rng);
        const int pool = b.createPool(layout, n);
        for (int cs = 1; cs <= layout.shift; ++cs) {
            SCOPED_TRACE("cell shift " + std::to_string(cs));
            const std::vector<float> want = latticeMinMax(b, cs);
            const Dims cells = macroCells(c.dims, cs);
            ASSERT_EQ(want.size(), 2u * cells[0] * cells[1] * cells[2]);
            const int per = shared::fv_brick_cells_along(layout.shift, cs), per3 = per * per * per;
            // two batches: the first 40 (more than the OpenCL batch of 32), then the rest
            std::vector<float> got;
            const std::size_t split = std::min<std::size_t>(40, order.size());
            for (auto [lo, hi] : {std::pair<std::size_t, std::size_t>{0, split}, {split, order.size()}}) {
                if (lo == hi) continue;
                const ProducedBricks r =
                    b.produceFractalBricks(p, pool, {order.begin() + lo, order.begin() + hi}, cs);
                ASSERT_EQ(r.cell_minmax.size(), 2u * per3 * (hi - lo));
                got.insert(got.end(), r.cell_minmax.begin(), r.cell_minmax.end());
            }
            std::size_t differ = 0;
            std::string first;
            for (int k = 0; k < n; ++k) {
                const auto id = shared::fv_brick_id(order[k].brick, c.dims[0], c.dims[1], c.dims[2], layout.shift);
                for (int cell = 0; cell < per3; ++cell) {
                    const int cx = cell % per, cy = cell / per % per, cz = cell / per / per;
                    const int gx = id.x * per + cx, gy = id.y * per + cy, gz = id.z * per + cz;
                    const float lo = got[2 * (std::size_t(k) * per3 + cell)],
                                hi = got[2 * (std::size_t(k) * per3 + cell) + 1];
                    float wlo = INFINITY, whi = -INFINITY;
                    const bool outside = gx >= cells[0] || gy >= cells[1] || gz >= cells[2];
                    if (!outside) {
                        const std::size_t g = std::size_t(gx) + std::size_t(cells[0]) * (gy + std::size_t(cells[1]) * gz);
                        wlo = want[2 * g];
                        whi = want[2 * g + 1];
                        ++inside;
                        // fractal values are finite: an in-lattice cell is never (+inf, -inf)
                        EXPECT_TRUE(std::isfinite(wlo) && std::isfinite(whi));
                    } else {
                        ++past;
                    }
                    if (bits(lo) == bits(wlo) && bits(hi) == bits(whi)) continue;
                    if (differ++ == 0)
                        first = "placement " + std::to_string(k) + " (brick " + std::to_string(order[k].brick) +
                                " in slot " + std::to_string(order[k].slot) + "), local cell (" + std::to_string(cx) +
                                ", " + std::to_string(cy) + ", " + std::to_string(cz) + ") = global cell (" +
                                std::to_string(gx) + ", " + std::to_string(gy) + ", " + std::to_string(gz) + ")" +
                                (outside ? " past the lattice" : "") + ": produced [" + std::to_string(lo) + ", " +
                                std::to_string(hi) + "], want [" + std::to_string(wlo) + ", " + std::to_string(whi) +
                                "]";
                }
            }
            EXPECT_EQ(differ, 0u) << differ << " of " << std::size_t(n) * per3
                                  << " cells differ (tolerance 0 bits); first: " << first;
        }
    }
    // both kinds of cell were checked
    EXPECT_GT(past, 0u);
    EXPECT_GT(inside, 0u);
}

TEST(BrickSourceTest, OpenClCellMinMaxEqualsTheLatticesCells) {
    OpenClBackend cl("");
    cellMinMaxEqualsTheLattices(cl);
}

TEST(BrickSourceTest, TwinCellMinMaxEqualsTheLatticesCells) {
    ReferenceBackend ref(2);
    cellMinMaxEqualsTheLattices(ref);
}

// Truth: producing a brick without periods into a slot that held a periodic brick leaves the
// slot's slot_periodic byte 0 (and the slot is the new brick's, bit for bit); producing the
// periodic one back sets it again.
template <class Backend>
void refillClearsThePeriodicFlag(Backend& b) {
    const Case& c = kCases[0];
    SCOPED_TRACE(describe(c));
    const FvFractalParams p = paramsOf(c);
    b.configureBricks(c.brick);
    b.generateFractal(p);
    const HostBrickPool flat = readPool(b, 0);
    const BrickLayout layout = brickLayout(c.dims, c.brick);
    const int n = layout.count();
    int periodic = -1, plain = -1;
    for (int i = 0; i < n; ++i) {
        if (flat.slot_periodic[i] && periodic < 0) periodic = i;
        if (!flat.slot_periodic[i] && plain < 0) plain = i;
    }
    ASSERT_GE(periodic, 0) << "no periodic brick in the lattice";
    ASSERT_GE(plain, 0) << "no brick without periods in the lattice";
    std::printf("periodic brick %d, brick without periods %d\n", periodic, plain);
    const int pool = b.createPool(layout, n);
    b.produceFractalBricks(p, pool, {{periodic, 0}}, layout.shift);
    EXPECT_EQ(readPool(b, pool).slot_periodic[0], 1) << "brick " << periodic << " in slot 0";
    b.produceFractalBricks(p, pool, {{plain, 0}}, layout.shift);
    const HostBrickPool after = readPool(b, pool);
    EXPECT_EQ(after.slot_periodic[0], 0) << "brick " << plain << " (no periods) refilled slot 0 after brick "
                                         << periodic;
    SlotDiff d;
    compareSlot(flat, plain, after, 0, plain, d);
    EXPECT_EQ(d.voxels, 0u) << "refilled slot: " << d.voxels << " voxels differ; first: " << d.first;
    // in a batch: the same slot cleared and refilled, by a batch whose other entries are periodic
    b.produceFractalBricks(p, pool, {{periodic, 1}, {plain, 0}, {periodic, 2}}, layout.shift);
    const HostBrickPool again = readPool(b, pool);
    EXPECT_EQ(again.slot_periodic[0], 0);
    EXPECT_EQ(again.slot_periodic[1], 1);
    EXPECT_EQ(again.slot_periodic[2], 1);
    b.produceFractalBricks(p, pool, {{periodic, 0}}, layout.shift);
    EXPECT_EQ(readPool(b, pool).slot_periodic[0], 1) << "brick " << periodic << " back in slot 0";
}

TEST(BrickSourceTest, OpenClRefillClearsThePeriodicFlag) {
    OpenClBackend cl("");
    refillClearsThePeriodicFlag(cl);
}

TEST(BrickSourceTest, TwinRefillClearsThePeriodicFlag) {
    ReferenceBackend ref(2);
    refillClearsThePeriodicFlag(ref);
}

// Truth: a brick index or slot outside the pool, and a cell shift of 0 or above the brick shift,
// are RuntimeErrors.
template <class Backend>
void badArgumentsThrow(Backend& b) {
    const Case& c = kCases[0];
    const FvFractalParams p = paramsOf(c);
    b.configureBricks(c.brick);
    b.generateFractal(p);
    const BrickLayout layout = brickLayout(c.dims, c.brick);
    const int n = layout.count();
    const int pool = b.createPool(layout, n);
    const int s = layout.shift;
    EXPECT_THROW(b.produceFractalBricks(p, pool, {{-1, 0}}, s), RuntimeError) << "brick -1";
    EXPECT_THROW(b.produceFractalBricks(p, pool, {{n, 0}}, s), RuntimeError) << "brick " << n << " of " << n;
    EXPECT_THROW(b.produceFractalBricks(p, pool, {{0, -1}}, s), RuntimeError) << "slot -1";
    EXPECT_THROW(b.produceFractalBricks(p, pool, {{0, n}}, s), RuntimeError) << "slot " << n << " of " << n;
    EXPECT_THROW(b.produceFractalBricks(p, pool, {{0, 0}, {1, n + 5}}, s), RuntimeError) << "second entry bad";
    EXPECT_THROW(b.produceFractalBricks(p, pool, {{0, 0}}, 0), RuntimeError) << "cell shift 0";
    EXPECT_THROW(b.produceFractalBricks(p, pool, {{0, 0}}, s + 1), RuntimeError) << "cell shift above " << s;
    EXPECT_THROW(b.produceFractalBricks(p, pool + 7, {{0, 0}}, s), RuntimeError) << "no such pool";
    // the good call still works
    EXPECT_NO_THROW(b.produceFractalBricks(p, pool, {{n - 1, n - 1}}, s));
}

TEST(BrickSourceTest, OpenClBadArgumentsThrow) {
    OpenClBackend cl("");
    badArgumentsThrow(cl);
}

TEST(BrickSourceTest, TwinBadArgumentsThrow) {
    ReferenceBackend ref(2);
    badArgumentsThrow(ref);
}


// A brick moved between processes (host/mpi): readBrickInto gives the slot's bytes in the layout
// RenderBackend documents, writeBrick puts them back from an offset (a message's header first),
// on both backends, and a pool written so equals the pool read, bit for bit. On a CPU device the
// OpenCL pools live in host memory and readBrickInto copies straight from it: the same bytes.
template <typename Backend>
void expectBricksMoveIntact(Backend& b, const Case& c) {
    const FvFractalParams p = paramsOf(c);
    const BrickLayout layout = brickLayout(c.dims, c.brick);
    const int n = layout.count();
    b.configureBricks(c.brick);
    std::vector<BrickPlacement> all(n);
    for (int i = 0; i < n; ++i) all[i] = {i, i};
    const int from = b.createPool(layout, n), to = b.createPool(layout, n + 2);
    b.produceFractalBricks(p, from, all, layout.shift);
    const std::size_t v = layout.slotVoxels(), bytes = v * kPoolBytesPerVoxel + 1;
    const HostBrickPool a = readPool(b, from);
    constexpr std::size_t kHeader = 16;
    for (int i = 0; i < n; ++i) {
        std::vector<std::uint8_t> frame(kHeader + bytes, 0xAB);
        b.readBrickInto(from, i, frame.data() + kHeader);
        // the documented layout: values, gradient words, periods, the slot's flag
        float value0;
        std::uint32_t gradient0;
        std::memcpy(&value0, frame.data() + kHeader, sizeof value0);
        std::memcpy(&gradient0, frame.data() + kHeader + v * 4, sizeof gradient0);
        ASSERT_EQ(bits(value0), bits(a.values[i * v]));
        ASSERT_EQ(gradient0, a.gradients[i * v]);
        ASSERT_EQ(frame[kHeader + v * 8], a.periods[i * v]);
        ASSERT_EQ(frame[kHeader + v * 9], a.slot_periodic[i]);
        b.writeBrick(to, n + 1 - i, std::move(frame), kHeader);  // reversed, two slots up
    }
    const HostBrickPool t = readPool(b, to);
    std::size_t differ = 0;
    for (int i = 0; i < n; ++i) {
        const std::size_t s = std::size_t(n + 1 - i) * v, f = std::size_t(i) * v;
        for (std::size_t k = 0; k < v; ++k)
            differ += bits(t.values[s + k]) != bits(a.values[f + k]) || t.gradients[s + k] != a.gradients[f + k] ||
                      t.periods[s + k] != a.periods[f + k];
        differ += t.slot_periodic[n + 1 - i] != a.slot_periodic[i];
    }
    EXPECT_EQ(differ, 0u);
    // a wrong size is refused, not written
    EXPECT_THROW(b.writeBrick(to, 0, std::vector<std::uint8_t>(bytes - 1), 0), RuntimeError);
    EXPECT_THROW(b.writeBrick(to, n + 2, std::vector<std::uint8_t>(bytes), 0), RuntimeError);
    std::vector<std::uint8_t> out(bytes);
    EXPECT_THROW(b.readBrickInto(from, n, out.data()), RuntimeError);
    b.releasePool(from);
    b.releasePool(to);
}

TEST(BrickSourceTest, BricksReadAndWrittenAsBytesMoveIntactOnBothBackends) {
    OpenClBackend cl("");
    ReferenceBackend ref(2);
    for (const Case& c : kCases) {
        SCOPED_TRACE(describe(c));
        expectBricksMoveIntact(cl, c);
        expectBricksMoveIntact(ref, c);
    }
}

}  // namespace
}  // namespace fracvol
