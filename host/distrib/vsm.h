#pragma once
// The paper's virtual shared memory (its section 3.3): every brick has a unique id and an owner
// computed from it (blocks of ids, distrib::ownerOf, no directory). A node that needs a brick
// looks in its own cache, then asks the owner; the owner replies with the brick, or first gets
// it from central storage (the volume source) when it does not hold it. Caches overwrite their
// least recently used bricks. Messages go through a Transport; the bytes are moved by a
// BrickMover, so the same logic drives a render (device pools) and a replay (nothing to move).
#include <cstdint>
#include <vector>

#include "host/distrib/node.h"
#include "host/distrib/transport.h"

namespace fracvol::distrib {

// A brick to put in a slot of a node's cache.
struct SlotPlacement {
    int brick = 0;
    int slot = 0;
};

class BrickMover {
public:
    virtual ~BrickMover() = default;
    // Makes the bricks in those slots of node `node`'s pool from the volume source; returns the
    // quaternion iterations each took (deterministic: the work counted for it).
    virtual std::vector<std::uint64_t> produce(int node, const std::vector<SlotPlacement>& placements) = 0;
    // A brick's bytes from a slot of one node's pool to a slot of another's.
    virtual void copy(int from_node, int from_slot, int to_node, int to_slot) = 0;
};

class VirtualSharedMemory {
public:
    // `nodes`: the nodes, whose caches and counters it keeps; bricks 0..bricks-1 of
    // brick_bytes each.
    VirtualSharedMemory(std::vector<Node>& nodes, int bricks, std::uint64_t brick_bytes, Transport& transport,
                        BrickMover& mover, const WorkCosts& costs);

    // Produces bricks into node n's cache (evicting its least recently used unpinned ones);
    // `pin`: they are the current tile's. Returns the simulated seconds it took, which count as
    // the node's work when `as_work` (its own clock waits for them), and otherwise only as the
    // requester's wait (an owner serving a request from central storage).
    double produce(int n, const std::vector<int>& bricks, bool pin, bool as_work = true);

    // Makes every brick of a tile resident in node n's cache, pinned, from `t`: the node sends its
    // requests for the bricks it lacks to their owners at once, and produces those of its own
    // block it no longer holds meanwhile. Returns when the last has arrived.
    double fetch(int n, const std::vector<int>& bricks, double t);

    // Node `from` produced brick b in its cache for the owner `to`: the owner takes a copy into its
    // own cache (a message at time t). Returns when it has arrived.
    double deliver(int from, int to, int b, double t);

    std::uint64_t iterations() const { return iterations_; }

private:
    std::vector<Node>& nodes_;
    int bricks_;
    std::uint64_t brick_bytes_;
    Transport& transport_;
    BrickMover& mover_;
    const WorkCosts& costs_;
    std::uint64_t iterations_ = 0;
};

}  // namespace fracvol::distrib
