#include "host/lod/host_brick_cache.h"

#include <stdexcept>
#include <string>

namespace fracvol::lod {

void HostBrickCache::setCapacity(std::uint64_t bytes) {
    capacity_ = bytes;
    trim();
}

void HostBrickCache::trim() {
    while (!lru_.empty() && bytes() > capacity_) {
        map_.erase(lru_.back().key);
        lru_.pop_back();
    }
}

void HostBrickCache::put(const BrickKey& key, std::vector<std::uint8_t> bytes) {
    if (!enabled()) return;
    if (bytes.size() != entry_bytes_)
        throw std::logic_error("HostBrickCache::put: " + std::to_string(bytes.size()) + " bytes, entries hold " +
                               std::to_string(entry_bytes_));
    if (auto it = map_.find(key); it != map_.end()) {
        lru_.erase(it->second);
        map_.erase(it);
    }
    lru_.push_front(Entry{key, std::move(bytes)});
    map_[key] = lru_.begin();
    trim();
}

std::optional<std::vector<std::uint8_t>> HostBrickCache::take(const BrickKey& key) {
    const auto it = map_.find(key);
    if (it == map_.end()) return std::nullopt;
    std::vector<std::uint8_t> bytes = std::move(it->second->bytes);
    lru_.erase(it->second);
    map_.erase(it);
    return bytes;
}

}  // namespace fracvol::lod
