#include "host/distrib/scheduler.h"

#include <array>
#include <limits>
#include <stdexcept>
#include <string>

#include "host/distrib/owner.h"

namespace fracvol::distrib {

std::optional<Schedule> parseSchedule(std::string_view name) {
    if (name == "static") return Schedule::kStatic;
    if (name == "interleaved") return Schedule::kInterleaved;
    if (name == "dynamic") return Schedule::kDynamic;
    return std::nullopt;
}

std::string_view scheduleName(Schedule schedule) {
    switch (schedule) {
        case Schedule::kStatic:
            return "static";
        case Schedule::kInterleaved:
            return "interleaved";
        case Schedule::kDynamic:
            return "dynamic";
    }
    return "unknown";
}

TileScheduler::TileScheduler(Schedule schedule, int tiles_x, int tiles_y, int nodes)
    : schedule_(schedule), tiles_x_(tiles_x), tiles_y_(tiles_y), nodes_(nodes), remaining_(0) {
    if (tiles_x < 1 || tiles_y < 1 || nodes < 1) {
        throw std::invalid_argument("scheduler: need tiles_x, tiles_y and nodes >= 1, got " + std::to_string(tiles_x) +
                                    ", " + std::to_string(tiles_y) + ", " + std::to_string(nodes));
    }
    if (tiles_x > std::numeric_limits<int>::max() / tiles_y - 1) {
        throw std::invalid_argument("scheduler: " + std::to_string(tiles_x) + " x " + std::to_string(tiles_y) +
                                    " tiles overflow int");
    }
    remaining_ = tileCount();
    cursor_.resize(static_cast<std::size_t>(nodes));
    for (int node = 0; node < nodes; ++node) {
        int& cursor = cursor_[static_cast<std::size_t>(node)];
        switch (schedule) {
            case Schedule::kStatic:
                cursor = ownedBricks(node, tileCount(), nodes).first;
                break;
            case Schedule::kInterleaved:
                cursor = node;
                break;
            case Schedule::kDynamic:
                cursor = -1;
                break;
        }
    }
    if (schedule == Schedule::kDynamic) {
        next_free_.resize(static_cast<std::size_t>(tileCount()) + 1);
        for (int n = 0; n < nodes; ++n) block_free_.push_back(ownedBricks(n, tileCount(), nodes).size());
        for (int t = 0; t <= tileCount(); ++t) next_free_[static_cast<std::size_t>(t)] = t;
    }
}

void TileScheduler::checkNode(int node) const {
    if (node < 0 || node >= nodes_) {
        throw std::invalid_argument("scheduler: node " + std::to_string(node) + " is outside 0.." +
                                    std::to_string(nodes_ - 1));
    }
}

std::vector<int> TileScheduler::assignedTiles(int node) const {
    checkNode(node);
    std::vector<int> tiles;
    if (schedule_ == Schedule::kStatic) {
        const auto block = ownedBricks(node, tileCount(), nodes_);
        for (int t = block.first; t < block.end; ++t) tiles.push_back(t);
    } else if (schedule_ == Schedule::kInterleaved) {
        for (int t = node; t < tileCount(); t += nodes_) tiles.push_back(t);
    }
    return tiles;
}

int TileScheduler::next(int node) {
    checkNode(node);
    int& cursor = cursor_[static_cast<std::size_t>(node)];
    int tile = -1;
    switch (schedule_) {
        case Schedule::kStatic:
            if (cursor < ownedBricks(node, tileCount(), nodes_).end) tile = cursor++;
            break;
        case Schedule::kInterleaved:
            if (cursor < tileCount()) {
                tile = cursor;
                // Past the end means done; the guard keeps cursor + nodes_ from overflowing.
                cursor = nodes_ > tileCount() - cursor ? tileCount() : cursor + nodes_;
            }
            break;
        case Schedule::kDynamic:
            tile = nextDynamic(node);
            break;
    }
    if (tile >= 0) --remaining_;
    return tile;
}

bool TileScheduler::isFree(int tile) const { return next_free_[static_cast<std::size_t>(tile)] == tile; }

void TileScheduler::take(int tile) { next_free_[static_cast<std::size_t>(tile)] = tile + 1; }

int TileScheduler::freeFrom(int tile) {
    while (next_free_[static_cast<std::size_t>(tile)] != tile) {
        auto& link = next_free_[static_cast<std::size_t>(tile)];
        link = next_free_[static_cast<std::size_t>(link)];  // path halving keeps later finds short
        tile = link;
    }
    return tile;
}

int TileScheduler::nextDynamic(int node) {
    if (remaining_ == 0) return -1;
    int& last = cursor_[static_cast<std::size_t>(node)];
    auto choose = [&](int tile) {
        take(tile);
        block_free_[static_cast<std::size_t>(ownerOf(tile, tileCount(), nodes_))]--;
        last = tile;
        return tile;
    };
    const auto block = ownedBricks(node, tileCount(), nodes_);
    // a free neighbour of the last tile, within `range` (the node's block first, then anywhere)
    auto neighbour = [&](int first, int end) {
        if (last < 0) return -1;
        const int tx = last % tiles_x_;
        const int ty = last / tiles_x_;
        constexpr std::array<std::array<int, 2>, 4> kSteps{{{1, 0}, {0, 1}, {-1, 0}, {0, -1}}};
        for (auto [dx, dy] : kSteps) {
            const int x = tx + dx;
            const int y = ty + dy;
            if (x < 0 || x >= tiles_x_ || y < 0 || y >= tiles_y_) continue;
            const int t = x + tiles_x_ * y;
            if (t >= first && t < end && isFree(t)) return t;
        }
        return -1;
    };
    if (const int t = neighbour(block.first, block.end); t >= 0) return choose(t);
    if (const int own = freeFrom(block.first); own < block.end) return choose(own);
    if (const int t = neighbour(0, tileCount()); t >= 0) return choose(t);
    // steal from the block with the most free tiles (ties: the lowest id), from the middle of what
    // is left of it, so that the owner and the thief work apart
    int victim = 0;
    for (int n = 1; n < nodes_; ++n)
        if (block_free_[static_cast<std::size_t>(n)] > block_free_[static_cast<std::size_t>(victim)]) victim = n;
    const auto range = ownedBricks(victim, tileCount(), nodes_);
    const int first_free = freeFrom(range.first);
    int t = freeFrom(first_free + (range.end - first_free) / 2);
    if (t >= range.end) t = first_free;
    return choose(t);  // the victim's block has a free tile, since remaining_ > 0
}

}  // namespace fracvol::distrib
