#pragma once
// A virtual node: an id in the topology, a brick cache (slots of a pool on the device, kept
// least recently used), a simulated clock and its counters. Its tile renderer is the backend's,
// shared with the other nodes; its pool is its own.
#include <cstdint>
#include <string>

#include "host/distrib/lru_slots.h"
#include "host/distrib/traffic.h"
#include "host/distrib/work_cost.h"

namespace fracvol::distrib {

// What a node did, in deterministic counts, simulated seconds and real seconds.
struct NodeReport {
    int id = 0;
    int tiles = 0;
    WorkCounts work;                     // of its tiles
    std::uint64_t bricks_owned = 0;      // its block of the ids
    std::uint64_t bricks_requested = 0;  // brick lookups for its tiles
    std::uint64_t hits = 0;              // found in its own cache
    std::uint64_t misses = 0;            // fetched from the owner (or produced, when it is the owner)
    std::uint64_t evictions = 0;
    std::uint64_t produced = 0;          // bricks it produced (at start, and again on demand)
    std::uint64_t start_produced = 0;    // of which at start (its block, or others' in a dynamic start)
    std::uint64_t served = 0;            // bricks it sent to other nodes
    NodeTraffic traffic;
    double render_s = 0;         // simulated: its tiles' work
    double produce_s = 0;        // simulated: producing bricks
    double start_produce_s = 0;  // of which its block at start
    double wait_s = 0;           // simulated: waiting for tiles and bricks
    double finish_s = 0;         // simulated clock when it had nothing left to do
    double real_s = 0;           // host wall time spent on its behalf (kernels, copies, bookkeeping)
};

// What one MPI rank (host/mpi) measured, in real seconds on its own clock.
struct RankReport {
    int rank = 0;
    std::string host;
    int cores = 0;  // its device's worker threads
    int tiles = 0;
    std::uint64_t samples = 0;
    std::uint64_t bricks_fetched = 0;  // received from their owners
    std::uint64_t bricks_served = 0;   // sent to other ranks
    std::uint64_t produced = 0;
    std::uint64_t messages_sent = 0, bytes_sent = 0;  // its own messages, headers included
    std::uint64_t messages_received = 0, bytes_received = 0;
    std::uint64_t messages_forwarded = 0;  // --route-over-topology: passed on for others
    double kernel_s = 0;   // its tiles' ray-casting kernels
    double produce_s = 0;  // producing bricks (start and on demand)
    double busy_s = 0;     // kernel_s + produce_s
    double wait_s = 0;     // blocked on messages (tiles, bricks, the start, the end), the sum of:
    double wait_start_s = 0;   // the min/max gathered, the skipping tables
    double wait_tile_s = 0;    // a tile assignment from rank 0
    double wait_brick_s = 0;   // bricks from their owners
    double wait_device_s = 0;  // its own device rendering the previous tile (answering meanwhile)
    double wait_end_s = 0;     // the other ranks' last tiles, the pixels, the reports
    double serve_s = 0;        // answering brick requests (within the waits)
    double real_s = 0;     // from its start to its report
};

struct Node {
    int pool = 0;  // the backend's pool that holds its cache's slots
    LruSlots cache;
    double clock = 0;
    bool done = false;
    NodeReport report;
};

}  // namespace fracvol::distrib
