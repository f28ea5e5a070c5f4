#pragma once

#include <optional>
#include <string_view>
#include <vector>

namespace fracvol::distrib {

enum class Schedule {
    kStatic,       // contiguous blocks of the row-major order, balanced within one (like ownerOf)
    kInterleaved,  // static round robin: tile i to node i % N
    kDynamic,      // demand-driven, preferring tiles next to the node's last one
};

// "static", "interleaved", "dynamic"; nullopt for anything else.
std::optional<Schedule> parseSchedule(std::string_view name);
std::string_view scheduleName(Schedule schedule);

// Hands out tiles, index = tx + tiles_x * ty, each exactly once.
//
// Dynamic order for a request from `node` (first rule that yields a free tile wins):
//   1. the 4-neighbours of its last tile within the block static would give it, in the order
//      right, down, left, up (so consecutive tiles share bricks and the node's cache stays warm);
//   2. the first free tile of that block (its first request starts here);
//   3. the 4-neighbours of its last tile anywhere, in the same order;
//   4. stealing: from the block with the most free tiles (ties: the lowest node id), the first
//      free tile at or after the middle of what is left of it (from its first free tile), else
//      its first free tile, so that owner and thief work apart.
// Free tiles are found through a "next free at or after" forest with path halving, so each call
// costs amortised near O(1), never a scan of all tiles.
class TileScheduler {
public:
    // Throws std::invalid_argument for tiles_x < 1, tiles_y < 1 or nodes < 1.
    TileScheduler(Schedule schedule, int tiles_x, int tiles_y, int nodes);

    Schedule schedule() const { return schedule_; }
    int nodeCount() const { return nodes_; }

    // The next tile for `node`, or -1 when nothing is left for it. Throws std::invalid_argument
    // for a node outside 0..nodes-1.
    int next(int node);

    int remaining() const { return remaining_; }
    int tileCount() const { return tiles_x_ * tiles_y_; }

    // The static schedules' fixed assignment in hand-out order; empty for dynamic.
    std::vector<int> assignedTiles(int node) const;

private:
    void checkNode(int node) const;
    bool isFree(int tile) const;
    void take(int tile);
    // Smallest free tile >= tile, tileCount() when there is none.
    int freeFrom(int tile);
    int nextDynamic(int node);

    Schedule schedule_;
    int tiles_x_;
    int tiles_y_;
    int nodes_;
    int remaining_;
    // static/interleaved: the node's next tile; dynamic: its last tile, -1 before the first.
    std::vector<int> cursor_;
    // Dynamic only: next_free_[t] == t for a free tile, else a tile closer to the next free one;
    // the extra last entry is a sentinel that is never taken.
    std::vector<int> next_free_;
    std::vector<int> block_free_;  // dynamic: free tiles left in each node's static block
};

}  // namespace fracvol::distrib
