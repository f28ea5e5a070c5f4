#pragma once
// Which bricks of a multi-resolution volume sit in a device pool's slots, least recently used
// replaced first, keyed by brick id (host/lod/pyramid.h) rather than by a dense index, since the
// volume may have more bricks than an int counts. Pinned slots hold a tile's working set while
// it renders and are never replaced.
#include <cstdint>
#include <optional>
#include <unordered_map>
#include <vector>

#include "host/lod/pyramid.h"

namespace fracvol::lod {

class BrickCache {
public:
    // Throws std::invalid_argument for slots < 1.
    explicit BrickCache(int slots);

    int slots() const { return int(entries_.size()); }
    int resident() const { return int(map_.size()); }
    int pinned() const { return pinned_; }

    int slotOf(const BrickKey& key) const;  // -1 when not resident
    std::optional<BrickKey> keyIn(int slot) const;

    void touch(int slot);  // most recently used
    struct Placement {
        int slot = -1;
        std::optional<BrickKey> evicted;
    };
    // A free slot, else the least recently used unpinned one. Throws std::logic_error when the key
    // is resident already or every slot is pinned.
    Placement insert(const BrickKey& key);
    void pin(int slot);
    void unpinAll();

    std::uint64_t insertions() const { return insertions_; }
    std::uint64_t evictions() const { return evictions_; }

private:
    void unlink(int slot);
    void pushBack(int slot);

    struct Entry {
        BrickKey key;
        bool used = false;
        bool pinned = false;
        int prev = -1, next = -1;
    };
    std::vector<Entry> entries_;
    std::unordered_map<BrickKey, int, BrickKeyHash> map_;
    std::vector<int> free_;       // free slots, highest first (so the lowest is taken first)
    std::vector<int> pin_list_;
    int head_ = -1, tail_ = -1;  // least and most recently used
    int pinned_ = 0;
    std::uint64_t insertions_ = 0, evictions_ = 0;
};

}  // namespace fracvol::lod
