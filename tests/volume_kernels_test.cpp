// The volume kernels against their host twins, buffer against buffer (not through images):
// fv_voxel_gradients against the twin's fv_voxel_gradient loop (ReferenceBackend),
// fv_build_bricks against buildBrickPool, fv_macro_minmax_cells against buildMacroGrid, on
// lattices whose sizes are not multiples of the brick or cell size. All three are bit-identical
// by construction: a gradient is one subtraction and a division by 1 or 2, the pool is copies and
// fv_pack_gradient (exact integer and ldexp/rint work), min/max are exact; every one is correctly
// rounded in OpenCL C and in C++ alike. So the tolerance is 0 bits everywhere.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "host/reference/reference_backend.h"
#include "host/render/brick_pool.h"
#include "host/render/macro_grid.h"
#include "host/render/opencl_backend.h"
#include "tests/test_support.h"

namespace fracvol {
namespace {

using Dims = std::array<int, 3>;

// Odd sizes: cell counts (n - 1) 36, 28, 22, none a multiple of 8 or more, so bricks and macro
// cells of B, M >= 8 are partial at every high face (B, M = 4: along z only; M = 2: none).
constexpr Dims kOdd{37, 29, 23};

std::string voxelName(const Dims& d, std::size_t i) {
    const std::size_t x = i % d[0], y = i / d[0] % d[1], z = i / (std::size_t(d[0]) * d[1]);
    return "voxel (" + std::to_string(x) + ", " + std::to_string(y) + ", " + std::to_string(z) + ")";
}

// Random values in [-1, 2] (no zeros, whose sign fmin/fmax may pick either way), a few special
// values, and periods at a few scattered voxels only, so that some slots are periodic and most not.
HostLattice oddLattice(const Dims& d, unsigned seed, bool specials) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-1, 2);
    auto l = test::syntheticLattice(d, [&](int, int, int) {
        float v;
        do v = u(rng);
        while (v == 0.0f);
        return v;
    });
    std::uniform_int_distribution<std::size_t> voxel(0, l.values.size() - 1);
    for (int k = 0; k < 12; ++k) l.periods[voxel(rng)] = static_cast<std::uint8_t>(1 + k % 5);
    l.periods.back() = 3;  // the last voxel: in the apron of the partial edge bricks
    if (specials) {
        l.values[voxel(rng)] = NAN;
        l.values[voxel(rng)] = INFINITY;
        l.values[voxel(rng)] = -INFINITY;
        l.values[voxel(rng)] = 1e30f;  // gradients beyond the packed range saturate
        l.values[voxel(rng)] = 3e-8f;  // tiny differences pack to zero
    }
    return l;
}

std::uint32_t bits(float f) { return std::bit_cast<std::uint32_t>(f); }
// Equal bits, or both NaN (a NaN's payload is not part of any result here).
bool sameFloat(float a, float b) { return bits(a) == bits(b) || (std::isnan(a) && std::isnan(b)); }

// Truth: fv_voxel_gradients on the device writes, at every voxel, the twin's central (one-sided
// on the faces) difference, bit for bit (NaN for NaN); its w stays 0.
TEST(VolumeKernelsTest, VoxelGradientsEqualTheTwinsBitForBit) {
    OpenClBackend cl("");
    ReferenceBackend ref(1);
    const std::pair<Dims, bool> cases[] = {
        {kOdd, false}, {kOdd, true}, {Dims{2, 2, 2}, false}, {Dims{3, 17, 2}, false}};
    for (const auto& [d, specials] : cases) {
        const auto lattice = oddLattice(d, 5, specials);
        cl.setLattice(lattice);
        ref.setLattice(lattice);
        const auto a = cl.readLattice(), b = ref.readLattice();
        ASSERT_EQ(a.dims, d);
        ASSERT_EQ(a.gradients.size(), b.gradients.size());
        std::size_t differ = 0;
        std::string first;
        for (std::size_t i = 0; i < a.gradients.size(); ++i) {
            const float4 g = a.gradients[i], h = b.gradients[i];
            if (sameFloat(g.x, h.x) && sameFloat(g.y, h.y) && sameFloat(g.z, h.z) && bits(g.w) == bits(h.w)) continue;
            if (differ++ == 0)
                first = voxelName(d, i) + ": device (" + std::to_string(g.x) + ", " + std::to_string(g.y) + ", " +
                        std::to_string(g.z) + ", " + std::to_string(g.w) + "), twin (" + std::to_string(h.x) + ", " +
                        std::to_string(h.y) + ", " + std::to_string(h.z) + ", " + std::to_string(h.w) + ")";
        }
        EXPECT_EQ(differ, 0u) << "lattice " << d[0] << "x" << d[1] << "x" << d[2] << (specials ? " with NaN/inf" : "")
                              << ", tolerance 0 bits; first: " << first;
    }
}

// Truth: the pool fv_build_bricks fills from the device's flat lattice is, slot for slot, the one
// buildBrickPool fills on the host from the same lattice (values, packed gradients, periods, apron
// and the clamped voxels past the lattice's end included, and the periodic-slot bytes with their
// padding), bit for bit, for B = 4, 8, 16 and 32 on an odd lattice.
TEST(VolumeKernelsTest, BrickPoolEqualsTheTwinsBitForBit) {
    OpenClBackend cl("");
    const auto lattice = oddLattice(kOdd, 9, true);
    cl.setLattice(lattice);
    // the device's own gradients, so that this compares fv_build_bricks alone
    const HostLattice staged = cl.readLattice();
    std::size_t periodic_slots = 0, slots = 0;
    for (int b : {4, 8, 16, 32}) {
        cl.configureBricks(b);
        const HostBrickPool got = cl.readBrickPool();
        const HostBrickPool want = buildBrickPool(staged, b);
        const std::string where = "B = " + std::to_string(b) + ", lattice 37x29x23, tolerance 0 bits";
        ASSERT_EQ(got.layout.shift, want.layout.shift) << where;
        ASSERT_EQ(got.layout.bricks, want.layout.bricks) << where;
        ASSERT_EQ(got.slots, want.slots) << where;
        ASSERT_EQ(got.values.size(), want.values.size()) << where;
        ASSERT_EQ(got.slot_periodic.size(), want.slot_periodic.size()) << where;
        const int sv = want.layout.slotVoxels(), e = shared::fv_slot_edge(want.layout.shift);
        auto slotVoxel = [&](std::size_t i) {
            const std::size_t s = i / sv, l = i % sv;
            return "slot " + std::to_string(s) + " (brick " + std::to_string(want.slot_brick[s]) + ") voxel (" +
                   std::to_string(l % e) + ", " + std::to_string(l / e % e) + ", " + std::to_string(l / e / e) + ")";
        };
        std::size_t values = 0, gradients = 0, periods = 0;
        std::string first;
        for (std::size_t i = 0; i < want.values.size(); ++i) {
            const bool v = !sameFloat(got.values[i], want.values[i]);
            const bool g = got.gradients[i] != want.gradients[i];
            const bool p = got.periods[i] != want.periods[i];
            values += v;
            gradients += g;
            periods += p;
            if ((v || g || p) && first.empty())
                first = slotVoxel(i) + ": value " + std::to_string(got.values[i]) + " vs " +
                        std::to_string(want.values[i]) + ", gradient word " + std::to_string(got.gradients[i]) +
                        " vs " + std::to_string(want.gradients[i]) + ", period " + std::to_string(got.periods[i]) +
                        " vs " + std::to_string(want.periods[i]);
        }
        EXPECT_EQ(values + gradients + periods, 0u)
            << where << ": " << values << " values, " << gradients << " gradients, " << periods << " periods differ of "
            << want.values.size() << "; first: " << first;
        std::size_t periodic = 0, flags = 0;
        std::string first_flag;
        for (std::size_t s = 0; s < want.slot_periodic.size(); ++s) {
            periodic += want.slot_periodic[s] != 0;
            if (got.slot_periodic[s] == want.slot_periodic[s]) continue;
            if (flags++ == 0)
                first_flag = "slot " + std::to_string(s) + ": " + std::to_string(got.slot_periodic[s]) + " vs " +
                             std::to_string(want.slot_periodic[s]);
        }
        EXPECT_EQ(flags, 0u) << where << ": " << flags << " of " << want.slot_periodic.size()
                             << " periodic-slot bytes (padding included) differ; first: " << first_flag;
        periodic_slots += periodic;
        slots += want.slots;
    }
    // the lattice's scattered periods make some slots periodic, not all: both states were compared
    EXPECT_GT(periodic_slots, 0u);
    EXPECT_LT(periodic_slots, slots);
}

// Truth: fv_macro_minmax_cells gives every cell the min and max buildMacroGrid takes on the host
// over the cell's voxels [c M, c M + M] (clipped), bit for bit, for M = 2 ... 32 on an odd lattice;
// a NaN makes its cells [-inf, +inf] on both.
TEST(VolumeKernelsTest, MacroMinMaxEqualsTheTwinsBitForBit) {
    OpenClBackend cl("");
    const auto lattice = oddLattice(kOdd, 13, true);
    cl.setLattice(lattice);
    for (int shift = 1; shift <= 5; ++shift) {
        const std::vector<float> got = cl.macroMinMax(shift);
        const MacroGrid want = buildMacroGrid(lattice.values, lattice.dims, shift);
        const std::string where = "M = " + std::to_string(1 << shift) + ", lattice 37x29x23, tolerance 0 bits";
        ASSERT_EQ(got.size(), want.minmax.size()) << where;
        std::size_t differ = 0, unbounded = 0;
        std::string first;
        for (std::size_t i = 0; i < got.size(); ++i) {
            if (bits(got[i]) == bits(want.minmax[i])) {
                unbounded += std::isinf(got[i]);
                continue;
            }
            if (differ++ == 0) {
                const std::size_t c = i / 2;
                const auto& n = want.cells;
                first = "cell (" + std::to_string(c % n[0]) + ", " + std::to_string(c / n[0] % n[1]) + ", " +
                        std::to_string(c / n[0] / n[1]) + ") " + (i % 2 ? "max " : "min ") + std::to_string(got[i]) +
                        ", twin " + std::to_string(want.minmax[i]);
            }
        }
        EXPECT_EQ(differ, 0u) << where << "; " << differ << " of " << got.size() << " differ; first: " << first;
        EXPECT_GT(unbounded, 0u) << where << ": the NaN and infinite voxels reach some cell bounds";
    }
}

}  // namespace
}  // namespace fracvol
