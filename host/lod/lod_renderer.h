#pragma once
// Multi-resolution rendering of the fractal (docs/lod.md): frames drawn from bricks of every
// level, made on demand when a tile's rays miss them, kept in a device pool of a fixed budget
// (least recently used replaced) and, with a store, on disk for later frames and runs.
//
// The whole frame as one tile first, tile by tile when its bricks do not fit the pool. Per tile:
// render; pixels whose rays met only resident bricks are final; the bricks the others missed are
// copied back from the host cache, read from the store or made, pinned with the bricks the
// tile's rays touched, and the unfinished pixels' rays go on from where they stopped, until none
// is left. When the requests would not fit the pool, pins are reset each pass to what it sampled,
// so that only bricks the final image samples are kept. The image is therefore the same for every
// budget that holds one tile's bricks, and for every order bricks arrive in; below that, an
// InputError names the budget.
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <optional>
#include <unordered_set>

#include "host/image/image.h"
#include "host/lod/brick_cache.h"
#include "host/lod/brick_store.h"
#include "host/lod/file_levels.h"
#include "host/lod/fractal_lod_source.h"
#include "host/lod/host_brick_cache.h"
#include "host/lod/lod_frame.h"
#include "host/lod/pyramid.h"
#include "host/render/lod_device.h"

namespace fracvol::lod {

struct LodOptions {
    std::uint64_t cache_bytes = std::uint64_t(1) << 30;  // the device pool
    // host memory for the render's data: the page tables, the production scratch and, on a device
    // whose buffers are host memory (a CPU), the pool; 0: cache_bytes + kDefaultHostExtra
    std::uint64_t host_bytes = 0;
    int tile = 32;                                         // tile edge, pixels
    int probe_misses = 1;  // misses a ray of a first pass goes past (1: it stops at its first; docs/lod.md)
    BrickStore* store = nullptr;                          // optional
    int threads = 0;                                       // host threads filtering a file's levels; 0: one per core
    bool prove_empty = true;  // pass over bricks the source proves empty instead of making them (tests: off)
    // cast the whole frame as one tile while its bricks fit the pool, tiles of `tile` after that
    // (tests: off, to exercise the tiles)
    bool whole_frame_first = true;
};

// The volume of a scene whose volume.source is file, as read (host/volume/volume_scene.h).
struct LodFileVolume {
    std::shared_ptr<const volume::Volume> volume;
    volume::ValueWindow window;
};

struct LodFrameStats {
    std::uint64_t bricks_used = 0;      // distinct bricks sampled by the frame
    std::uint64_t bricks_reused = 0;    // of those, resident when the frame began
    std::uint64_t produced = 0;         // made by the kernels
    std::uint64_t from_store = 0;       // read from the store
    std::uint64_t from_host = 0;        // copied back from the host cache of evicted bricks
    std::uint64_t evictions = 0;
    std::uint64_t passes = 0;           // tile passes
    std::uint64_t samples = 0, skipped = 0;
    std::uint64_t iterations = 0;       // quaternion iterations of the bricks made
    std::uint64_t double_bricks = 0;    // made in double
    std::uint64_t proved_empty = 0;     // missed bricks proved empty, not made (host/lod/empty_bricks.h)
    double produce_seconds = 0, store_seconds = 0, render_seconds = 0, seconds = 0;
};

class LodRenderer {
public:
    // `scene`'s fractal or `file` (for volume.source file: the scene's lattice is then the
    // file's), lattice (dims: the level-0 size) and transfer function fix the bricks; the camera
    // may change from frame to frame. InputError for settings it cannot render.
    LodRenderer(LodDevice& device, const Scene& scene, const LodOptions& options, const LodFileVolume* file = nullptr);

    // One frame with `camera` (the scene's other settings as at construction).
    Image render(const CameraSettings& camera, LodFrameStats* stats = nullptr,
                 const std::function<void(double)>& progress = {});

    const Pyramid& pyramid() const { return pyramid_; }
    int slots() const { return cache_.slots(); }
    std::size_t payloadBytes() const { return device_.slotBytes() + 128 * sizeof(float); }
    // What the store's bricks of the fractal depend on (fractalStoreKey).
    static std::string storeKey(const Scene& scene, bool device_has_double) {
        return fractalStoreKey(scene, device_has_double);
    }
    // The job that makes `key` of the fractal (tests compare bricks of both devices).
    LodBrickJob jobFor(const BrickKey& key, int slot) const {
        return fractalJob(scene_, pyramid_, fractalParams64(scene_.fractal), device_.supportsDouble(), key, slot);
    }
    // The file's levels, filtered when the renderer was made (null for the fractal).
    const FileLevels* fileLevels() const { return file_levels_.get(); }
    const HostBrickCache& hostCache() const { return host_cache_; }

private:
    bool provedEmpty(const BrickKey& key);
    // A proved-empty brick is mostly one of a row of empty space that rays would cross one miss a
    // pass: the aligned block of 8^3 (else 4^3, 2^3) bricks around `key`, proved empty at once,
    // spares its neighbours' passes. Marks the block's window entries that are not resident.
    void markEmptyBlock(const LodFrame& frame, const BrickKey& key, LodFrameStats& st);
    // The entries of bricks [first, last] of `level` in the frame's window that are not resident
    // become FV_LOD_EMPTY_BRICK; returns how many.
    std::uint64_t markEmpty(const LodFrame& frame, int level, const Dims64& first, const Dims64& last);
    void obtain(const std::vector<BrickKey>& keys, const std::vector<int>& slots, LodFrameStats& st);
    // Renders the tile's pixels until all are final; true. `give_up_when_full`: false instead of
    // the budget's InputError when its bricks cannot be held at once.
    bool renderTileFully(const LodFrame& frame, int x0, int y0, int w, int h, Image& image,
                         std::unordered_set<BrickKey, BrickKeyHash>& used, LodFrameStats& st, bool give_up_when_full);

    LodDevice& device_;
    Scene scene_;
    LodOptions options_;
    Pyramid pyramid_;
    BrickCache cache_;
    std::vector<FvLutEntry> lut_;
    std::vector<float4> palette_;
    std::function<bool(float, float)> cell_empty_;
    std::shared_ptr<const FileLevels> file_levels_;
    std::unique_ptr<LodSource> source_;
    // bricks proved empty, kept so that later frames need not prove them again (at most kEmptyMemo)
    std::unordered_set<BrickKey, BrickKeyHash> empty_memo_;
    // blocks of bricks proved empty (markEmptyBlock), by edge 2, 4, 8: the key of their first brick
    std::array<std::unordered_set<BrickKey, BrickKeyHash>, 3> empty_blocks_;
    HostBrickCache host_cache_;
    std::vector<std::array<std::uint32_t, 2>> slot_masks_;  // each slot's occupancy masks, as set on the device
    std::vector<int> table_;  // the frame's page table, host copy
    std::vector<int> dirty_;  // entries changed since the last upload
    bool whole_table_dirty_ = true;
    const LodFrame* frame_ = nullptr;
};

// What the host budget adds to the pool when not given.
constexpr std::uint64_t kDefaultHostExtra = std::uint64_t(256) << 20;
// The production scratch of one batch (kLodBatchBricks apron blocks) and the frame's small buffers.
constexpr std::uint64_t kScratchBytes = std::uint64_t(32) << 20;

// The pool slots a budget buys for bricks of `brick_size` (each slot, its masks and flags).
int slotsForBudget(std::uint64_t bytes, int brick_size);
std::uint64_t bytesPerSlot(int brick_size);

}  // namespace fracvol::lod
