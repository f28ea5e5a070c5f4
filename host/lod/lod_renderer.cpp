#include "host/lod/lod_renderer.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <sstream>

#include "host/common/error.h"
#include "host/render/macro_grid.h"
#include "host/scene/scene_json.h"
#include "kernels/shared/lod.h"

namespace fracvol::lod {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Bricks proved empty that are remembered (about 64 bytes each, within kScratchBytes' share).
constexpr std::size_t kEmptyMemo = std::size_t(1) << 18;

std::string formatMiB(std::uint64_t bytes) {
    std::ostringstream s;
    s.precision(1);
    s << std::fixed << double(bytes) / (1024.0 * 1024.0) << " MiB";
    return s.str();
}

}  // namespace

std::uint64_t bytesPerSlot(int brick_size) {
    const std::uint64_t e = std::uint64_t(brick_size) + 1;
    return e * e * e * 9 + 8 + 1;  // values, packed gradients, periods; masks; touched flag
}

int slotsForBudget(std::uint64_t bytes, int brick_size) {
    return int(std::min<std::uint64_t>(bytes / bytesPerSlot(brick_size), std::uint64_t(1) << 30));
}

LodRenderer::LodRenderer(LodDevice& device, const Scene& scene, const LodOptions& options, const LodFileVolume* file)
    : device_(device), scene_(scene), options_(options),
      pyramid_(makePyramid({scene.lattice.dims[0], scene.lattice.dims[1], scene.lattice.dims[2]},
                           scene.lattice.brick_size)),
      cache_(std::max(1, slotsForBudget(options.cache_bytes, scene.lattice.brick_size))) {
    const int B = scene.lattice.brick_size;
    if (B < 4)
        throw InputError("lattice.brick_size " + std::to_string(B) +
                         ": the multi-resolution renderer needs bricks of at least 4 cells (4^3 occupancy cells each)");
    if (scene.render.mode != RenderMode::Composite || scene.render.order != CompositeOrder::FrontToBack)
        throw InputError("render.lod: the multi-resolution renderer composites front to back only "
                         "(render.mode = composite, render.order = front-to-back)");
    if (scene.volume.source == VolumeSource::File && !(file && file->volume))
        throw std::logic_error("LodRenderer: a file volume's scene without its volume");
    if (slotsForBudget(options.cache_bytes, B) < 1)
        throw InputError("--cache-mb: " + formatMiB(options.cache_bytes) + " holds no brick of " + std::to_string(B) +
                         "^3 cells (" + formatMiB(bytesPerSlot(B)) + " each)");
    if (options.cache_bytes > device.memoryBytes())
        throw InputError("--cache-mb: " + formatMiB(options.cache_bytes) + " is more than device " +
                         device.deviceName() + " has (" + formatMiB(device.memoryBytes()) + ")");
    if (options_.host_bytes == 0) options_.host_bytes = options.cache_bytes + kDefaultHostExtra;
    const std::uint64_t pool_on_host = device.buffersInHostMemory() ? options.cache_bytes : 0;
    if (pool_on_host + kScratchBytes > options_.host_bytes)
        throw InputError("--host-cache-mb: " + formatMiB(options_.host_bytes) + " cannot hold the brick pool of " +
                         "--cache-mb (" + formatMiB(options.cache_bytes) + ", in host memory on " +
                         device.deviceName() + ") and " + formatMiB(kScratchBytes) +
                         " of production scratch: raise --host-cache-mb to at least " +
                         std::to_string(((pool_on_host + kScratchBytes) >> 20) + 1) + " or lower --cache-mb");
    if (scene.fractal.precision == FractalPrecision::Double && !device.supportsDouble())
        throw InputError("fractal.precision = double: device " + device.deviceName() +
                         " has no cl_khr_fp64; choose another device or fractal.precision = float");
    lut_ = bakeTransferFunction(scene.transfer);
    palette_ = periodPalette(scene.transfer);
    cell_empty_ = cellEmptinessTest(lut_, makeRenderParams(scene));
    if (scene.volume.source == VolumeSource::File) {
        // the volume as read and its filtered levels live on the host beside the pool
        const std::uint64_t level_bytes = FileLevels::bytesFor(pyramid_) + file->volume->voxels.size();
        if (pool_on_host + kScratchBytes + level_bytes > options_.host_bytes)
            throw InputError("--host-cache-mb: " + formatMiB(options_.host_bytes) + " cannot hold the volume and its " +
                             std::to_string(pyramid_.levels - 1) + " filtered levels (" + formatMiB(level_bytes) +
                             ") beside the pool and the scratch: raise --host-cache-mb to at least " +
                             std::to_string(((pool_on_host + kScratchBytes + level_bytes) >> 20) + 1));
        file_levels_ = std::make_shared<const FileLevels>(file->volume, file->window, pyramid_, options_.threads);
        source_ = std::make_unique<FileLodSource>(file_levels_, cell_empty_);
    } else {
        source_ = std::make_unique<FractalLodSource>(scene, pyramid_, device.supportsDouble(),
                                                     lowestVisibleValue(cell_empty_));
    }
    device_.createPool(pyramid_.shift, cache_.slots());
    device_.prepare();
    slot_masks_.assign(std::size_t(cache_.slots()), {0u, 0u});
    host_cache_ = HostBrickCache(device_.slotBytes() + 8);  // the slot and its masks; the brick size is set now
}

bool LodRenderer::provedEmpty(const BrickKey& key) {
    if (!options_.prove_empty) return false;
    if (empty_memo_.count(key)) return true;
    if (!source_->provedEmpty(key)) return false;
    if (empty_memo_.size() >= kEmptyMemo) empty_memo_.clear();
    empty_memo_.insert(key);
    return true;
}

void LodRenderer::obtain(const std::vector<BrickKey>& keys, const std::vector<int>& slots, LodFrameStats& st) {
    const std::size_t slot_bytes = device_.slotBytes(), payload = payloadBytes();
    std::vector<BrickKey> to_make;
    std::vector<int> make_slots;
    std::vector<int> mask_slots;
    std::vector<std::uint32_t> masks;
    auto setMasks = [&](int slot, const std::uint32_t* w) {
        mask_slots.push_back(slot);
        masks.push_back(w[0]);
        masks.push_back(w[1]);
        slot_masks_[std::size_t(slot)] = {w[0], w[1]};
    };
    auto addMask = [&](int slot, const float* minmax) {
        std::uint32_t w[2] = {0, 0};
        for (int c = 0; c < 64; ++c) {
            const float lo = minmax[2 * c], hi = minmax[2 * c + 1];
            if (lo > hi) continue;  // past the level's last cell: never sampled
            if (!cell_empty_(lo, hi)) w[c >> 5] |= 1u << (c & 31);
        }
        setMasks(slot, w);
    };
    for (std::size_t i = 0; i < keys.size(); ++i) {
        // the host copy of a brick evicted earlier: its slot bytes, then its masks
        if (std::optional<std::vector<std::uint8_t>> bytes = host_cache_.take(keys[i])) {
            const auto t0 = Clock::now();
            device_.writeSlot(slots[i], bytes->data());
            std::uint32_t w[2];
            std::memcpy(w, bytes->data() + slot_bytes, sizeof(w));
            setMasks(slots[i], w);
            st.store_seconds += since(t0);
            ++st.from_host;
            continue;
        }
        if (options_.store) {
            const auto t0 = Clock::now();
            std::optional<std::vector<std::uint8_t>> bytes = options_.store->read(keys[i], payload);
            st.store_seconds += since(t0);
            if (bytes) {
                device_.writeSlot(slots[i], bytes->data());
                // the min/max follow the slot's odd number of bytes: copied out, not read in place
                std::array<float, 128> minmax;
                std::memcpy(minmax.data(), bytes->data() + slot_bytes, sizeof(minmax));
                addMask(slots[i], minmax.data());
                ++st.from_store;
                continue;
            }
        }
        to_make.push_back(keys[i]);
        make_slots.push_back(slots[i]);
    }
    // in batches, so that the apron blocks of a pass that misses thousands of bricks stay small
    for (std::size_t first = 0; first < to_make.size(); first += kLodBatchBricks) {
        const std::size_t count = std::min(kLodBatchBricks, to_make.size() - first);
        const std::vector<BrickKey> batch(to_make.begin() + std::ptrdiff_t(first),
                                          to_make.begin() + std::ptrdiff_t(first + count));
        const std::vector<int> batch_slots(make_slots.begin() + std::ptrdiff_t(first),
                                           make_slots.begin() + std::ptrdiff_t(first + count));
        const LodMade made = source_->make(device_, batch, batch_slots);
        const LodProduced& p = made.produced;
        st.produce_seconds += p.seconds;
        st.iterations += p.iterations;
        st.produced += batch.size();
        st.double_bricks += made.double_bricks;
        for (std::size_t j = 0; j < batch.size(); ++j) addMask(batch_slots[j], p.cell_minmax.data() + 128 * j);
        if (options_.store) {
            const auto t0 = Clock::now();
            std::vector<std::uint8_t> bytes(payload);
            for (std::size_t j = 0; j < batch.size(); ++j) {
                device_.readSlot(batch_slots[j], bytes.data());
                std::memcpy(bytes.data() + slot_bytes, p.cell_minmax.data() + 128 * j, 128 * sizeof(float));
                options_.store->write(batch[j], bytes.data(), bytes.size());
            }
            st.store_seconds += since(t0);
        }
    }
    device_.setCellMasks(mask_slots, masks);
}

std::uint64_t LodRenderer::markEmpty(const LodFrame& frame, int level, const Dims64& first, const Dims64& last) {
    if (level < 0 || level >= int(frame.windows.size())) return 0;
    const LevelWindow& w = frame.windows[std::size_t(level)];
    Dims64 lo, hi;
    for (std::size_t a = 0; a < 3; ++a) {
        lo[a] = std::max(first[a], w.first[a]);
        hi[a] = std::min(last[a], w.first[a] + std::int64_t(w.size[a]) - 1);
        if (lo[a] > hi[a]) return 0;
    }
    std::uint64_t marked = 0;
    for (std::int64_t z = lo[2]; z <= hi[2]; ++z)
        for (std::int64_t y = lo[1]; y <= hi[1]; ++y)
            for (std::int64_t x = lo[0]; x <= hi[0]; ++x) {
                const std::size_t e = std::size_t(w.offset) +
                                      std::size_t((x - w.first[0]) +
                                                  std::int64_t(w.size[0]) * ((y - w.first[1]) +
                                                                             std::int64_t(w.size[1]) * (z - w.first[2])));
                if (table_[e] != -1) continue;  // resident or marked already
                table_[e] = FV_LOD_EMPTY_BRICK;
                dirty_.push_back(int(e));
                ++marked;
            }
    return marked;
}

void LodRenderer::markEmptyBlock(const LodFrame& frame, const BrickKey& key, LodFrameStats& st) {
    const Dims64 n = pyramid_.bricks(key.level);
    const std::int64_t at[3] = {key.x, key.y, key.z};
    for (std::size_t i = empty_blocks_.size(); i-- > 0;) {
        const std::int64_t edge = std::int64_t(2) << i;  // 8, 4, 2 (larger blocks cost more to mark than they save)
        Dims64 first, last;
        for (std::size_t a = 0; a < 3; ++a) {
            first[a] = at[a] / edge * edge;
            last[a] = std::min(first[a] + edge - 1, n[a] - 1);
        }
        const BrickKey block{key.level, first[0], first[1], first[2]};
        if (!empty_blocks_[i].count(block)) {
            if (!source_->provedEmptyBlock(key.level, first, last)) continue;
            std::size_t memo = empty_memo_.size();
            for (const auto& b : empty_blocks_) memo += b.size();
            if (memo >= kEmptyMemo)
                for (auto& b : empty_blocks_) b.clear();
            empty_blocks_[i].insert(block);
        }
        st.proved_empty += markEmpty(frame, key.level, first, last);
        return;
    }
}

bool LodRenderer::renderTileFully(const LodFrame& frame, int x0, int y0, int w, int h, Image& image,
                                  std::unordered_set<BrickKey, BrickKeyHash>& used, LodFrameStats& st,
                                  bool give_up_when_full) {
    // the first pass takes the tile, later ones only its unfinished pixels (x | y << 16)
    std::vector<std::uint32_t> unfinished;
    std::vector<FvLodResume> states;  // each unfinished pixel's ray where it first missed
    bool exact = false;  // passes stop at a ray's first miss
    cache_.unpinAll();
    while (true) {
        FvLodParams q = frame.lod;
        q.tile_x = x0;
        q.tile_y = y0;
        q.tile_w = w;
        q.tile_h = h;
        q.probe_misses = exact ? 1 : std::max(1, options_.probe_misses);
        q.miss_capacity = kLodMissCapacity;
        if (whole_table_dirty_) {
            device_.updatePageTable(table_, 0, table_.size());
            whole_table_dirty_ = false;
            dirty_.clear();
        } else if (!dirty_.empty()) {
            device_.updatePageEntries(table_, dirty_);
            dirty_.clear();
        }
        const bool first = unfinished.empty();
        const LodTilePass pass = device_.renderTile(q, unfinished, states);
        ++st.passes;
        st.render_seconds += pass.seconds;
        if (pass.status & FV_STATUS_LOD_OUTSIDE_WINDOW)
            throw RuntimeError("multi-resolution render: a sample fell outside its level's page-table window "
                               "(a bug: please report the scene)");
        // final pixels into the image, the others into the next pass's list
        std::vector<std::uint32_t> still;
        std::vector<FvLodResume> still_states;
        const std::size_t n = first ? std::size_t(w) * h : unfinished.size();
        for (std::size_t i = 0; i < n; ++i) {
            const std::uint32_t xy = first ? std::uint32_t(x0 + int(i % std::size_t(w))) |
                                                 std::uint32_t(y0 + int(i / std::size_t(w))) << 16
                                           : unfinished[i];
            if (pass.counts[3 * i + 2] != 0) {
                still.push_back(xy);
                still_states.push_back(pass.resume[i]);
                continue;
            }
            const std::size_t o = std::size_t(xy & 0xffffu) + std::size_t(image.width) * std::size_t(xy >> 16);
            const float4 c = pass.rgba[i];
            image.rgba[4 * o] = c.x;
            image.rgba[4 * o + 1] = c.y;
            image.rgba[4 * o + 2] = c.z;
            image.rgba[4 * o + 3] = c.w;
            st.samples += pass.counts[3 * i];
            st.skipped += pass.counts[3 * i + 1];
        }
        // the bricks this pass sampled stay; in exact mode they are exactly the final image's
        if (exact) cache_.unpinAll();
        for (std::size_t s = 0; s < pass.touched.size(); ++s) {
            if (!pass.touched[s]) continue;
            cache_.touch(int(s));
            cache_.pin(int(s));
            if (const auto key = cache_.keyIn(int(s))) used.insert(*key);
        }
        if (still.empty()) return true;  // every pixel final
        unfinished = std::move(still);
        states = std::move(still_states);
        if (pass.misses.empty())  // unfinished pixels always list what they missed
            throw RuntimeError("multi-resolution render: pixels unfinished without a brick missing (a bug: please "
                               "report the scene)");
        std::vector<char> empty(pass.misses.size());
        std::size_t need_slots = 0;
        for (std::size_t m = 0; m < pass.misses.size(); ++m) {
            empty[m] = provedEmpty(frame.keyOf(std::size_t(pass.misses[m])));
            if (!empty[m]) ++need_slots;
        }
        if (cache_.pinned() + int(need_slots) > cache_.slots()) {
            if (!exact) {
                exact = true;
                cache_.unpinAll();
                continue;
            }
            if (give_up_when_full) return false;
            const std::uint64_t need = std::uint64_t(cache_.pinned()) + need_slots;
            throw InputError("--cache-mb: the tile at pixel (" + std::to_string(x0) + ", " + std::to_string(y0) +
                             ") needs at least " + std::to_string(need) + " bricks at once, " +
                             formatMiB(need * bytesPerSlot(pyramid_.brickSize())) + ", and the budget holds " +
                             std::to_string(cache_.slots()) + " (" + formatMiB(options_.cache_bytes) +
                             "): raise --cache-mb to at least " +
                             std::to_string((need * bytesPerSlot(pyramid_.brickSize()) >> 20) + 1) +
                             " or use smaller tiles (--tile)");
        }
        std::vector<BrickKey> keys;
        std::vector<int> slots;
        for (std::size_t m = 0; m < pass.misses.size(); ++m) {
            const int entry = pass.misses[m];
            const BrickKey key = frame.keyOf(std::size_t(entry));
            if (empty[m]) {
                ++st.proved_empty;
                table_[std::size_t(entry)] = FV_LOD_EMPTY_BRICK;
                dirty_.push_back(int(std::size_t(entry)));
                markEmptyBlock(frame, key, st);
                continue;
            }
            const BrickCache::Placement p = cache_.insert(key);
            if (p.evicted) {
                ++st.evictions;
                if (host_cache_.enabled()) {
                    // kept on the host before the slot is made over
                    const auto t0 = Clock::now();
                    std::vector<std::uint8_t> bytes(device_.slotBytes() + 8);
                    device_.readSlot(p.slot, bytes.data());
                    std::memcpy(bytes.data() + device_.slotBytes(), slot_masks_[std::size_t(p.slot)].data(), 8);
                    host_cache_.put(*p.evicted, std::move(bytes));
                    st.store_seconds += since(t0);
                }
                if (const auto e = frame.entryOf(*p.evicted)) {
                    table_[*e] = -1;
                    dirty_.push_back(int(*e));
                }
            }
            cache_.pin(p.slot);
            table_[std::size_t(entry)] = p.slot;
            dirty_.push_back(int(std::size_t(entry)));
            keys.push_back(key);
            slots.push_back(p.slot);
        }
        obtain(keys, slots, st);
    }
}

Image LodRenderer::render(const CameraSettings& camera, LodFrameStats* stats,
                          const std::function<void(double)>& progress) {
    const auto t0 = Clock::now();
    Scene scene = scene_;
    scene.camera = camera;
    const LodFrame frame = makeLodFrame(scene, pyramid_);
    // the page table on the host, and on the device with its request flags
    const std::uint64_t table_bytes =
        std::uint64_t(frame.table_entries) * (device_.buffersInHostMemory() ? 12 : 4);
    const std::uint64_t pool_on_host = device_.buffersInHostMemory() ? options_.cache_bytes : 0;
    if (pool_on_host + kScratchBytes + table_bytes > options_.host_bytes)
        throw InputError("--host-cache-mb: this view's page table (" + std::to_string(frame.table_entries) +
                         " bricks in its levels' windows, " + formatMiB(table_bytes) + ") does not fit beside the pool in " +
                         formatMiB(options_.host_bytes) + ": raise --host-cache-mb to at least " +
                         std::to_string(((pool_on_host + kScratchBytes + table_bytes) >> 20) + 1) +
                         " or lower the image size");
    // what the budget leaves is the host cache's
    host_cache_.setCapacity(options_.host_bytes - (pool_on_host + kScratchBytes + table_bytes));
    LodFrameStats st;
    device_.beginFrame(frame.params, lut_, palette_, frame.levels, frame.table_entries);
    table_.assign(std::max<std::size_t>(1, frame.table_entries), -1);
    std::unordered_set<BrickKey, BrickKeyHash> resident_at_start, used;
    for (int s = 0; s < cache_.slots(); ++s) {
        const auto key = cache_.keyIn(s);
        if (!key) continue;
        resident_at_start.insert(*key);
        if (const auto e = frame.entryOf(*key)) table_[*e] = s;
    }
    for (const BrickKey& key : empty_memo_)
        if (const auto e = frame.entryOf(key)) table_[*e] = FV_LOD_EMPTY_BRICK;
    for (std::size_t i = 0; i < empty_blocks_.size(); ++i) {
        const std::int64_t edge = std::int64_t(2) << i;
        for (const BrickKey& b : empty_blocks_[i]) {
            const Dims64 n = pyramid_.bricks(b.level);
            markEmpty(frame, b.level, {b.x, b.y, b.z},
                      {std::min(b.x + edge - 1, n[0] - 1), std::min(b.y + edge - 1, n[1] - 1),
                       std::min(b.z + edge - 1, n[2] - 1)});
        }
    }
    dirty_.clear();  // the whole table goes up below
    whole_table_dirty_ = true;
    Image image;
    image.width = scene.render.width;
    image.height = scene.render.height;
    image.rgba.assign(4 * std::size_t(image.width) * image.height, 0.0f);
    image.depth.assign(std::size_t(image.width) * image.height, INFINITY);
    // the whole frame as one tile first: a handful of passes instead of a few per tile, and the
    // misses of all tiles made in one go; when its bricks do not fit the pool at once, tile by
    // tile (the pixels already final are cast again to the same bytes)
    if (!(options_.whole_frame_first && renderTileFully(frame, 0, 0, image.width, image.height, image, used, st, true))) {
        const int T = std::max(1, options_.tile);
        const int tiles_x = (image.width + T - 1) / T, tiles_y = (image.height + T - 1) / T;
        for (int ty = 0; ty < tiles_y; ++ty)
            for (int tx = 0; tx < tiles_x; ++tx) {
                const int x0 = tx * T, y0 = ty * T;
                renderTileFully(frame, x0, y0, std::min(T, image.width - x0), std::min(T, image.height - y0), image,
                                used, st, false);
                if (progress) progress(double(ty * tiles_x + tx + 1) / double(tiles_x * tiles_y));
            }
    } else if (progress) {
        progress(1.0);
    }
    cache_.unpinAll();
    st.bricks_used = used.size();
    for (const BrickKey& k : used)
        if (resident_at_start.count(k)) ++st.bricks_reused;
    st.seconds = since(t0);
    if (stats) *stats = st;
    return image;
}

}  // namespace fracvol::lod
