#include "host/distrib/owner.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace fracvol::distrib {
namespace {

void checkCounts(int brick_count, int nodes) {
    if (nodes < 1) throw std::invalid_argument("owner: node count " + std::to_string(nodes) + " is < 1");
    if (brick_count < 0) {
        throw std::invalid_argument("owner: brick count " + std::to_string(brick_count) + " is negative");
    }
}

}  // namespace

int ownerOf(int brick, int brick_count, int nodes) {
    checkCounts(brick_count, nodes);
    if (brick < 0 || brick >= brick_count) {
        throw std::invalid_argument("owner: brick " + std::to_string(brick) + " is outside 0.." +
                                    std::to_string(brick_count - 1));
    }
    const int base = brick_count / nodes;
    const int larger = brick_count % nodes;
    // The first `larger` blocks hold base + 1 bricks; when base == 0 every brick falls here, so
    // the division by base below never sees zero.
    const int in_larger = larger * (base + 1);
    if (brick < in_larger) return brick / (base + 1);
    return larger + (brick - in_larger) / base;
}

BrickRange ownedBricks(int node, int brick_count, int nodes) {
    checkCounts(brick_count, nodes);
    if (node < 0 || node >= nodes) {
        throw std::invalid_argument("owner: node " + std::to_string(node) + " is outside 0.." +
                                    std::to_string(nodes - 1));
    }
    const int base = brick_count / nodes;
    const int larger = brick_count % nodes;
    const int first = node * base + std::min(node, larger);
    return {first, first + base + (node < larger ? 1 : 0)};
}

}  // namespace fracvol::distrib
