#pragma once
// Bricks evicted from the device pool, kept in host memory within a byte budget, the least
// recently used dropped first (docs/lod.md, "Memory"): the level between the pool and the store,
// so that a view whose bricks outgrow the pool copies them back instead of making them again
// (double bricks of a deep zoom take milliseconds each to make, a copy microseconds). What is
// left of --host-cache-mb after the pool (on a CPU device), the scratch and the frame's page
// table is its budget.
#include <cstdint>
#include <list>
#include <optional>
#include <unordered_map>
#include <vector>

#include "host/lod/pyramid.h"

namespace fracvol::lod {

class HostBrickCache {
public:
    // Every entry holds `entry_bytes` (a slot's bytes and its occupancy masks).
    explicit HostBrickCache(std::size_t entry_bytes = 0) : entry_bytes_(entry_bytes) {}

    // Bytes the cache may hold, entries' bookkeeping included; entries beyond it are dropped.
    void setCapacity(std::uint64_t bytes);
    std::uint64_t capacity() const { return capacity_; }
    std::uint64_t bytes() const { return std::uint64_t(map_.size()) * costPerEntry(); }
    std::size_t size() const { return map_.size(); }
    // Whether one more entry would fit the budget at all.
    bool enabled() const { return capacity_ >= costPerEntry(); }

    // A copy of `key`'s bytes (entry_bytes of them), as the most recently used entry; the least
    // recently used make room. Nothing when the cache is not enabled.
    void put(const BrickKey& key, std::vector<std::uint8_t> bytes);
    // `key`'s bytes, taken out of the cache (they go back to the pool), when it holds them.
    std::optional<std::vector<std::uint8_t>> take(const BrickKey& key);

private:
    std::uint64_t costPerEntry() const { return entry_bytes_ + 128; }  // the bytes, list and map nodes
    void trim();

    struct Entry {
        BrickKey key;
        std::vector<std::uint8_t> bytes;
    };
    std::size_t entry_bytes_;
    std::uint64_t capacity_ = 0;
    std::list<Entry> lru_;  // front: most recently used
    std::unordered_map<BrickKey, std::list<Entry>::iterator, BrickKeyHash> map_;
};

}  // namespace fracvol::lod
