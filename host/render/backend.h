#pragma once
// A render backend owns one lattice (values, precomputed gradients, periods)
// and renders frames of it. Two exist: OpenCL (the product) and the C++ twin
// (host/reference), which runs the same shared math and is what tests trust.
#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "host/image/image.h"
#include "host/render/frame_params.h"
#include "host/render/macro_grid.h"
#include "host/render/tiles.h"

namespace fracvol {

struct LatticeStats {
    std::uint64_t voxels = 0;
    std::uint64_t iterations = 0;  // useful quaternion iterations (until escape, or max_iterations)
    double seconds = 0;            // field generation, kernel time
    double gradient_seconds = 0;
    double brick_seconds = 0;      // building the brick pool from the flat lattice
};

struct FrameStats {
    std::uint64_t rays = 0;
    std::uint64_t samples = 0;          // samples classified
    std::uint64_t samples_skipped = 0;  // samples passed over in empty macro cells
    std::uint64_t cells_visited = 0;    // macro-cell lookups along rays
    double seconds = 0;                 // the ray-casting kernel(s)
    double skip_setup_seconds = 0;      // macro min/max (when the lattice or cell size changed) + occupancy
    std::uint64_t bricks = 0;           // resident bricks (all of them for now)
    std::uint64_t bricks_touched = 0;   // distinct bricks sampled at least once
};

// A lattice on the host: used to hand synthetic volumes to a backend and to
// read a generated one back in tests.
struct HostLattice {
    std::array<int, 3> dims{0, 0, 0};
    std::vector<float> values;         // x fastest
    std::vector<std::uint8_t> periods; // same size as values
    std::vector<float4> gradients;     // filled by the backend
};

struct BrickLayout;  // host/render/brick_pool.h

// A brick (its linear index, kernels/shared/brick.h) to be put in a slot of a pool.
struct BrickPlacement {
    int brick = 0;
    int slot = 0;
};

// What producing a batch of bricks did.
struct ProducedBricks {
    std::uint64_t iterations = 0;  // useful quaternion iterations, apron blocks included
    std::vector<std::uint64_t> brick_iterations;  // the same per placement
    double seconds = 0;            // the production kernels (or the twin's loops)
    // per placement, the cells of 1 << cell_shift voxels it owns (BrickCells), min and max each,
    // x fastest; +inf / -inf for cells past the lattice's last
    std::vector<float> cell_minmax;
};

// One rendered tile: its counts (deterministic: the same whatever renders it) and the bricks its
// rays sampled.
struct TileCounts {
    std::uint64_t samples = 0;
    std::uint64_t skipped = 0;
    std::uint64_t cells = 0;
    double seconds = 0;        // the kernel (or the twin's loop), wall time
    std::vector<int> touched;  // brick indices, ascending
};

// Called after each finished tile with the fraction of the frame done.
using ProgressFn = std::function<void(double fraction)>;

// Bytes of device memory a lattice of `voxels` voxels needs (value, gradient, period).
constexpr std::uint64_t kBytesPerVoxel = sizeof(float) + sizeof(float4) + 1;
// ... and per voxel of the brick pool (value, packed gradient, period).
constexpr std::uint64_t kPoolBytesPerVoxel = sizeof(float) + sizeof(std::uint32_t) + 1;

class RenderBackend {
public:
    virtual ~RenderBackend() = default;
    virtual std::string name() const = 0;
    virtual std::string deviceName() const = 0;
    // Which ISA branches the kernels took ("avx512", "avx2", "portable"; the
    // twin says "reference"). May build a tiny probe program on first use.
    virtual std::string kernelPath() = 0;
    // Seconds spent building kernel programs so far (0 for the twin). PoCL
    // also generates each kernel's code at its first launch; that time falls
    // into the kernel's own figure.
    virtual double kernelBuildSeconds() const { return 0; }

    // Throws InputError when a lattice of these dimensions cannot be held
    // (device memory for OpenCL, host memory for the twin); allocates nothing.
    virtual void checkLatticeFits(const std::array<int, 3>& dims) const = 0;

    // Brick size B (a power of two in [2, 64]) and pool slots (0: one per
    // brick; fewer is refused for now) of the sampled lattice; InputError for
    // bad values. Takes effect now for a lattice already held, else at the next.
    virtual void configureBricks(int brick_size, int pool_slots = 0) = 0;

    // Computes the fractal field and its gradients into the backend's lattice.
    virtual LatticeStats generateFractal(const FvFractalParams& params, const ProgressFn& progress = {}) = 0;
    // Takes a lattice made elsewhere (tests, later: scanner volumes); computes its gradients.
    virtual void setLattice(const HostLattice& lattice) = 0;
    // Copies the backend's lattice (with gradients) to the host.
    virtual HostLattice readLattice() = 0;

    // The fractal at arbitrary slice points (xyz used): per-point field values, periods, iterations.
    struct PointResults {
        std::vector<float> values;
        std::vector<int> periods;
        std::vector<int> iterations;
    };
    virtual PointResults evaluateFractal(const FvFractalParams& params, const std::vector<float4>& points) = 0;

    // The brick edge B configureBricks set.
    virtual int brickSize() const = 0;
    // Memory the backend's pools live in: all of it, and the largest single buffer.
    struct Memory {
        std::uint64_t total_bytes = 0;
        std::uint64_t max_buffer_bytes = 0;
        std::string where;  // "device NAME", "the host (half of its memory)"
    };
    virtual Memory memory() const = 0;

    // --- bricks by id, in pools of slots (host/render/brick_cache.h decides what goes where) ---
    // A new pool of `slots` slots for bricks of `layout`; returns its id. Pool 0 is the one built
    // from the flat lattice (generateFractal, setLattice): every brick, brick i in slot i.
    virtual int createPool(const BrickLayout& layout, int slots) = 0;
    // The fractal's bricks made directly into their slots, apron and gradients included
    // (kernels/shared/brick_source.h), with the min/max of their cells of 1 << cell_shift voxels
    // (cell_shift <= the brick shift).
    virtual ProducedBricks produceFractalBricks(const FvFractalParams& params, int pool,
                                                const std::vector<BrickPlacement>& placements, int cell_shift) = 0;
    // Frees a pool createPool made; its id is not reused.
    virtual void releasePool(int pool) = 0;
    // A brick's slot copied to a slot of another pool (a brick migrating between nodes).
    virtual void copyBrick(int from_pool, int from_slot, int to_pool, int to_slot) = 0;
    // A brick's slot as bytes, for a message to another process (readBrickInto), and back: its values (float), packed
    // gradients (uint32), periods (uint8), one per slot voxel, then its periodic flag (one byte);
    // slotVoxels() x kPoolBytesPerVoxel + 1 in all. readBrick does not wait for tiles being
    // rendered (they only read pools), only for a writeBrick to the same slot. writeBrick takes the
    // brick from `offset` on in `bytes` (a message, its header first) and returns at once, the
    // write ordered after the tiles enqueued before it and before those after.
    // Into `out` (slotVoxels() x kPoolBytesPerVoxel + 1 bytes).
    virtual void readBrickInto(int pool, int slot, std::uint8_t* out) = 0;
    virtual void writeBrick(int pool, int slot, std::vector<std::uint8_t> bytes, std::size_t offset = 0) = 0;
    // The min/max grid of the flat lattice (pool 0's bricks), for render().
    virtual MacroGrid& latticeMacroGrid(int shift) = 0;

    // Builds the kernel programs the fractal's bricks and a frame of these params need, so that
    // their build time is set-up, not production or frame time (nothing for the twin).
    virtual void prepareKernels(const FvRenderParams& params) {}

    // --- a frame in tiles ---
    // Uploads what every tile of the frame reads (params, LUT, palette, skipping tables) and makes
    // the frame's image buffers.
    virtual void beginFrame(const FvRenderParams& params, const std::vector<FvLutEntry>& lut,
                            const std::vector<float4>& palette, const FrameSkipping& skipping) = 0;
    // Renders one tile from the bricks of `pool` that page_table (brick -> slot, -1: not resident)
    // names, without waiting for it: tiles are rendered in the order they are enqueued, each from
    // the pool as it is when the tile's turn comes (a later produceFractalBricks or copyBrick waits
    // for it), and their counts are taken in the same order (takeTile). record_touched: the tile's
    // own touched bricks in TileCounts::touched (it then waits; for tests). All tiles of a frame
    // read pools of one layout. The caller makes every brick the tile needs resident first
    // (tileBricks); a ray that meets one that is not is reported by finishFrame.
    virtual void enqueueTile(const Tile& tile, int pool, const std::vector<int>& page_table,
                             bool record_touched = false) = 0;
    // The counts of the oldest tile enqueued and not yet taken, once it is rendered.
    virtual TileCounts takeTile() = 0;
    // Whether takeTile would return without waiting (true with no tile pending), so that a caller
    // with messages to answer (an MPI rank) can answer them while the device renders.
    virtual bool tileReady() { return true; }
    // enqueueTile with its touched bricks recorded, then takeTile.
    TileCounts renderTile(const Tile& tile, int pool, const std::vector<int>& page_table) {
        enqueueTile(tile, pool, page_table, true);
        return takeTile();
    }
    // The frame's image, once its tiles are rendered and taken; returns the number of distinct
    // bricks its rays sampled, and (touched not null) a flag per brick for whether one did.
    // RuntimeError when a ray met a brick that was not resident.
    virtual std::uint64_t finishFrame(Image& out, std::vector<std::uint8_t>* touched = nullptr) = 0;

    // A whole frame of the lattice in pool 0, in tiles: beginFrame, renderTile for each, finishFrame.
    FrameStats render(const FvRenderParams& params, const std::vector<FvLutEntry>& lut,
                      const std::vector<float4>& palette, Image& out, const ProgressFn& progress);
};

}  // namespace fracvol
