#include "host/lod/brick_cache.h"

#include <stdexcept>
#include <string>

namespace fracvol::lod {

BrickCache::BrickCache(int slots) {
    if (slots < 1) throw std::invalid_argument("a brick cache needs at least one slot, got " + std::to_string(slots));
    entries_.resize(std::size_t(slots));
    for (int s = slots - 1; s >= 0; --s) free_.push_back(s);
    map_.reserve(std::size_t(slots));
}

int BrickCache::slotOf(const BrickKey& key) const {
    const auto it = map_.find(key);
    return it == map_.end() ? -1 : it->second;
}

std::optional<BrickKey> BrickCache::keyIn(int slot) const {
    const Entry& e = entries_.at(std::size_t(slot));
    if (!e.used) return std::nullopt;
    return e.key;
}

void BrickCache::unlink(int slot) {
    Entry& e = entries_[std::size_t(slot)];
    if (e.prev >= 0) entries_[std::size_t(e.prev)].next = e.next; else head_ = e.next;
    if (e.next >= 0) entries_[std::size_t(e.next)].prev = e.prev; else tail_ = e.prev;
    e.prev = e.next = -1;
}

void BrickCache::pushBack(int slot) {
    Entry& e = entries_[std::size_t(slot)];
    e.prev = tail_;
    e.next = -1;
    if (tail_ >= 0) entries_[std::size_t(tail_)].next = slot; else head_ = slot;
    tail_ = slot;
}

void BrickCache::touch(int slot) {
    if (!entries_.at(std::size_t(slot)).used) throw std::logic_error("touch of a free slot");
    if (tail_ == slot) return;
    unlink(slot);
    pushBack(slot);
}

BrickCache::Placement BrickCache::insert(const BrickKey& key) {
    if (map_.count(key)) throw std::logic_error("brick already resident");
    Placement p;
    if (!free_.empty()) {
        p.slot = free_.back();
        free_.pop_back();
    } else {
        int s = head_;
        while (s >= 0 && entries_[std::size_t(s)].pinned) s = entries_[std::size_t(s)].next;
        if (s < 0) throw std::logic_error("every slot of the brick cache is pinned");
        Entry& victim = entries_[std::size_t(s)];
        p.evicted = victim.key;
        map_.erase(victim.key);
        unlink(s);
        ++evictions_;
        p.slot = s;
    }
    Entry& e = entries_[std::size_t(p.slot)];
    e.key = key;
    e.used = true;
    map_.emplace(key, p.slot);
    pushBack(p.slot);
    ++insertions_;
    return p;
}

void BrickCache::pin(int slot) {
    Entry& e = entries_.at(std::size_t(slot));
    if (!e.used) throw std::logic_error("pin of a free slot");
    if (e.pinned) return;
    e.pinned = true;
    ++pinned_;
    pin_list_.push_back(slot);
}

void BrickCache::unpinAll() {
    for (int s : pin_list_) entries_[std::size_t(s)].pinned = false;
    pin_list_.clear();
    pinned_ = 0;
}

}  // namespace fracvol::lod
