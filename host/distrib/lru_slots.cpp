#include "host/distrib/lru_slots.h"

#include <stdexcept>
#include <string>

namespace fracvol::distrib {

LruSlots::LruSlots(int brick_count, int slots) {
    if (brick_count < 0) {
        throw std::invalid_argument("lru slots: brick count " + std::to_string(brick_count) + " is negative");
    }
    if (slots < 1) throw std::invalid_argument("lru slots: slot count " + std::to_string(slots) + " is < 1");
    page_table_.assign(static_cast<std::size_t>(brick_count), -1);
    pinned_.assign(static_cast<std::size_t>(brick_count), 0);
    brick_in_.assign(static_cast<std::size_t>(slots), -1);
    prev_.assign(static_cast<std::size_t>(slots), -1);
    next_.assign(static_cast<std::size_t>(slots), -1);
}

void LruSlots::checkBrick(int brick) const {
    if (brick < 0 || brick >= brickCount()) {
        throw std::invalid_argument("lru slots: brick " + std::to_string(brick) + " is outside 0.." +
                                    std::to_string(brickCount() - 1));
    }
}

int LruSlots::slotOf(int brick) const {
    checkBrick(brick);
    return page_table_[static_cast<std::size_t>(brick)];
}

int LruSlots::brickIn(int slot) const {
    if (slot < 0 || slot >= slots()) {
        throw std::invalid_argument("lru slots: slot " + std::to_string(slot) + " is outside 0.." +
                                    std::to_string(slots() - 1));
    }
    return brick_in_[static_cast<std::size_t>(slot)];
}

bool LruSlots::isPinned(int brick) const {
    checkBrick(brick);
    return pinned_[static_cast<std::size_t>(brick)] != 0;
}

void LruSlots::unlink(int slot) {
    const auto s = static_cast<std::size_t>(slot);
    if (prev_[s] >= 0) {
        next_[static_cast<std::size_t>(prev_[s])] = next_[s];
    } else {
        head_ = next_[s];
    }
    if (next_[s] >= 0) {
        prev_[static_cast<std::size_t>(next_[s])] = prev_[s];
    } else {
        tail_ = prev_[s];
    }
    prev_[s] = next_[s] = -1;
}

void LruSlots::pushMostRecent(int slot) {
    const auto s = static_cast<std::size_t>(slot);
    prev_[s] = tail_;
    next_[s] = -1;
    if (tail_ >= 0) {
        next_[static_cast<std::size_t>(tail_)] = slot;
    } else {
        head_ = slot;
    }
    tail_ = slot;
}

void LruSlots::touch(int brick) {
    const int slot = slotOf(brick);
    if (slot < 0) throw std::logic_error("lru slots: touch of brick " + std::to_string(brick) + ", not resident");
    unlink(slot);
    pushMostRecent(slot);
}

LruSlots::Placement LruSlots::insert(int brick) {
    if (slotOf(brick) >= 0) {
        throw std::logic_error("lru slots: insert of brick " + std::to_string(brick) + ", already resident");
    }
    Placement placed{-1, -1};
    if (resident_ < slots()) {
        placed.slot = resident_++;
    } else {
        int victim = head_;
        while (victim >= 0 && pinned_[static_cast<std::size_t>(brick_in_[static_cast<std::size_t>(victim)])]) {
            victim = next_[static_cast<std::size_t>(victim)];
        }
        if (victim < 0) {
            throw std::logic_error("lru slots: all " + std::to_string(slots()) + " slots hold pinned bricks; brick " +
                                   std::to_string(brick) + " has nowhere to go");
        }
        placed = {victim, brick_in_[static_cast<std::size_t>(victim)]};
        page_table_[static_cast<std::size_t>(placed.evicted)] = -1;
        unlink(victim);
        ++evictions_;
    }
    brick_in_[static_cast<std::size_t>(placed.slot)] = brick;
    page_table_[static_cast<std::size_t>(brick)] = placed.slot;
    pushMostRecent(placed.slot);
    ++insertions_;
    return placed;
}

void LruSlots::pin(int brick) {
    if (slotOf(brick) < 0)
        throw std::logic_error("lru slots: pin of brick " + std::to_string(brick) + ", not resident");
    auto& flag = pinned_[static_cast<std::size_t>(brick)];
    if (flag == 0) pinned_list_.push_back(brick);
    flag = 1;
}

void LruSlots::unpinAll() {
    for (int brick : pinned_list_) pinned_[static_cast<std::size_t>(brick)] = 0;
    pinned_list_.clear();
}

}  // namespace fracvol::distrib
