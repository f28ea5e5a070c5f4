#pragma once

namespace fracvol::distrib {

// Bricks 0..brick_count-1 live on nodes in contiguous balanced blocks: the first
// (brick_count % nodes) nodes own one brick more. The owner is arithmetic on the id, so no node
// needs a directory and every node agrees without asking.
struct BrickRange {
    int first = 0;
    int end = 0;  // one past the last; first == end for a node that owns nothing

    int size() const { return end - first; }
    bool contains(int brick) const { return brick >= first && brick < end; }
};

// Throws std::invalid_argument for nodes < 1, brick_count < 0 or brick outside 0..brick_count-1.
int ownerOf(int brick, int brick_count, int nodes);
// Throws std::invalid_argument for nodes < 1, brick_count < 0 or node outside 0..nodes-1.
BrickRange ownedBricks(int node, int brick_count, int nodes);

}  // namespace fracvol::distrib
