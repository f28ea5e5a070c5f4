#include "host/render/brick_pool.h"

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <limits>
#include <string>
#include <thread>

#include "host/common/error.h"

namespace fracvol {

int brickShift(int brick_size) {
    for (int s = 1; s <= 6; ++s)
        if (brick_size == (1 << s)) return s;
    throw InputError("brick size " + std::to_string(brick_size) + ": expected a power of two in [2, 64]");
}

BrickLayout brickLayout(const std::array<int, 3>& dims, int brick_size) {
    BrickLayout l;
    l.dims = dims;
    l.shift = brickShift(brick_size);
    for (int a = 0; a < 3; ++a) l.bricks[a] = shared::fv_bricks_along(dims[a], l.shift);
    return l;
}

void checkSlotIndexing(const BrickLayout& layout, int slots) {
    if (slots < 1) throw InputError("brick pool of " + std::to_string(slots) + " slots: expected at least 1");
    if (std::uint64_t(slots) * layout.slotVoxels() > std::uint64_t(std::numeric_limits<int>::max()))
        throw InputError("brick pool of " + std::to_string(slots) + " slots of " +
                         std::to_string(layout.slotVoxels()) +
                         " voxels exceeds 2^31 - 1 voxels (the kernels index the pool with int)");
}

int poolSlots(const BrickLayout& layout, int pool_slots) {
    const int slots = pool_slots == 0 ? layout.count() : pool_slots;
    if (slots < layout.count())
        throw InputError("brick pool of " + std::to_string(slots) + " slots is smaller than the lattice's " +
                         std::to_string(layout.count()) + " bricks of " + std::to_string(layout.size()) +
                         "^3; the flat lattice's pool holds every brick (caches of fewer slots: createPool)");
    checkSlotIndexing(layout, slots);
    return slots;
}

std::uint64_t poolBytes(const BrickLayout& layout, int slots) {
    // voxels, plus one slot_periodic byte per slot
    return std::uint64_t(slots) * (std::uint64_t(layout.slotVoxels()) * kPoolBytesPerVoxel + 1);
}

void residentAll(const BrickLayout& layout, int slots, std::vector<int>& page_table, std::vector<int>& slot_brick) {
    page_table.resize(layout.count());
    slot_brick.assign(slots, -1);
    for (int b = 0; b < layout.count(); ++b) {
        page_table[b] = b;
        slot_brick[b] = b;
    }
}

HostBrickPool buildBrickPool(const HostLattice& lattice, int brick_size, int pool_slots, int threads) {
    HostBrickPool p;
    p.layout = brickLayout(lattice.dims, brick_size);
    p.slots = poolSlots(p.layout, pool_slots);
    residentAll(p.layout, p.slots, p.page_table, p.slot_brick);
    const std::size_t n = std::size_t(p.slots) * p.layout.slotVoxels();
    p.values.assign(n, 0.0f);
    p.gradients.assign(n, FV_GRADIENT_ZERO);
    p.periods.assign(n, 0);
    p.slot_periodic.assign(std::size_t(p.slots) + FV_BYTE_GATHER_PAD, 0);
    // plain ints: clang before 16 cannot capture structured bindings in the lambda below
    const int nx = lattice.dims[0], ny = lattice.dims[1], nz = lattice.dims[2];
    const int e = shared::fv_slot_edge(p.layout.shift);
    std::atomic<int> next{0};
    auto worker = [&] {
        for (int slot = next++; slot < p.slots; slot = next++) {
            const int brick = p.slot_brick[slot];
            if (brick < 0) continue;
            for (int lz = 0; lz < e; ++lz)
                for (int ly = 0; ly < e; ++ly)
                    shared::fv_brick_fill_row(lattice.values.data(), lattice.gradients.data(), lattice.periods.data(),
                                              nx, ny, nz, p.layout.shift, brick, slot, ly, lz, p.values.data(),
                                              p.gradients.data(), p.periods.data(), p.slot_periodic.data());
        }
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
    worker();
    for (auto& th : pool) th.join();
    return p;
}

shared::FvVolumeView brickedView(const HostBrickPool& pool, std::uint8_t* touched, unsigned* status) {
    shared::FvVolumeView v{};
    v.values = pool.values.data();
    v.gradients = pool.gradients.data();
    v.periods = pool.periods.data();
    v.slot_periodic = pool.slot_periodic.data();
    v.page_table = pool.page_table.data();
    v.touched = touched;
    v.status = status;
    v.dims_x = pool.layout.dims[0];
    v.dims_y = pool.layout.dims[1];
    v.dims_z = pool.layout.dims[2];
    v.brick_shift = pool.layout.shift;
    v.bricks_x = pool.layout.bricks[0];
    v.bricks_y = pool.layout.bricks[1];
    v.occupancy = nullptr;
    return v;
}

void checkProduction(const BrickLayout& layout, int slots, const std::vector<BrickPlacement>& placements,
                     int cell_shift) {
    if (cell_shift < 1 || cell_shift > layout.shift)
        throw RuntimeError("produceFractalBricks: cell shift " + std::to_string(cell_shift) + " outside [1, " +
                           std::to_string(layout.shift) + "]");
    for (const BrickPlacement& pl : placements)
        if (pl.brick < 0 || pl.brick >= layout.count() || pl.slot < 0 || pl.slot >= slots)
            throw RuntimeError("produceFractalBricks: brick " + std::to_string(pl.brick) + " in slot " +
                               std::to_string(pl.slot) + " is outside the pool");
}

std::string formatGiB(std::uint64_t bytes) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f GiB", bytes / double(1ull << 30));
    return buf;
}

void checkPoolIndexing(const std::array<int, 3>& dims, int brick_size) {
    const BrickLayout layout = brickLayout(dims, brick_size);
    try {
        poolSlots(layout, 0);
    } catch (const InputError& e) {
        throw InputError("lattice.dims " + std::to_string(dims[0]) + "x" + std::to_string(dims[1]) + "x" +
                         std::to_string(dims[2]) + " in bricks of " + std::to_string(brick_size) + ": " + e.what());
    }
}

void checkLatticeFitsMemory(const std::array<int, 3>& dims, std::uint64_t global_mem_bytes,
                            std::uint64_t max_alloc_bytes, const std::string& device_name, int brick_size) {
    const std::uint64_t voxels = std::uint64_t(dims[0]) * dims[1] * dims[2];
    const std::string what = "lattice.dims " + std::to_string(dims[0]) + "x" + std::to_string(dims[1]) + "x" +
                             std::to_string(dims[2]);
    const BrickLayout layout = brickLayout(dims, brick_size);
    checkPoolIndexing(dims, brick_size);  // first: the same on every machine
    const int slots = layout.count();
    const std::uint64_t pool_voxels = std::uint64_t(slots) * layout.slotVoxels();
    const std::uint64_t need = voxels * kBytesPerVoxel + poolBytes(layout, slots);
    // the largest single buffer: the flat gradients, or (small lattices in big bricks) the pool's values,
    // as large as its packed gradients
    const std::uint64_t gradient_buffer = voxels * sizeof(float4);
    const std::uint64_t pool_buffer = pool_voxels * sizeof(float);
    const bool pool_largest = pool_buffer > gradient_buffer;
    const std::uint64_t largest = pool_largest ? pool_buffer : gradient_buffer;
    if (need > global_mem_bytes)
        throw InputError(what + " needs " + formatGiB(need) + " of memory; " + device_name + " has " +
                         formatGiB(global_mem_bytes));
    if (largest > max_alloc_bytes)
        throw InputError(what + " (bricks of " + std::to_string(brick_size) + ") needs a " + formatGiB(largest) +
                         (pool_largest ? " brick pool buffer; " : " gradient buffer; ") + device_name +
                         " allows buffers up to " + formatGiB(max_alloc_bytes));
}

}  // namespace fracvol
