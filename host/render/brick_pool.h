#pragma once
// Bricks on the host: layout of a lattice in bricks (kernels/shared/brick.h),
// the pool configuration, and a host-memory pool with its page table for the
// twin and the tests (the OpenCL backend builds the same pool on the device).
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "host/render/backend.h"
#include "kernels/shared/volume.h"

namespace fracvol {

// B = 32: fastest of 8/16/32/64 in bench/brick_bench (docs/volume.md).
constexpr int kDefaultBrickSize = 32;

// log2 of a brick size (a power of two in [2, 64]); InputError otherwise.
int brickShift(int brick_size);

struct BrickLayout {
    std::array<int, 3> dims{0, 0, 0};
    int shift = 0;
    std::array<int, 3> bricks{0, 0, 0};  // level-0 bricks per axis
    int count() const { return bricks[0] * bricks[1] * bricks[2]; }
    int size() const { return 1 << shift; }
    int slotVoxels() const { return shared::fv_slot_voxels(shift); }
};
BrickLayout brickLayout(const std::array<int, 3>& dims, int brick_size);

// The flat lattice's pool (pool 0 of a backend): pool_slots = 0, one slot per brick; fewer slots
// than bricks is refused (InputError), since it is built with every brick resident. Also refuses
// pools whose voxel count does not fit the kernels' int indexing (checkSlotIndexing).
int poolSlots(const BrickLayout& layout, int pool_slots);
// InputError for a pool of fewer than 1 slot, or one the kernels' int indexing cannot address.
void checkSlotIndexing(const BrickLayout& layout, int slots);

// Bytes of device memory the pool of `slots` slots takes (value, gradient,
// period per voxel; a periodic flag per slot).
std::uint64_t poolBytes(const BrickLayout& layout, int slots);

struct HostBrickPool {
    BrickLayout layout;
    int slots = 0;
    std::vector<float> values;
    std::vector<std::uint32_t> gradients;  // packed (fv_pack_gradient)
    std::vector<std::uint8_t> periods;
    std::vector<std::uint8_t> slot_periodic;  // per slot (FvVolumeView::slot_periodic), gather padding after
    std::vector<int> page_table;              // brick index -> slot, -1 = not resident
    std::vector<int> slot_brick;              // slot -> brick index, -1 = free
};

// Identity residency: brick i in slot i for every brick (the only kind for now).
void residentAll(const BrickLayout& layout, int slots, std::vector<int>& page_table, std::vector<int>& slot_brick);

// The pool of a lattice with gradients (HostLattice::gradients filled), built
// with the shared fv_brick_fill_row on `threads` host threads.
HostBrickPool buildBrickPool(const HostLattice& lattice, int brick_size, int pool_slots = 0, int threads = 1);

// A view of the pool with skipping off; touched (one byte per brick) and
// status may be null.
shared::FvVolumeView brickedView(const HostBrickPool& pool, std::uint8_t* touched = nullptr,
                                 unsigned* status = nullptr);

// RuntimeError for a production request a pool of `slots` slots of `layout` cannot take: a brick
// or slot out of range, or cells of 1 << cell_shift voxels not within [2, the brick size]
// (RenderBackend::produceFractalBricks, both backends).
void checkProduction(const BrickLayout& layout, int slots, const std::vector<BrickPlacement>& placements,
                     int cell_shift);

// "1.25 GiB", for messages about memory.
std::string formatGiB(std::uint64_t bytes);

// Throws InputError ("lattice.dims WxHxD in bricks of B: ...") when a pool holding every brick of
// the lattice would outgrow the kernels' int indexing (poolSlots): a limit of the program, the same
// on every machine.
void checkPoolIndexing(const std::array<int, 3>& dims, int brick_size);

// Throws InputError when a lattice of these dimensions, as flat staging
// arrays plus a pool of bricks of brick_size holding all of it, cannot fit in
// memory of `memory_bytes` with buffers of at most `max_buffer_bytes`. The
// pool's int indexing (poolSlots) is checked first, being the same on every
// machine; then the total, then the largest buffer (tests/memory_fit_test.cpp).
void checkLatticeFitsMemory(const std::array<int, 3>& dims, std::uint64_t memory_bytes, std::uint64_t max_buffer_bytes,
                            const std::string& where, int brick_size);

}  // namespace fracvol
