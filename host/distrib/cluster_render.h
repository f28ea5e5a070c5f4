#pragma once
// The "Fractal Volumes" paper's parallel renderer on one machine: virtual
// nodes wired as a processor network (AMP by default) render the image in
// tiles handed out by a scheduler, each from the bricks in its own cache;
// bricks are owned in blocks by id and fetched from their owner over the
// network's shortest paths, or produced by the volume source (central
// storage) when no node holds them. The nodes share the one device and run
// one at a time in the order of their simulated clocks, so the schedule, the
// messages and every simulated figure are pure functions of the scene and the
// configuration, and so is the image: each pixel is rendered once, from the
// same bricks, whichever node renders it.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "host/distrib/node.h"
#include "host/distrib/scheduler.h"
#include "host/distrib/sim_clock.h"
#include "host/distrib/traffic.h"
#include "host/distrib/work_cost.h"
#include "host/render/backend.h"
#include "host/render/brick_source.h"
#include "topology/generators.h"

namespace fracvol::distrib {

struct ClusterConfig {
    int nodes = 1;
    topology::Kind topology = topology::Kind::kAmp;
    Schedule schedule = Schedule::kDynamic;
    int tile = 32;                  // pixels per tile edge
    std::uint64_t cache_bytes = 0;  // per node; 0: every brick of the volume, as memory allows
    NetworkModel network = clusterNetwork();
    WorkCosts costs = defaultWorkCosts();
};

// A frame's work as a render found it: per tile its counts and the bricks it needs, per brick the
// iterations producing it took. Every entry is a pure function of the scene and the tile size, so
// a recorded trace replays any node count, topology, schedule and cache budget exactly as a
// render of them would count and time it (simulateOnNodes), without a device.
struct FrameTrace {
    int width = 0, height = 0, tile = 0;
    int bricks = 0;
    std::uint64_t brick_bytes = 0;
    std::vector<WorkCounts> tiles;               // cutIntoTiles order
    std::vector<std::vector<int>> tile_bricks;   // the same order
    std::vector<std::uint64_t> brick_iterations; // per brick index
    std::uint64_t cell_minmax_bytes = 0;  // per brick, sent to node 0 after the start
    std::uint64_t skip_table_bytes = 0;   // the frame's skipping tables, sent to every node
};

struct ClusterReport {
    ClusterConfig config;
    std::vector<NodeReport> nodes;
    int tiles = 0;
    int bricks = 0;                 // in the volume
    int bricks_needed = 0;          // in some tile's set
    int max_tile_bricks = 0;        // the most one tile needs
    int slots = 0;                  // per node
    std::uint64_t brick_bytes = 0;  // one brick as stored and sent
    std::uint64_t iterations = 0;   // quaternion iterations, every production
    std::uint64_t bricks_touched = 0;
    // simulated time
    double makespan_s = 0;
    double efficiency = 0;     // sum of work / (nodes x makespan)
    double imbalance = 0;      // max / mean of the nodes' work
    double comm_share = 0;     // sum of wait / (nodes x makespan)
    // the phases: the start (every node producing its block, then the min/max gathered and the
    // skipping tables sent back) ends for all at tiles_start_s; then the tiles
    double tiles_start_s = 0;
    double tile_efficiency = 0;  // sum of tile work / (nodes x (makespan - tiles_start))
    double tile_imbalance = 0;   // max / mean of the nodes' tile work
    double start_imbalance = 0;  // max / mean of the nodes' production at start
    // traffic
    std::uint64_t messages = 0, bytes = 0, hop_bytes = 0;
    std::array<KindTraffic, kMessageKindCount> kinds{};
    std::vector<LinkTraffic> links;
    // real time, host wall clock
    double produce_real_s = 0;  // production at start (the census)
    double frame_real_s = 0;    // the tiles, fetches included
    double kernel_real_s = 0;   // the ray-casting kernels alone
    // the costs fitted to this run's tiles (render --calibrate)
    std::vector<WorkCounts> tile_counts;
    std::vector<double> tile_seconds;
    FrameTrace trace;  // what this render found, for simulateOnNodes
    // MPI ranks (host/mpi) only: what each rank measured, and the traffic the in-process
    // simulation of the same run predicts (the figures above then count the real messages, and
    // the simulated ones are that simulation's)
    std::vector<RankReport> ranks;
    std::uint64_t predicted_messages = 0, predicted_bytes = 0;
    std::array<KindTraffic, kMessageKindCount> predicted_kinds{};
    bool route_over_topology = false;
};

// Checks what can be checked before any work (InputError naming the option): nodes >= 1, the
// topology exists for that many nodes, tile >= 1, the cache holds at least one brick and the
// nodes' pools fit the backend's memory.
void checkClusterConfig(const ClusterConfig& config, const BrickLayout& layout, const RenderBackend::Memory& memory);

using PhaseProgress = std::function<void(double fraction)>;

// Renders one frame of the source's volume on config.nodes virtual nodes. Throws InputError (before any
// tile) when a tile needs more bricks than a node's cache holds, naming the budget it needs.
ClusterReport renderOnNodes(RenderBackend& backend, const ClusterConfig& config, const BrickSource& source,
                            const FvRenderParams& params, const std::vector<FvLutEntry>& lut,
                            const std::vector<float4>& palette, Image& out, const PhaseProgress& produce_progress = {},
                            const PhaseProgress& frame_progress = {});

// The run renderOnNodes would make of `trace`'s frame with `config` (its tile size must be the
// trace's), counted and timed the same way, without rendering anything: the real-time figures
// stay 0. InputError as renderOnNodes for bad configurations and caches too small for a tile.
ClusterReport simulateOnNodes(const ClusterConfig& config, const FrameTrace& trace);

// Bytes one brick takes in a pool and in a message (values, packed gradients, periods, flag).
std::uint64_t brickBytes(const BrickLayout& layout);

}  // namespace fracvol::distrib
