// Memory arithmetic as pure functions, with fixed device and host limits (never
// this machine's): a lattice or frame is refused exactly when the bytes it needs
// exceed the limit, with a message naming the culprit.
//
// Truths, derived here from what the backends allocate rather than from the code
// under test:
// - the flat staging lattice holds, per voxel, a float value, a float4 gradient
//   and a period byte: 4 + 16 + 1 = 21 bytes;
// - the brick pool holds one slot per brick; a brick of B^3 trilinear cells
//   spans B + 1 voxels per axis (an apron of one), so a lattice of n voxels (n - 1
//   cells) has ceil((n - 1) / B) bricks along that axis; each slot voxel holds a
//   float value, a packed uint32 gradient and a period byte (9 bytes), and each
//   slot one periodic-flag byte;
// - the largest single buffer is the flat float4 gradients (16 bytes a voxel) or
//   the pool's values (4 bytes a slot voxel; its packed gradients are as large);
// - the pool is indexed with int: at most 2^31 - 1 slot voxels;
// - a frame holds on the host, per pixel, the float4 read-back and the image's
//   four floats (16 + 16), a float depth and three uint32 sample counters (4 + 12).
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "host/common/error.h"
#include "host/render/brick_pool.h"
#include "host/render/render_job.h"

namespace fracvol {
namespace {

constexpr std::uint64_t kHuge = std::numeric_limits<std::uint64_t>::max() / 4;
const std::string kDevice = "device Test Device";

std::uint64_t ceilDiv(std::uint64_t a, std::uint64_t b) { return (a + b - 1) / b; }

struct Expected {
    std::uint64_t voxels = 0, slots = 0, slot_voxels = 0;
    std::uint64_t need = 0;     // staging + pool
    std::uint64_t largest = 0;  // the largest single buffer
    bool pool_largest = false;
};

Expected expected(const std::array<int, 3>& d, int brick) {
    Expected e;
    e.voxels = std::uint64_t(d[0]) * d[1] * d[2];
    e.slots = 1;
    for (int n : d) e.slots *= ceilDiv(std::uint64_t(n) - 1, std::uint64_t(brick));
    const std::uint64_t edge = std::uint64_t(brick) + 1;
    e.slot_voxels = edge * edge * edge;
    const std::uint64_t pool_voxels = e.slots * e.slot_voxels;
    e.need = e.voxels * (4 + 16 + 1) + pool_voxels * (4 + 4 + 1) + e.slots * 1;
    const std::uint64_t gradients = e.voxels * 16, pool_values = pool_voxels * 4;
    e.pool_largest = pool_values > gradients;
    e.largest = e.pool_largest ? pool_values : gradients;
    return e;
}

std::string dimsText(const std::array<int, 3>& d) {
    return std::to_string(d[0]) + "x" + std::to_string(d[1]) + "x" + std::to_string(d[2]);
}

// Runs fn, expects an InputError whose message contains every needle; returns the message.
template <class Fn>
std::string expectInputError(Fn&& fn, const std::vector<std::string>& needles, const std::string& context) {
    try {
        fn();
    } catch (const InputError& e) {
        const std::string what = e.what();
        for (const auto& n : needles)
            EXPECT_NE(what.find(n), std::string::npos) << context << ": message \"" << what << "\" lacks \"" << n << "\"";
        return what;
    }
    ADD_FAILURE() << context << ": expected InputError";
    return {};
}

struct Case {
    std::array<int, 3> dims;
    int brick;
};
// Divisible and not by B, anisotropic, every brick size, and the smallest lattice.
const Case kCases[] = {{{33, 33, 33}, 32}, {{30, 40, 50}, 32}, {{97, 2, 65}, 16}, {{17, 18, 19}, 2},
                       {{129, 64, 31}, 64}, {{2, 2, 2}, 8},     {{100, 101, 102}, 4}};

// The formula's own anchors, so a wrong derivation here cannot hide behind agreement.
TEST(MemoryFit, ExpectedBytesByHand) {
    // 33^3 in bricks of 32: one brick of 33^3 voxels
    const Expected a = expected({33, 33, 33}, 32);
    EXPECT_EQ(a.slots, 1u);
    EXPECT_EQ(a.need, 35937u * 21 + 35937u * 9 + 1);
    // 34 voxels: 33 cells, two bricks per axis
    EXPECT_EQ(expected({34, 34, 34}, 32).slots, 8u);
}

TEST(MemoryFit, GlobalMemoryBoundaryIsExact) {
    for (const auto& c : kCases) {
        const Expected e = expected(c.dims, c.brick);
        const std::string ctx = dimsText(c.dims) + " B=" + std::to_string(c.brick) + " need " + std::to_string(e.need);
        EXPECT_NO_THROW(checkLatticeFitsMemory(c.dims, e.need, kHuge, kDevice, c.brick)) << ctx;
        expectInputError([&] { checkLatticeFitsMemory(c.dims, e.need - 1, kHuge, kDevice, c.brick); },
                         {"lattice.dims " + dimsText(c.dims), "of memory", kDevice}, ctx);
    }
}

TEST(MemoryFit, MaxAllocationBoundaryIsExactAndNamesTheBuffer) {
    for (const auto& c : kCases) {
        const Expected e = expected(c.dims, c.brick);
        const std::string ctx =
            dimsText(c.dims) + " B=" + std::to_string(c.brick) + " largest " + std::to_string(e.largest);
        EXPECT_NO_THROW(checkLatticeFitsMemory(c.dims, kHuge, e.largest, kDevice, c.brick)) << ctx;
        const std::string buffer = e.pool_largest ? "brick pool buffer" : "gradient buffer";
        const std::string what =
            expectInputError([&] { checkLatticeFitsMemory(c.dims, kHuge, e.largest - 1, kDevice, c.brick); },
                             {"lattice.dims " + dimsText(c.dims), buffer, "allows buffers up to", kDevice,
                              "bricks of " + std::to_string(c.brick)},
                             ctx);
        EXPECT_EQ(what.find("of memory"), std::string::npos) << ctx << ": the global check fired: " << what;
    }
}

// Both kinds of largest buffer occur among the cases (else the test above proves half).
TEST(MemoryFit, CasesCoverBothLargestBuffers) {
    int pool = 0, flat = 0;
    for (const auto& c : kCases) (expected(c.dims, c.brick).pool_largest ? pool : flat)++;
    EXPECT_GT(pool, 0);
    EXPECT_GT(flat, 0);
}

// With both limits short, the global one is the message (it is the one a user can act on first).
TEST(MemoryFit, GlobalRefusalComesFirst) {
    const std::array<int, 3> d{30, 40, 50};
    const Expected e = expected(d, 32);
    expectInputError([&] { checkLatticeFitsMemory(d, e.need - 1, e.largest - 1, kDevice, 32); },
                     {"of memory", "has "}, "both short");
}

// The pool's int indexing: [3, 3, n] in bricks of 2 has ceil((n - 1) / 2) slots of 27 voxels.
TEST(MemoryFit, PoolIndexLimitIsExact) {
    const std::uint64_t max_slots = std::uint64_t(std::numeric_limits<int>::max()) / 27;  // 79536431
    const int n_fits = int(2 * max_slots + 1);
    const int n_over = n_fits + 2;  // one slot more
    ASSERT_EQ(expected({3, 3, n_fits}, 2).slots, max_slots);
    ASSERT_EQ(expected({3, 3, n_over}, 2).slots, max_slots + 1);
    EXPECT_NO_THROW(checkLatticeFitsMemory({3, 3, n_fits}, kHuge, kHuge, kDevice, 2));
    expectInputError([&] { checkLatticeFitsMemory({3, 3, n_over}, kHuge, kHuge, kDevice, 2); },
                     {"lattice.dims 3x3x" + std::to_string(n_over) + " in bricks of 2",
                      std::to_string(max_slots + 1) + " slots", "2^31 - 1"},
                     "n " + std::to_string(n_over));
    // a limit of the program, before those of the machine: the same message on every machine
    expectInputError([&] { checkLatticeFitsMemory({3, 3, n_over}, 1, 1, kDevice, 2); }, {"2^31 - 1"},
                     "n " + std::to_string(n_over) + " on a 1-byte device");
}

TEST(MemoryFit, BadBrickSizeIsRefused) {
    expectInputError([&] { checkLatticeFitsMemory({16, 16, 16}, kHuge, kHuge, kDevice, 24); },
                     {"brick size 24"}, "B=24");
}

TEST(FrameFit, BoundaryIsExactAtHalfTheHost) {
    const std::vector<std::array<int, 2>> sizes = {{1, 1}, {768, 768}, {16384, 16384}, {1000, 3}};
    for (const auto& [w, h] : sizes) {
        const std::uint64_t frame = std::uint64_t(w) * h * (16 + 16 + 4 + 12);
        const std::string ctx = std::to_string(w) + "x" + std::to_string(h) + " frame " + std::to_string(frame);
        EXPECT_NO_THROW(checkFrameFitsMemory(w, h, 2 * frame)) << ctx;
        expectInputError([&] { checkFrameFitsMemory(w, h, 2 * frame - 1); },
                         {"render.width x render.height = " + std::to_string(w) + "x" + std::to_string(h),
                          "more than half"},
                         ctx);
    }
}

}  // namespace
}  // namespace fracvol
