#include "host/mpi/rank_report.h"

#include <algorithm>
#include <string>

#include <nlohmann/json.hpp>

#include "host/common/error.h"

namespace fracvol::distrib {
// named fields, so that a report read back cannot put a count in the wrong place
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(WorkCounts, rays, samples, skipped, cells, iterations)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(NodeTraffic, messages_sent, bytes_sent, messages_received, bytes_received,
                                   hop_bytes, messages_forwarded)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(NodeReport, id, tiles, work, bricks_owned, bricks_requested, hits, misses,
                                   evictions, produced, start_produced, served, traffic, render_s, produce_s,
                                   start_produce_s, wait_s, finish_s, real_s)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(RankReport, rank, host, cores, tiles, samples, bricks_fetched, bricks_served,
                                   produced, messages_sent, bytes_sent, messages_received, bytes_received,
                                   messages_forwarded, kernel_s, produce_s, busy_s, wait_s, wait_start_s,
                                   wait_tile_s, wait_brick_s, wait_device_s, wait_end_s, serve_s, real_s)
}  // namespace fracvol::distrib

namespace fracvol::mpi {

NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(SentRecord, kind, from, to, payload_bytes)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(RankFinal::Tile, index, work, seconds)

std::vector<std::uint8_t> encodeRankFinal(const RankFinal& f) {
    nlohmann::json j;
    j["node"] = f.node;
    j["rank"] = f.rank;
    j["sent"] = f.sent;
    j["tiles"] = f.tiles;
    j["iterations"] = f.iterations;
    j["touched"] = nlohmann::json::binary(f.touched);
    return nlohmann::json::to_cbor(j);
}

RankFinal decodeRankFinal(const std::vector<std::uint8_t>& bytes, int from) {
    try {
        const nlohmann::json j = nlohmann::json::from_cbor(bytes);
        RankFinal f;
        j.at("node").get_to(f.node);
        j.at("rank").get_to(f.rank);
        j.at("sent").get_to(f.sent);
        j.at("tiles").get_to(f.tiles);
        j.at("iterations").get_to(f.iterations);
        f.touched = j.at("touched").get_binary();
        return f;
    } catch (const nlohmann::json::exception& e) {
        throw RuntimeError("rank " + std::to_string(from) + " sent a report rank 0 cannot read: " + e.what());
    }
}

distrib::ClusterReport combineRankFinals(const std::vector<RankFinal>& finals, const RankFrame& frame,
                                         const distrib::TilePlan& plan, const topology::Graph& graph,
                                         double start_s, double frame_s) {
    distrib::ClusterReport r;
    r.config = frame.config;
    r.bricks = frame.bricks;
    r.brick_bytes = frame.brick_bytes;
    r.slots = frame.slots;
    r.tiles = static_cast<int>(plan.tiles.size());
    r.route_over_topology = frame.route_over_topology;
    distrib::FrameTrace& trace = r.trace;
    trace.width = frame.width;
    trace.height = frame.height;
    trace.tile = frame.config.tile;
    trace.bricks = frame.bricks;
    trace.brick_bytes = frame.brick_bytes;
    trace.tiles.assign(plan.tiles.size(), {});
    trace.tile_bricks = plan.tile_bricks;
    trace.brick_iterations.assign(std::size_t(frame.bricks), 0);
    trace.cell_minmax_bytes = frame.cell_minmax_bytes;
    trace.skip_table_bytes = frame.skip_table_bytes;
    distrib::countNeeds(r, plan.tile_bricks, frame.bricks);

    distrib::Traffic traffic(graph);
    std::vector<std::uint8_t> touched(std::size_t(frame.bricks), 0);
    for (std::size_t rank = 0; rank < finals.size(); ++rank) {
        const RankFinal& f = finals[rank];
        r.nodes.push_back(f.node);
        r.nodes.back().id = static_cast<int>(rank);
        r.ranks.push_back(f.rank);
        r.ranks.back().rank = static_cast<int>(rank);
        r.kernel_real_s += f.rank.kernel_s;
        for (const SentRecord& s : f.sent)
            traffic.send({static_cast<distrib::MessageKind>(s.kind), static_cast<int>(rank), static_cast<int>(s.to),
                          s.payload_bytes});
        for (const RankFinal::Tile& t : f.tiles) {
            if (t.index < 0 || t.index >= r.tiles)
                throw RuntimeError("rank " + std::to_string(rank) + " reported tile " + std::to_string(t.index));
            trace.tiles[std::size_t(t.index)] = t.work;
            r.tile_counts.push_back(t.work);
            r.tile_seconds.push_back(t.seconds);
        }
        for (const auto& [brick, its] : f.iterations) {
            if (brick < 0 || brick >= frame.bricks)
                throw RuntimeError("rank " + std::to_string(rank) + " reported brick " + std::to_string(brick));
            trace.brick_iterations[std::size_t(brick)] = its;
            r.iterations += its;
        }
        for (std::size_t b = 0; b < std::min(f.touched.size(), touched.size()); ++b) touched[b] |= f.touched[b];
    }
    r.bricks_touched = std::uint64_t(std::count(touched.begin(), touched.end(), 1));
    for (distrib::NodeReport& node : r.nodes) node.traffic = traffic.nodes()[std::size_t(node.id)];
    r.messages = traffic.totalMessages();
    r.bytes = traffic.totalBytes();
    r.hop_bytes = traffic.totalHopBytes();
    r.kinds = traffic.kinds();
    r.links = traffic.links();
    r.produce_real_s = start_s;
    r.frame_real_s = frame_s;

    // what the in-process nodes predict for the same run: the simulated times, and the traffic
    // to compare with the real one
    const distrib::ClusterReport predicted = distrib::simulateOnNodes(r.config, trace);
    r.predicted_messages = predicted.messages;
    r.predicted_bytes = predicted.bytes;
    r.predicted_kinds = predicted.kinds;
    r.makespan_s = predicted.makespan_s;
    r.efficiency = predicted.efficiency;
    r.imbalance = predicted.imbalance;
    r.comm_share = predicted.comm_share;
    r.tiles_start_s = predicted.tiles_start_s;
    r.tile_efficiency = predicted.tile_efficiency;
    r.tile_imbalance = predicted.tile_imbalance;
    r.start_imbalance = predicted.start_imbalance;
    for (std::size_t n = 0; n < r.nodes.size(); ++n) {
        r.nodes[n].render_s = predicted.nodes[n].render_s;
        r.nodes[n].produce_s = predicted.nodes[n].produce_s;
        r.nodes[n].start_produce_s = predicted.nodes[n].start_produce_s;
        r.nodes[n].wait_s = predicted.nodes[n].wait_s;
        r.nodes[n].finish_s = predicted.nodes[n].finish_s;
    }
    return r;
}

}  // namespace fracvol::mpi
