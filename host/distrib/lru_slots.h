#pragma once

#include <cstdint>
#include <vector>

namespace fracvol::distrib {

// Which bricks sit in a node's fixed number of cache slots, with least-recently-used replacement.
// Slots form an intrusive doubly linked list in recency order, so touch and insert are O(1); the
// only walk is past pinned bricks at the LRU end, bounded by the pinned count.
class LruSlots {
public:
    // Throws std::invalid_argument for brick_count < 0 or slots < 1.
    LruSlots(int brick_count, int slots);

    int slots() const { return static_cast<int>(brick_in_.size()); }
    int brickCount() const { return static_cast<int>(page_table_.size()); }
    int residentCount() const { return resident_; }

    // -1 when not resident. Bricks and slots out of range throw std::invalid_argument.
    int slotOf(int brick) const;
    // -1 when free.
    int brickIn(int slot) const;
    bool isPinned(int brick) const;

    // The brick becomes most recently used. Throws std::logic_error when it is not resident.
    void touch(int brick);

    struct Placement {
        int slot;
        int evicted;  // the brick that was in the slot, -1 when the slot was free
    };
    // Takes the lowest free slot, else the least recently used slot whose brick is not pinned; the
    // inserted brick is most recently used. Throws std::logic_error when the brick is already
    // resident or every slot holds a pinned brick (nothing changes then).
    Placement insert(int brick);

    // Pinned bricks are never evicted: a tile's working set must stay while the tile renders.
    // Throws std::logic_error when the brick is not resident.
    void pin(int brick);
    void unpinAll();

    // brick -> slot or -1, brickCount() entries: the caller uploads this exact vector to the device.
    const std::vector<int>& pageTable() const { return page_table_; }

    std::uint64_t insertions() const { return insertions_; }
    std::uint64_t evictions() const { return evictions_; }

private:
    void checkBrick(int brick) const;
    void unlink(int slot);
    void pushMostRecent(int slot);

    std::vector<int> page_table_;
    std::vector<int> brick_in_;
    // Recency list over occupied slots: head_ is least recently used, tail_ most; -1 ends it.
    std::vector<int> prev_;
    std::vector<int> next_;
    int head_ = -1;
    int tail_ = -1;
    // Slots are never freed, so the free ones are exactly resident_..slots()-1 and the lowest free
    // slot is resident_.
    int resident_ = 0;
    std::vector<unsigned char> pinned_;  // per brick
    std::vector<int> pinned_list_;       // so unpinAll costs the pinned count, not brickCount()
    std::uint64_t insertions_ = 0;
    std::uint64_t evictions_ = 0;
};

}  // namespace fracvol::distrib
