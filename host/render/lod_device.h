#pragma once
// One device's part of a multi-resolution render (docs/lod.md): a pool of brick slots, bricks of
// any level made into them by id, and tiles ray-cast from them with their misses reported. Two
// implementations run the same shared code (kernels/lod.cl, kernels/shared/lod*.h): OpenCL, and
// the C++ twin that tests compare it with. What is resident where is decided above, in
// host/lod/lod_renderer.h; nothing here knows brick ids.
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "host/render/frame_params.h"
#include "kernels/shared/fractal_fp64.h"
#include "kernels/shared/lod_bricks.h"

namespace fracvol {

using shared::FvLodLevel;
using shared::FvLodParams;
using shared::FvLodResume;

// One brick to make into a slot: kernels/shared/lod_bricks.h's job.
struct LodBrickJob {
    int slot = 0;
    bool f64 = false;                 // iterate in double (deep zoom)
    std::array<int, 6> bounds{};      // apron index lo x y z, hi x y z
    std::array<double, 6> reals{};    // slice position of apron voxel 0 (x y z), spacing (x y z)
};

// What making a batch of bricks did.
struct LodProduced {
    double seconds = 0;
    std::uint64_t iterations = 0;
    std::vector<float> cell_minmax;  // per job, 64 cells x (min, max), x fastest
};

// One pass over a tile.
struct LodTilePass {
    std::vector<float4> rgba;             // tile_w x tile_h (or the list's pixels), premultiplied
    std::vector<std::uint32_t> counts;    // 3 per pixel: samples, skipped, misses
    std::vector<int> misses;              // page-table entries first missed in this pass
    bool misses_truncated = false;        // more than the list holds: the pass is repeated
    std::vector<std::uint8_t> touched;    // per slot: sampled in this pass
    std::vector<FvLodResume> resume;      // per pixel with misses: its ray's state at the first one
    std::uint32_t status = 0;
    double seconds = 0;
};

// The double parameters of kernels/shared/fractal_fp64.h.
using FractalParams64 = std::array<double, FV_FRACTAL_F64_PARAMS>;

class LodDevice {
public:
    virtual ~LodDevice() = default;
    virtual std::string name() const = 0;
    virtual std::string deviceName() const = 0;
    // Whether bricks can be made in double (cl_khr_fp64; the twin always can).
    virtual bool supportsDouble() const = 0;
    // Bytes the device may hold in all, for a budget that asks for more.
    virtual std::uint64_t memoryBytes() const = 0;
    // Whether the device's buffers live in host memory (a CPU device, the twin): then the pool
    // counts against the host budget too.
    virtual bool buffersInHostMemory() const = 0;

    // Builds the kernel programs, so that their build is set-up time, not the first frame's.
    virtual void prepare() {}
    // A pool of `slots` slots of bricks of 1 << brick_shift cells (replacing any earlier one).
    virtual void createPool(int brick_shift, int slots) = 0;
    virtual LodProduced produce(const FvFractalParams& params, const FractalParams64& params64,
                                const std::vector<LodBrickJob>& jobs) = 0;
    // Bricks whose apron blocks the host filled (a file volume's levels): `apron_values` holds
    // one block of fv_apron_voxels floats per job, in the jobs' order, and the periods are 0.
    // Only the jobs' slots and bounds are read.
    virtual LodProduced produceFromAprons(const std::vector<LodBrickJob>& jobs,
                                          const std::vector<float>& apron_values) = 0;
    // A slot's occupancy masks (2 words, kernels/shared/lod.h), for the slots given.
    virtual void setCellMasks(const std::vector<int>& slots, const std::vector<std::uint32_t>& masks) = 0;
    // A slot as bytes (values, packed gradients, periods; slotBytes()) and back.
    std::size_t slotBytes() const;
    virtual void readSlot(int slot, std::uint8_t* out) = 0;
    virtual void writeSlot(int slot, const std::uint8_t* bytes) = 0;

    // What every tile of a frame reads; the page table starts all -1.
    virtual void beginFrame(const FvRenderParams& params, const std::vector<FvLutEntry>& lut,
                            const std::vector<float4>& palette, const std::vector<FvLodLevel>& levels,
                            std::size_t table_entries) = 0;
    // Entries [first, first + count) of the page table from `table` (the whole host copy).
    virtual void updatePageTable(const std::vector<int>& table, std::size_t first, std::size_t count) = 0;
    // The entries listed, from `table` (a pass changes a few of a table of millions).
    virtual void updatePageEntries(const std::vector<int>& table, const std::vector<int>& entries) = 0;
    // One pass over the tile that q names, or (pixels not empty) over those pixels (x | y << 16;
    // the pass's arrays then follow the list), each ray going on from `resume` (one per pixel of
    // the list; empty: from the eye); the requests it recorded are cleared afterwards.
    virtual LodTilePass renderTile(const FvLodParams& q, const std::vector<std::uint32_t>& pixels = {},
                                   const std::vector<FvLodResume>& resume = {}) = 0;

protected:
    // std::logic_error unless `resume` is empty or has one state per pixel.
    static void checkResume(std::size_t pixels, const std::vector<FvLodResume>& resume);
    // std::logic_error unless `apron_values` holds one apron block per job.
    void checkAprons(const std::vector<LodBrickJob>& jobs, const std::vector<float>& apron_values) const;
    int brick_shift_ = 5;
    int slots_ = 0;
};

// "opencl" (device as for cl_util::selectDevice) or "reference" (the twin).
std::unique_ptr<LodDevice> makeLodDevice(const std::string& backend, const std::string& device_selector,
                                         const std::string& extra_build_options = {});

// Entries the miss list holds per pass.
constexpr int kLodMissCapacity = 1 << 16;

}  // namespace fracvol
