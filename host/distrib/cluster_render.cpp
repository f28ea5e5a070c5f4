#include "host/distrib/cluster_render.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>

#include "host/common/error.h"
#include "host/distrib/frame_plan.h"
#include "host/distrib/owner.h"
#include "host/distrib/transport.h"
#include "host/distrib/vsm.h"
#include "host/render/brick_pool.h"
#include "host/render/tile_bricks.h"
#include "kernels/shared/brick_source.h"
#include "topology/routing.h"

namespace fracvol::distrib {

namespace {

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

constexpr double kDefaultMemoryShare = 0.5;

std::string mib(std::uint64_t bytes) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f MiB", bytes / double(1 << 20));
    return buf;
}

// The node whose clock is earliest among those with work left (ties: the lowest id), or -1.
int nextNode(const std::vector<Node>& nodes) {
    int best = -1;
    for (int n = 0; n < static_cast<int>(nodes.size()); ++n)
        if (!nodes[n].done && (best < 0 || nodes[n].clock < nodes[best].clock)) best = n;
    return best;
}

// A render's bricks: made by the source (the fractal's kernels, a file) in the nodes' pools (one pool per
// node, released with this) and copied between them; while the start lasts their cell min/max
// is gathered for the skipping tables; what producing each took is recorded in the trace.
class DeviceBricks final : public BrickMover {
public:
    DeviceBricks(RenderBackend& backend, const BrickSource& source, const FvRenderParams& params,
                 const BrickLayout& layout, int nodes, int slots, FrameTrace& trace)
        : backend_(backend),
          source_(source),
          cell_shift_(skippingCellShift(params, layout)),
          trace_(trace),
          cells_(frameCellMinMax(params, layout)) {
        for (int n = 0; n < nodes; ++n) pools_.push_back(backend.createPool(layout, slots));
    }
    ~DeviceBricks() override {
        for (int pool : pools_) backend_.releasePool(pool);
    }
    DeviceBricks(const DeviceBricks&) = delete;
    DeviceBricks& operator=(const DeviceBricks&) = delete;

    const std::vector<int>& pools() const { return pools_; }
    BrickCellMinMax& cells() { return cells_; }
    // Bricks produced again later have their min/max gathered already.
    void stopGathering() { gathering_ = false; }

    std::vector<std::uint64_t> produce(int node, const std::vector<SlotPlacement>& placements) override {
        std::vector<BrickPlacement> on_device;
        for (const SlotPlacement& p : placements) on_device.push_back({p.brick, p.slot});
        const ProducedBricks made = source_.produce(backend_, pools_[node], on_device, cell_shift_);
        const std::size_t per = made.cell_minmax.size() / placements.size();
        for (std::size_t k = 0; k < placements.size(); ++k) {
            if (gathering_) cells_.add(placements[k].brick, made.cell_minmax.data() + k * per);
            trace_.brick_iterations[placements[k].brick] = made.brick_iterations[k];
        }
        return made.brick_iterations;
    }
    void copy(int from_node, int from_slot, int to_node, int to_slot) override {
        backend_.copyBrick(pools_[from_node], from_slot, pools_[to_node], to_slot);
    }

private:
    RenderBackend& backend_;
    const BrickSource& source_;
    int cell_shift_;
    FrameTrace& trace_;
    BrickCellMinMax cells_;
    bool gathering_ = true;
    std::vector<int> pools_;
};

// A replay's bricks: nothing to make or move; what producing each took comes from the trace.
class ReplayBricks final : public BrickMover {
public:
    explicit ReplayBricks(const FrameTrace& trace) : trace_(trace) {}
    std::vector<std::uint64_t> produce(int, const std::vector<SlotPlacement>& placements) override {
        std::vector<std::uint64_t> its;
        for (const SlotPlacement& p : placements) its.push_back(trace_.brick_iterations[p.brick]);
        return its;
    }
    void copy(int, int, int, int) override {}

private:
    const FrameTrace& trace_;
};

// The nodes of one run, the network between them and their virtual shared memory; `backend`
// renders their tiles (null: a replay).
struct NodeRun {
    NodeRun(const ClusterConfig& config, int bricks, std::uint64_t brick_bytes, int slots, BrickMover& mover,
            const std::vector<int>& pools, RenderBackend* tile_backend)
        : graph(topology::generate(config.topology, config.nodes)),
          transport(graph, config.network),
          vsm(nodes, bricks, brick_bytes, transport, mover, config.costs),
          backend(tile_backend) {
        for (int n = 0; n < config.nodes; ++n) {
            Node node{pools.empty() ? 0 : pools[n], LruSlots(bricks, slots), 0, false, {}};
            node.report.id = n;
            node.report.bricks_owned = std::uint64_t(ownedBricks(n, bricks, config.nodes).size());
            nodes.push_back(std::move(node));
        }
    }

    topology::Graph graph;
    SimulatedTransport transport;
    std::vector<Node> nodes;  // before vsm, which keeps a reference
    VirtualSharedMemory vsm;
    RenderBackend* backend;
};

// At start every brick is produced once, into the cache of the node that makes it (the paper's
// initial distribution; a render also gathers the min/max the skipping tables need). With the
// static schedule each node produces its own block. With the dynamic one the start is
// demand-driven too: the node whose clock is earliest takes the next bricks of its own block (half
// of what is left of it, at most 32), and once that is done takes half of what is left of the
// block with the most left (ties: the lowest id), from its end, producing them and delivering a
// copy to their owner. Ownership stays by blocks; only who computes a brick changes.
void produceAtStart(NodeRun& run, int bricks, Schedule schedule, const PhaseProgress& progress) {
    auto& nodes = run.nodes;
    const int N = static_cast<int>(nodes.size());
    std::vector<int> lo(N), hi(N);
    for (int n = 0; n < N; ++n) {
        const BrickRange range = ownedBricks(n, bricks, N);
        lo[n] = range.first;
        hi[n] = range.end;
    }
    const auto produce = [&](int n, int first, int count, int owner) {
        const auto t0 = Clock::now();
        std::vector<int> block;
        for (int b = first; b < first + count; ++b) block.push_back(b);
        const double seconds = run.vsm.produce(n, block, false);
        nodes[n].clock += seconds;
        nodes[n].report.start_produce_s += seconds;
        nodes[n].report.start_produced += std::uint64_t(count);
        if (owner != n)
            for (int b : block) run.vsm.deliver(n, owner, b, nodes[n].clock);
        nodes[n].report.real_s += secondsSince(t0);
    };
    int done = 0;
    if (schedule != Schedule::kDynamic || N == 1) {
        for (int n = 0; n < N; ++n)
            for (int first = lo[n]; first < hi[n]; first += 256) {
                const int count = std::min(hi[n], first + 256) - first;
                produce(n, first, count, n);
                if (progress) progress(double(done += count) / bricks);
            }
        return;
    }
    while (done < bricks) {
        int n = 0;  // the earliest clock, ties: the lowest id
        for (int m = 1; m < N; ++m)
            if (nodes[m].clock < nodes[n].clock) n = m;
        // at most a cache of bricks at a time, so that all of them are still there to deliver
        const int most = std::min(32, nodes[n].cache.slots());
        if (lo[n] < hi[n]) {
            const int count = std::clamp((hi[n] - lo[n]) / 2, 1, most);
            produce(n, lo[n], count, n);
            lo[n] += count;
            done += count;
        } else {
            int victim = 0;
            for (int m = 1; m < N; ++m)
                if (hi[m] - lo[m] > hi[victim] - lo[victim]) victim = m;
            const int count = std::clamp((hi[victim] - lo[victim]) / 2, 1, most);
            hi[victim] -= count;
            produce(n, hi[victim], count, victim);
            done += count;
        }
        if (progress) progress(double(done) / bricks);
    }
}

// The end of the start: each node sends the cell min/max of the bricks it produced to node 0;
// node 0 builds the skipping tables and sends them to every node. Every node's clock is then the
// time its tables arrived, the earliest it can know a tile's bricks.
double startBarrier(NodeRun& run, const FrameTrace& trace) {
    auto& nodes = run.nodes;
    const int N = static_cast<int>(nodes.size());
    double gathered = nodes[0].clock;
    for (int n = 1; n < N; ++n) {
        const std::uint64_t made = nodes[n].report.start_produced;
        gathered = std::max(gathered, run.transport.send({MessageKind::kCellMinMax, n, 0, made * trace.cell_minmax_bytes},
                                               nodes[n].clock));
    }
    double start = gathered;
    for (int n = 0; n < N; ++n) {
        const double at = run.transport.send({MessageKind::kSkipTables, 0, n, trace.skip_table_bytes}, gathered);
        nodes[n].report.wait_s += at - nodes[n].clock;
        nodes[n].clock = at;
        start = std::max(start, at);
    }
    return start;
}

// The tiles in simulated time: each node, when its clock is the earliest, asks node 0 (which runs
// the scheduler) for a tile, fetches the bricks it lacks, renders it (or replays its counts) and
// sends its pixels back. With one node nothing waits for a tile's counts (no other node's clock
// depends on them), so its tiles are enqueued back to back and counted afterwards.
void runTiles(NodeRun& run, const ClusterConfig& config, const std::vector<Tile>& tiles, int width, int height,
              FrameTrace& trace, ClusterReport& r, const PhaseProgress& progress) {
    auto& nodes = run.nodes;
    RenderBackend* backend = run.backend;
    const int tiles_x = (width + config.tile - 1) / config.tile;
    const int tiles_y = (height + config.tile - 1) / config.tile;
    TileScheduler scheduler(config.schedule, tiles_x, tiles_y, config.nodes);
    double results_arrive = 0;
    int tiles_done = 0;
    const bool pipelined = backend && config.nodes == 1;
    std::vector<int> deferred;  // pipelined: tiles enqueued, counts not yet taken
    // a tile's work once its counts are known: the node's clock, its counters, the pixels sent
    const auto account = [&](Node& node, const WorkCounts& w) {
        const double work = workSeconds(config.costs, w, 1);
        node.report.render_s += work;
        node.report.tiles++;
        node.report.work.rays += w.rays;
        node.report.work.samples += w.samples;
        node.report.work.skipped += w.skipped;
        node.report.work.cells += w.cells;
        node.clock += work;
        // rgba and depth of each pixel
        const int n = node.report.id;
        results_arrive = std::max(results_arrive, run.transport.send({MessageKind::kTileResult, n, 0, w.rays * 20}, node.clock));
        if (progress) progress(double(++tiles_done) / tiles.size());
    };
    const auto take = [&](int index) {
        const Tile& tile = tiles[index];
        const TileCounts c = backend->takeTile();
        WorkCounts w;
        w.rays = std::uint64_t(tile.width) * tile.height;
        w.samples = c.samples;
        w.skipped = c.skipped;
        w.cells = c.cells;
        trace.tiles[index] = w;
        r.kernel_real_s += c.seconds;
        r.tile_counts.push_back(w);
        r.tile_seconds.push_back(c.seconds);
        return w;
    };
    for (int n = nextNode(nodes); n >= 0; n = nextNode(nodes)) {
        Node& node = nodes[n];
        const auto t0 = Clock::now();
        double t = run.transport.send({MessageKind::kTileRequest, n, 0, 0}, node.clock);
        const int index = scheduler.next(n);
        t = run.transport.send({MessageKind::kTileAssignment, 0, n, 0}, t);
        if (index < 0) {
            node.report.wait_s += t - node.clock;
            node.clock = t;
            node.done = true;
            node.report.real_s += secondsSince(t0);
            continue;
        }
        const double produced_before = node.report.produce_s;
        const double fetched = run.vsm.fetch(n, trace.tile_bricks[index], t);
        // waiting: for the tile, and for bricks beyond the node's own producing
        node.report.wait_s += (fetched - node.clock) - (node.report.produce_s - produced_before);
        node.clock = fetched;
        if (backend) backend->enqueueTile(tiles[index], node.pool, node.cache.pageTable());
        node.cache.unpinAll();
        if (pipelined) {
            deferred.push_back(index);
        } else {
            account(node, backend ? take(index) : trace.tiles[index]);
        }
        node.report.real_s += secondsSince(t0);
    }
    for (int index : deferred) {
        const auto t0 = Clock::now();
        account(nodes[0], take(index));
        nodes[0].report.real_s += secondsSince(t0);
    }
    for (Node& node : nodes) node.report.finish_s = node.clock;
    r.makespan_s = results_arrive;
}

// The run's figures from the nodes' reports and the traffic.
void summarise(NodeRun& run, ClusterReport& r) {
    double work_sum = 0, work_max = 0, wait_sum = 0;
    const int N = static_cast<int>(run.nodes.size());
    const Traffic& traffic = run.transport.traffic();
    for (Node& node : run.nodes) {
        node.report.traffic = traffic.nodes()[node.report.id];
        r.makespan_s = std::max(r.makespan_s, node.report.finish_s);
        const double work = node.report.render_s + node.report.produce_s;
        work_sum += work;
        work_max = std::max(work_max, work);
        wait_sum += node.report.wait_s;
        r.nodes.push_back(node.report);
    }
    if (r.makespan_s > 0) {
        r.efficiency = work_sum / (N * r.makespan_s);
        r.comm_share = wait_sum / (N * r.makespan_s);
    }
    r.imbalance = work_sum > 0 ? work_max / (work_sum / N) : 1.0;
    double tile_sum = 0, tile_max = 0, start_sum = 0, start_max = 0;
    for (const NodeReport& n : r.nodes) {
        tile_sum += n.render_s;
        tile_max = std::max(tile_max, n.render_s);
        start_sum += n.start_produce_s;
        start_max = std::max(start_max, n.start_produce_s);
    }
    if (r.makespan_s > r.tiles_start_s) r.tile_efficiency = tile_sum / (N * (r.makespan_s - r.tiles_start_s));
    r.tile_imbalance = tile_sum > 0 ? tile_max / (tile_sum / N) : 1.0;
    r.start_imbalance = start_sum > 0 ? start_max / (start_sum / N) : 1.0;
    r.iterations = run.vsm.iterations();
    r.messages = traffic.totalMessages();
    r.bytes = traffic.totalBytes();
    r.hop_bytes = traffic.totalHopBytes();
    r.kinds = traffic.kinds();
    r.links = traffic.links();
}

}  // namespace

std::uint64_t brickBytes(const BrickLayout& layout) {
    return std::uint64_t(layout.slotVoxels()) * kPoolBytesPerVoxel + 1;
}

namespace {
// The checks that need no device: a render's and a replay's.
// `brick`: what a brick is, for the message ("bricks of 32"), when known.
void checkNodesTileAndCache(const ClusterConfig& c, std::uint64_t brick_bytes, const std::string& brick = {}) {
    if (c.nodes < 1) throw InputError("--nodes " + std::to_string(c.nodes) + ": expected at least 1");
    if (const auto why = topology::unavailableReason(c.topology, c.nodes))
        throw InputError("--topology " + std::string(topology::kindName(c.topology)) + " with --nodes " +
                         std::to_string(c.nodes) + ": " + *why);
    if (c.tile < 1) throw InputError("--tile " + std::to_string(c.tile) + ": expected at least 1 pixel");
    if (c.cache_bytes != 0 && c.cache_bytes < brick_bytes)
        throw InputError("--cache-mb " + mib(c.cache_bytes) + " is smaller than one brick (" + mib(brick_bytes) +
                         (brick.empty() ? "" : " for " + brick) + ")");
}
}  // namespace

void checkClusterConfig(const ClusterConfig& c, const BrickLayout& layout, const RenderBackend::Memory& memory) {
    const std::uint64_t brick = brickBytes(layout);
    checkNodesTileAndCache(c, brick, "bricks of " + std::to_string(layout.size()));
    const int slots = cacheSlots(c, layout, memory);
    if (slots < 1)
        throw InputError("--nodes " + std::to_string(c.nodes) + ": " + memory.where + " cannot hold one brick per node");
    const std::uint64_t pools = std::uint64_t(c.nodes) * slots * brick;
    if (pools > memory.total_bytes)
        throw InputError("--nodes " + std::to_string(c.nodes) + " x --cache-mb " + mib(std::uint64_t(slots) * brick) +
                         " needs " + formatGiB(pools) + "; " + memory.where + " has " + formatGiB(memory.total_bytes));
    if (std::uint64_t(slots) * layout.slotVoxels() * sizeof(float) > memory.max_buffer_bytes)
        throw InputError("--cache-mb " + mib(std::uint64_t(slots) * brick) + ": a pool's value buffer would exceed " +
                         memory.where + "'s largest buffer (" + formatGiB(memory.max_buffer_bytes) + ")");
    checkSlotIndexing(layout, slots);
}

ClusterReport renderOnNodes(RenderBackend& backend, const ClusterConfig& config, const BrickSource& source,
                            const FvRenderParams& params, const std::vector<FvLutEntry>& lut,
                            const std::vector<float4>& palette, Image& out, const PhaseProgress& produce_progress,
                            const PhaseProgress& frame_progress) {
    const BrickLayout layout = brickLayout({params.dims_x, params.dims_y, params.dims_z}, backend.brickSize());
    checkClusterConfig(config, layout, backend.memory());
    ClusterReport r;
    r.config = config;
    r.bricks = layout.count();
    r.brick_bytes = brickBytes(layout);
    r.slots = cacheSlots(config, layout, backend.memory());
    FrameTrace& trace = r.trace;
    trace.width = params.width;
    trace.height = params.height;
    trace.tile = config.tile;
    trace.bricks = r.bricks;
    trace.brick_bytes = r.brick_bytes;
    trace.brick_iterations.assign(std::size_t(r.bricks), 0);
    DeviceBricks bricks(backend, source, params, layout, config.nodes, r.slots, trace);
    NodeRun run(config, r.bricks, r.brick_bytes, r.slots, bricks, bricks.pools(), &backend);
    backend.prepareKernels(params);

    const auto t_produce = Clock::now();
    produceAtStart(run, r.bricks, config.schedule, produce_progress);
    r.produce_real_s = secondsSince(t_produce);

    // the frame's skipping tables, from the gathered min/max, and the bricks each tile needs
    const auto t_frame = Clock::now();
    bricks.stopGathering();
    const FrameSkipping skipping = frameSkipping(params, layout, bricks.cells(), lut);
    TilePlan plan = planTiles(params, layout, skipping, config.tile);
    const std::vector<Tile>& tiles = plan.tiles;
    r.tiles = static_cast<int>(tiles.size());
    trace.tiles.assign(tiles.size(), {});
    trace.tile_bricks = std::move(plan.tile_bricks);
    countNeeds(r, trace.tile_bricks, r.bricks);
    checkTilesFit(r.slots, r.brick_bytes, tiles, trace.tile_bricks);
    trace.cell_minmax_bytes = cellMinMaxBytes(params, layout);
    trace.skip_table_bytes = skipTableBytes(skipping);
    r.tiles_start_s = startBarrier(run, trace);

    backend.beginFrame(params, lut, palette, skipping);
    runTiles(run, config, tiles, params.width, params.height, trace, r, frame_progress);
    r.bricks_touched = backend.finishFrame(out);
    r.frame_real_s = secondsSince(t_frame);
    summarise(run, r);
    return r;
}

ClusterReport simulateOnNodes(const ClusterConfig& config, const FrameTrace& recorded) {
    if (config.tile != recorded.tile)
        throw InputError("--tile " + std::to_string(config.tile) + ": the trace was recorded with tiles of " +
                         std::to_string(recorded.tile));
    checkNodesTileAndCache(config, recorded.brick_bytes);
    FrameTrace trace = recorded;
    ClusterReport r;
    r.config = config;
    r.bricks = trace.bricks;
    r.brick_bytes = trace.brick_bytes;
    r.slots = config.cache_bytes == 0
                  ? trace.bricks
                  : static_cast<int>(std::min<std::uint64_t>(config.cache_bytes / trace.brick_bytes, trace.bricks));
    const std::vector<Tile> tiles = cutIntoTiles(trace.width, trace.height, trace.tile);
    r.tiles = static_cast<int>(tiles.size());
    countNeeds(r, trace.tile_bricks, r.bricks);
    checkTilesFit(r.slots, r.brick_bytes, tiles, trace.tile_bricks);
    ReplayBricks bricks(trace);
    NodeRun run(config, r.bricks, r.brick_bytes, r.slots, bricks, {}, nullptr);
    produceAtStart(run, r.bricks, config.schedule, {});
    r.tiles_start_s = startBarrier(run, trace);
    runTiles(run, config, tiles, trace.width, trace.height, trace, r, {});
    summarise(run, r);
    return r;
}

}  // namespace fracvol::distrib
