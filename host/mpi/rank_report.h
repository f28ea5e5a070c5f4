#pragma once
// What each rank tells rank 0 once the frame is done (outside the counted messages), and the
// run's report rank 0 makes of them: the ranks' counts as the nodes' report, their messages
// replayed on the logical topology (per link, per kind, as distrib::Traffic counts the in-process
// nodes'), the frame's trace and what the in-process simulation predicts for the same run.
#include <cstdint>
#include <utility>
#include <vector>

#include "host/distrib/cluster_render.h"
#include "host/distrib/frame_plan.h"
#include "host/mpi/rank_link.h"
#include "topology/graph.h"

namespace fracvol::mpi {

struct RankFinal {
    distrib::NodeReport node;  // its counts as a node
    distrib::RankReport rank;  // its real-time figures
    std::vector<SentRecord> sent;
    struct Tile {
        int index = 0;
        distrib::WorkCounts work;
        double seconds = 0;
    };
    std::vector<Tile> tiles;                                // the tiles it rendered
    std::vector<std::pair<int, std::uint64_t>> iterations;  // per brick it produced
    std::vector<std::uint8_t> touched;                      // per brick: its rays sampled it
};

// CBOR of named fields; decode throws RuntimeError naming `from` when the bytes are not one.
std::vector<std::uint8_t> encodeRankFinal(const RankFinal& final);
RankFinal decodeRankFinal(const std::vector<std::uint8_t>& bytes, int from);

// The frame as every rank planned it alike, for the report.
struct RankFrame {
    distrib::ClusterConfig config;  // nodes = ranks
    int bricks = 0, slots = 0;
    std::uint64_t brick_bytes = 0, cell_minmax_bytes = 0, skip_table_bytes = 0;
    int width = 0, height = 0;
    bool route_over_topology = false;
};

// Rank 0's report of the run from every rank's (indexed by rank).
distrib::ClusterReport combineRankFinals(const std::vector<RankFinal>& finals, const RankFrame& frame,
                                         const distrib::TilePlan& plan, const topology::Graph& graph,
                                         double start_s, double frame_s);

}  // namespace fracvol::mpi
