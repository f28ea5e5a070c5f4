#include "host/mpi/rank_render.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <deque>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>

#include <unistd.h>

#include "host/common/error.h"
#include "host/distrib/frame_plan.h"
#include "host/distrib/lru_slots.h"
#include "host/distrib/owner.h"
#include "host/distrib/scheduler.h"
#include "host/mpi/rank_link.h"
#include "host/mpi/rank_report.h"
#include "host/render/brick_pool.h"
#include "topology/generators.h"

namespace fracvol::mpi {

namespace {

using distrib::MessageKind;
using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Bricks produced per call, as the in-process nodes do (vsm.cpp): enough to fill the device.
constexpr int kProduceBatch = 32;
// A tile's pixels in a tile-result message: rgba and depth, as the in-process nodes count them.
constexpr std::size_t kPixelBytes = 5 * sizeof(float);
// The reports after the frame go outside the counted messages (Session::control).
constexpr int kReportTag = 100;
constexpr std::uint32_t kNoTile = 0xffffffffu;
// Tiles whose bricks a rank asks for ahead of the one it renders (with a cache of the whole volume).
constexpr std::size_t kTilesAhead = 4;

template <typename T>
std::vector<std::uint8_t> bytesOf(const std::vector<T>& v) {
    std::vector<std::uint8_t> out(v.size() * sizeof(T));
    if (!v.empty()) std::memcpy(out.data(), v.data(), out.size());
    return out;
}

template <typename T>
std::vector<T> valuesOf(const std::uint8_t* data, std::size_t bytes) {
    std::vector<T> out(bytes / sizeof(T));
    if (!out.empty()) std::memcpy(out.data(), data, out.size() * sizeof(T));
    return out;
}

std::string hostName() {
    char name[256] = {};
    gethostname(name, sizeof name - 1);
    return name;
}

// A tile's pixels as a tile-result payload: its RGBA rows, then its depth rows (kPixelBytes each).
void packTilePixels(const Image& image, const Tile& t, std::uint8_t* out) {
    for (int y = t.y; y < t.y + t.height; ++y, out += std::size_t(t.width) * 16)
        std::memcpy(out, &image.rgba[(std::size_t(y) * image.width + t.x) * 4], std::size_t(t.width) * 16);
    for (int y = t.y; y < t.y + t.height; ++y, out += std::size_t(t.width) * 4)
        std::memcpy(out, &image.depth[std::size_t(y) * image.width + t.x], std::size_t(t.width) * 4);
}
void unpackTilePixels(const std::uint8_t* in, const Tile& t, Image& image) {
    for (int y = t.y; y < t.y + t.height; ++y, in += std::size_t(t.width) * 16)
        std::memcpy(&image.rgba[(std::size_t(y) * image.width + t.x) * 4], in, std::size_t(t.width) * 16);
    for (int y = t.y; y < t.y + t.height; ++y, in += std::size_t(t.width) * 4)
        std::memcpy(&image.depth[std::size_t(y) * image.width + t.x], in, std::size_t(t.width) * 4);
}

// One rank's node: its cache in a pool of its device, the tiles it renders and the messages it
// answers. Rank 0 also runs the scheduler, makes the skipping tables and assembles the image.
class RankNode {
public:
    RankNode(const Session& session, RenderBackend& backend, const distrib::ClusterConfig& config,
             const BrickSource& source, const FvRenderParams& params, const BrickLayout& layout, int slots,
             const RankOptions& options)
        : session_(session),
          backend_(backend),
          config_(config),
          source_(source),
          params_(params),
          layout_(layout),
          rank_(session.rank()),
          ranks_(session.size()),
          bricks_(layout.count()),
          brick_bytes_(distrib::brickBytes(layout)),
          cell_shift_(distrib::skippingCellShift(params, layout)),
          slots_(slots),
          graph_(topology::generate(config.topology, session.size())),
          link_(session, graph_, options.route_over_topology, options.timeout_s),
          cache_(bricks_, slots),
          // one slot beyond the cache: where an owner whose every slot is pinned by its own tile
          // produces a requested brick to send it
          pool_(backend.createPool(layout, slots + 1)),
          brick_iterations_(std::size_t(bricks_), 0) {
        report_.id = rank_;
        const distrib::BrickRange own = distrib::ownedBricks(rank_, bricks_, ranks_);
        own_first_ = own.first;
        own_end_ = own.end;
        report_.bricks_owned = std::uint64_t(own.end - own.first);
        rank_report_.rank = rank_;
        rank_report_.host = hostName();
        rank_report_.cores = options.cores;
        route_over_topology_ = options.route_over_topology;
    }
    ~RankNode() {
        try {
            backend_.releasePool(pool_);
        } catch (...) {
        }
    }
    RankNode(const RankNode&) = delete;
    RankNode& operator=(const RankNode&) = delete;

    // Each rank produces its own block; the min/max goes to rank 0, the tables come back.
    FrameSkipping start(const std::vector<FvLutEntry>& lut, const distrib::PhaseProgress& progress) {
        std::vector<float> minmax;  // of the block, brick by brick
        for (int first = own_first_; first < own_end_; first += kProduceBatch) {
            std::vector<int> batch;
            for (int b = first; b < std::min(own_end_, first + kProduceBatch); ++b) batch.push_back(b);
            const ProducedBricks made = produce(batch, false, nullptr);
            link_.heartbeat();
            minmax.insert(minmax.end(), made.cell_minmax.begin(), made.cell_minmax.end());
            if (progress) progress(double(first + int(batch.size()) - own_first_) / std::max(1, own_end_ - own_first_));
        }
        report_.start_produced = report_.produced;
        if (rank_ != 0) {
            link_.send(MessageKind::kCellMinMax, 0, std::uint32_t(own_end_ - own_first_), bytesOf(minmax));
            waitIn(rank_report_.wait_start_s, [&] { return tables_.has_value(); }, handler(), "the skipping tables",
                   [] { return std::vector<int>{0}; });
            skip_table_bytes_ = distrib::skipTableBytes(*tables_);
            return std::move(*tables_);
        }
        BrickCellMinMax cells = distrib::frameCellMinMax(params_, layout_);
        addCells(cells, 0, minmax);
        waitIn(rank_report_.wait_start_s, [&] { return int(gathered_.size()) == ranks_ - 1; }, handler(), "the bricks' cell min/max",
                   [&] { return unheard(gathered_); });
        for (auto& [from, values] : gathered_) addCells(cells, from, values);
        gathered_.clear();
        FrameSkipping skipping = distrib::frameSkipping(params_, layout_, cells, lut);
        skip_table_bytes_ = distrib::skipTableBytes(skipping);
        std::vector<std::uint8_t> tables = skipping.occupancy;
        const std::vector<std::uint8_t> masks = bytesOf(skipping.sub_masks);
        tables.insert(tables.end(), masks.begin(), masks.end());
        for (int r = 1; r < ranks_; ++r)
            link_.send(MessageKind::kSkipTables, r, std::uint32_t(skipping.occupancy.size()), tables);
        return skipping;
    }

    // The tiles, handed out by rank 0's scheduler; returns the indices this rank rendered.
    void renderTiles(const distrib::TilePlan& plan, const distrib::PhaseProgress& progress) {
        plan_ = &plan;
        const int tiles_x = (params_.width + config_.tile - 1) / config_.tile;
        const int tiles_y = (params_.height + config_.tile - 1) / config_.tile;
        if (rank_ == 0) scheduler_.emplace(config_.schedule, tiles_x, tiles_y, ranks_);
        progress_ = progress;
        // Tiles known and their bricks asked for, ahead of the one being rendered, so that the
        // bricks of a burst arrive while the device renders the tiles before. More than one only
        // when the cache holds the whole volume: nothing is ever evicted then, so bricks asked
        // for early cannot push out those of the tile before (unpinAll unpins them too), and every
        // rank still asks for each brick once, as the in-process node does.
        const std::size_t ahead = slots_ >= bricks_ ? kTilesAhead : 1;
        std::deque<int> known;
        bool no_more = false;
        const auto refill = [&] {
            while (!no_more && known.size() < ahead) {
                const int index = nextTile();
                if (index < 0) {
                    no_more = true;
                    break;
                }
                requestBricks(plan.tile_bricks[index]);
                known.push_back(index);
            }
        };
        int pending = -1;  // the tile on the device, not yet taken
        refill();
        while (!known.empty()) {
            const int index = known.front();
            known.pop_front();
            awaitBricks(plan.tile_bricks[index]);
            if (pending >= 0) take(pending);
            backend_.enqueueTile(plan.tiles[index], pool_, cache_.pageTable());
            cache_.unpinAll();
            pending = index;
            refill();
        }
        if (pending >= 0) take(pending);
        // the end: once every rank has asked for a tile and got none, no brick request is left
        // anywhere (a rank asks for its next tile only with its bricks in), so all may stop
        // answering; until then each goes on serving the others
        barrier("the other ranks to finish their tiles");
    }

    // The tiles' pixels on rank 0, in `out` (a rank's own image holds its own tiles). Then a
    // second barrier, which rank 0 enters once it has them all: until it completes every rank
    // goes on passing messages on (--route-over-topology), so none is lost in a rank that ended.
    void gatherImage(Image& out) {
        backend_.finishFrame(out, &touched_);
        if (rank_ != 0) {
            for (int index : my_tiles_) {
                const Tile& t = plan_->tiles[index];
                std::vector<std::uint8_t> frame(distrib::kMessageHeaderBytes +
                                                std::size_t(t.width) * t.height * kPixelBytes);
                packTilePixels(out, t, frame.data() + distrib::kMessageHeaderBytes);
                link_.sendFrame(MessageKind::kTileResult, 0, std::uint32_t(index), std::move(frame));
            }
        } else {
            image_ = &out;
            for (auto& [index, pixels] : early_results_) placeTile(index, std::move(pixels));
            early_results_.clear();
            const int expected = static_cast<int>(plan_->tiles.size() - my_tiles_.size());
            waitIn(rank_report_.wait_end_s, [&] { return int(result_from_.size()) == expected; }, handler(), "the tiles' pixels",
                   [&] { return ranksMissingResults(); });
        }
        barrier("rank 0 to have every tile's pixels");
    }

    // A barrier on the control communicator, answering messages until every rank is in.
    void barrier(const std::string& what) {
        MPI_Request request;
        check(MPI_Ibarrier(session_.control(), &request), "MPI_Ibarrier");
        waitIn(
            rank_report_.wait_end_s,
            [&] {
                int done = 0;
                check(MPI_Test(&request, &done, MPI_STATUS_IGNORE), "MPI_Test (a barrier)");
                return done != 0;
            },
            handler(), what, [&] { return everyOther(); });
    }

    // Each rank's counts, its messages and its bricks touched, to rank 0 (outside the counted
    // messages); on rank 0 the whole run's report.
    distrib::ClusterReport finish(const distrib::TilePlan& plan, double real_s, double start_s, double frame_s) {
        rank_report_.messages_sent = link_.counters().messages_sent;
        rank_report_.bytes_sent = link_.counters().bytes_sent;
        rank_report_.messages_received = link_.counters().messages_received;
        rank_report_.bytes_received = link_.counters().bytes_received;
        rank_report_.messages_forwarded = link_.counters().messages_forwarded;
        rank_report_.wait_s = link_.counters().wait_s;
        rank_report_.busy_s = rank_report_.kernel_s + rank_report_.produce_s;
        rank_report_.real_s = real_s;
        report_.real_s = real_s;
        RankFinal mine;
        mine.node = report_;
        mine.rank = rank_report_;
        mine.sent = link_.sent();
        mine.tiles = tile_counts_;
        for (int b = 0; b < bricks_; ++b)
            if (brick_iterations_[b]) mine.iterations.push_back({b, brick_iterations_[b]});
        mine.touched = touched_;
        if (rank_ != 0) {
            const std::vector<std::uint8_t> bytes = encodeRankFinal(mine);
            MPI_Request request;
            check(MPI_Isend(bytes.data(), static_cast<int>(bytes.size()), MPI_BYTE, 0, kReportTag, session_.control(),
                            &request),
                  "MPI_Isend (the report)");
            link_.wait(
                [&] {
                    int done = 0;
                    check(MPI_Test(&request, &done, MPI_STATUS_IGNORE), "MPI_Test (the report)");
                    return done != 0;
                },
                handler(), "rank 0 to take its report", [] { return std::vector<int>{0}; });
            link_.flush(handler());
            distrib::ClusterReport r;
            r.nodes.push_back(report_);
            r.ranks.push_back(rank_report_);
            return r;
        }
        std::vector<RankFinal> all(static_cast<std::size_t>(ranks_));
        std::vector<std::uint8_t> got(static_cast<std::size_t>(ranks_), 0);
        all[0] = std::move(mine);
        got[0] = 1;
        for (int n = 1; n < ranks_; ++n) {
            int flag = 0;
            MPI_Status status;
            link_.wait(
                [&] {
                    check(MPI_Iprobe(MPI_ANY_SOURCE, kReportTag, session_.control(), &flag, &status), "MPI_Iprobe");
                    return flag != 0;
                },
                handler(), "the ranks' reports", [&] {
                    std::vector<int> out;
                    for (int r = 1; r < ranks_; ++r)
                        if (!got[std::size_t(r)]) out.push_back(r);
                    return out;
                });
            int count = 0;
            MPI_Get_count(&status, MPI_BYTE, &count);
            std::vector<std::uint8_t> bytes(static_cast<std::size_t>(count));
            check(MPI_Recv(bytes.data(), count, MPI_BYTE, status.MPI_SOURCE, kReportTag, session_.control(),
                           MPI_STATUS_IGNORE),
                  "MPI_Recv (a report)");
            all[std::size_t(status.MPI_SOURCE)] = decodeRankFinal(bytes, status.MPI_SOURCE);
            got[std::size_t(status.MPI_SOURCE)] = 1;
        }
        link_.flush(handler());
        RankFrame frame;
        frame.config = config_;
        frame.config.nodes = ranks_;
        frame.bricks = bricks_;
        frame.slots = slots_;
        frame.brick_bytes = brick_bytes_;
        frame.cell_minmax_bytes = distrib::cellMinMaxBytes(params_, layout_);
        frame.skip_table_bytes = skip_table_bytes_;
        frame.width = params_.width;
        frame.height = params_.height;
        frame.route_over_topology = route_over_topology_;
        return combineRankFinals(all, frame, plan, graph_, start_s, frame_s);
    }

private:
    // link_.wait, its time added to one of the report's kinds of waiting
    template <typename... Args>
    void waitIn(double& seconds, Args&&... args) {
        const auto t0 = Clock::now();
        link_.wait(std::forward<Args>(args)...);
        seconds += secondsSince(t0);
    }

    RankLink::Handler handler() {
        return [this](Envelope&& e) { handle(std::move(e)); };
    }

    void handle(Envelope&& e) {
        switch (e.kind) {
            case MessageKind::kBrickRequest: serve(e.from, static_cast<int>(e.id)); break;
            case MessageKind::kBrickReply: takeReply(static_cast<int>(e.id), std::move(e.frame)); break;
            case MessageKind::kTileRequest: assign(e.from); break;
            case MessageKind::kTileAssignment: assignment_ = e.id == kNoTile ? -1 : static_cast<int>(e.id); break;
            case MessageKind::kCellMinMax: gathered_[e.from] = valuesOf<float>(e.payload(), e.payloadSize()); break;
            case MessageKind::kSkipTables: {
                if (e.id > e.payloadSize()) throw RuntimeError("rank 0 sent skipping tables that do not add up");
                FrameSkipping s;
                s.occupancy.assign(e.payload(), e.payload() + e.id);
                s.sub_masks = valuesOf<std::uint32_t>(e.payload() + e.id, e.payloadSize() - e.id);
                tables_ = std::move(s);
                break;
            }
            case MessageKind::kTileResult: placeTile(static_cast<int>(e.id), std::move(e.frame)); break;
            case MessageKind::kBrickDelivery:
                throw RuntimeError("rank " + std::to_string(e.from) + " delivered a brick; MPI ranks start statically");
        }
    }

    // Makes bricks in this rank's cache from the source; `pin`: the current tile's. `scratch`
    // not null: the bricks into that slot instead, outside the cache (one at a time).
    ProducedBricks produce(const std::vector<int>& batch, bool pin, const int* scratch) {
        const auto t0 = Clock::now();
        std::vector<BrickPlacement> placements;
        for (int b : batch) {
            if (scratch) {
                placements.push_back({b, *scratch});
                continue;
            }
            const distrib::LruSlots::Placement p = cache_.insert(b);
            if (p.evicted >= 0) report_.evictions++;
            if (pin) cache_.pin(b);
            placements.push_back({b, p.slot});
        }
        ProducedBricks made = source_.produce(backend_, pool_, placements, cell_shift_);
        for (std::size_t k = 0; k < batch.size(); ++k) brick_iterations_[batch[k]] = made.brick_iterations[k];
        report_.produced += batch.size();
        rank_report_.produced += batch.size();
        rank_report_.produce_s += secondsSince(t0);
        return made;
    }

    void addCells(BrickCellMinMax& cells, int from, const std::vector<float>& values) {
        const distrib::BrickRange range = distrib::ownedBricks(from, bricks_, ranks_);
        const std::size_t per = std::size_t(distrib::cellMinMaxBytes(params_, layout_) / sizeof(float));
        if (values.size() != per * std::size_t(range.end - range.first))
            throw RuntimeError("rank " + std::to_string(from) + " sent the cell min/max of " +
                               std::to_string(values.size() / std::max<std::size_t>(1, per)) + " bricks, not " +
                               std::to_string(range.end - range.first));
        for (int b = range.first; b < range.end; ++b) cells.add(b, values.data() + per * std::size_t(b - range.first));
    }

    // The ranks 1.. that have not sent their part yet.
    template <typename Map>
    std::vector<int> unheard(const Map& heard) const {
        std::vector<int> out;
        for (int r = 1; r < ranks_; ++r)
            if (!heard.count(r)) out.push_back(r);
        return out;
    }
    std::vector<int> everyOther() const {
        std::vector<int> out;
        for (int r = 0; r < ranks_; ++r)
            if (r != rank_) out.push_back(r);
        return out;
    }

    // An owner answering a request: from its cache, or produced again (central storage).
    void serve(int from, int b) {
        if (b < 0 || b >= bricks_ || distrib::ownerOf(b, bricks_, ranks_) != rank_)
            throw RuntimeError("rank " + std::to_string(from) + " asked rank " + std::to_string(rank_) +
                               " for brick " + std::to_string(b) + ", which it does not own");
        const auto t0 = Clock::now();
        report_.served++;
        rank_report_.bricks_served++;
        int slot = cache_.slotOf(b);
        if (slot >= 0) {
            cache_.touch(b);
        } else {
            const bool room = cache_.residentCount() < cache_.slots() || !everySlotPinned();
            const int scratch = slots_;
            produce({b}, false, room ? nullptr : &scratch);
            slot = room ? cache_.slotOf(b) : scratch;
        }
        std::vector<std::uint8_t> frame(distrib::kMessageHeaderBytes + brick_bytes_);
        backend_.readBrickInto(pool_, slot, frame.data() + distrib::kMessageHeaderBytes);
        link_.sendFrame(MessageKind::kBrickReply, from, std::uint32_t(b), std::move(frame));
        rank_report_.serve_s += secondsSince(t0);
    }

    bool everySlotPinned() const {
        for (int s = 0; s < cache_.slots(); ++s)
            if (!cache_.isPinned(cache_.brickIn(s))) return false;
        return true;
    }

    // Rank 0's scheduler, for rank `from`.
    void assign(int from) {
        if (!scheduler_) throw RuntimeError("rank " + std::to_string(from) + " asked rank " + std::to_string(rank_) +
                                            " for a tile; rank 0 hands them out");
        const int index = scheduler_->next(from);
        if (index >= 0) {
            countAssigned();
            assigned_to_[index] = from;
        }
        link_.send(MessageKind::kTileAssignment, from, index < 0 ? kNoTile : std::uint32_t(index), {});
    }

    void countAssigned() {
        ++assigned_;
        if (progress_) progress_(double(assigned_) / double(plan_->tiles.size()));
    }

    // The next tile: rank 0 asks its scheduler; the others ask rank 0, one tile ahead (the request
    // for the next goes out as soon as this one is known, so that its answer is there when this
    // tile is done: the same requests, without the round trip between tiles).
    int nextTile() {
        if (rank_ == 0) {
            const int index = scheduler_->next(0);
            if (index >= 0) countAssigned();
            return index;
        }
        if (!asked_) link_.send(MessageKind::kTileRequest, 0, 0, {});
        waitIn(rank_report_.wait_tile_s, [&] { return assignment_.has_value(); }, handler(), "a tile",
               [] { return std::vector<int>{0}; });
        const int index = *assignment_;
        assignment_.reset();
        asked_ = index >= 0;
        if (asked_) link_.send(MessageKind::kTileRequest, 0, 0, {});
        return index;
    }

    // A tile's bricks asked for: requests to the owners of those it lacks, and this rank's own
    // produced again when it no longer holds them; each goes into a slot at once (pinned), and a
    // reply is written into its slot as it arrives (handle). The cache changes in the in-process
    // nodes' order (vsm.cpp), so static schedules count the same messages.
    void requestBricks(const std::vector<int>& bricks) {
        std::vector<int> own;
        for (int b : bricks) {
            report_.bricks_requested++;
            if (cache_.slotOf(b) >= 0) {  // resident, or on its way (asked for a tile before)
                report_.hits++;
                cache_.touch(b);
                cache_.pin(b);
                continue;
            }
            report_.misses++;
            const int owner = distrib::ownerOf(b, bricks_, ranks_);
            if (owner == rank_) {
                own.push_back(b);
                continue;
            }
            const distrib::LruSlots::Placement p = cache_.insert(b);
            if (p.evicted >= 0) report_.evictions++;
            cache_.pin(b);
            awaited_[b] = p.slot;
            link_.send(MessageKind::kBrickRequest, owner, std::uint32_t(b), {});
        }
        for (std::size_t first = 0; first < own.size(); first += kProduceBatch)
            produce(std::vector<int>(own.begin() + first, own.begin() + std::min(own.size(), first + kProduceBatch)),
                    true, nullptr);
    }

    // Until every brick of the tile is in.
    void awaitBricks(const std::vector<int>& bricks) {
        const auto missing = [&] {
            std::vector<int> owners;
            for (int b : bricks)
                if (awaited_.count(b)) owners.push_back(distrib::ownerOf(b, bricks_, ranks_));
            return owners;
        };
        waitIn(rank_report_.wait_brick_s, [&] { return missing().empty(); }, handler(), "a brick", missing);
    }

    void takeReply(int b, std::vector<std::uint8_t>&& frame) {
        const auto slot = awaited_.find(b);
        if (slot == awaited_.end())
            throw RuntimeError("rank " + std::to_string(rank_) + " got brick " + std::to_string(b) +
                               ", which it did not ask for");
        backend_.writeBrick(pool_, slot->second, std::move(frame), distrib::kMessageHeaderBytes);
        rank_report_.bricks_fetched++;
        awaited_.erase(slot);
    }

    // The oldest tile's counts, answering messages while the device renders it.
    void take(int index) {
        waitIn(rank_report_.wait_device_s, [&] { return backend_.tileReady(); }, handler(), "its own device",
               [] { return std::vector<int>{}; });
        const TileCounts c = backend_.takeTile();
        const Tile& tile = plan_->tiles[index];
        distrib::WorkCounts w;
        w.rays = std::uint64_t(tile.width) * tile.height;
        w.samples = c.samples;
        w.skipped = c.skipped;
        w.cells = c.cells;
        report_.tiles++;
        report_.work.rays += w.rays;
        report_.work.samples += w.samples;
        report_.work.skipped += w.skipped;
        report_.work.cells += w.cells;
        rank_report_.tiles++;
        rank_report_.samples += w.samples;
        rank_report_.kernel_s += c.seconds;
        my_tiles_.push_back(index);
        tile_counts_.push_back({index, w, c.seconds});
    }

    // `frame`: the tile-result message, header first.
    void placeTile(int index, std::vector<std::uint8_t>&& frame) {
        if (!image_ && plan_ && rank_ == 0) {  // before rank 0's own frame is read back: kept for then
            early_results_.emplace_back(index, std::move(frame));
            return;
        }
        const std::size_t bytes = frame.size() - distrib::kMessageHeaderBytes;
        if (!image_ || index < 0 || index >= int(plan_->tiles.size()))
            throw RuntimeError("rank 0 got pixels of tile " + std::to_string(index) + " it cannot place");
        const Tile& t = plan_->tiles[index];
        if (bytes != std::size_t(t.width) * t.height * kPixelBytes)
            throw RuntimeError("rank 0 got " + std::to_string(bytes) + " bytes for tile " + std::to_string(index));
        unpackTilePixels(frame.data() + distrib::kMessageHeaderBytes, t, *image_);
        result_from_.push_back(index);
    }

    // The ranks whose tiles' pixels have not all arrived.
    std::vector<int> ranksMissingResults() const {
        std::vector<std::uint8_t> got(plan_->tiles.size(), 0);
        for (int index : result_from_) got[std::size_t(index)] = 1;
        std::set<int> missing;
        for (const auto& [index, rank] : assigned_to_)
            if (!got[std::size_t(index)]) missing.insert(rank);
        return {missing.begin(), missing.end()};
    }

    const Session& session_;
    RenderBackend& backend_;
    const distrib::ClusterConfig& config_;
    const BrickSource& source_;
    const FvRenderParams& params_;
    const BrickLayout& layout_;
    int rank_, ranks_, bricks_;
    std::uint64_t brick_bytes_;
    int cell_shift_;
    int slots_;
    topology::Graph graph_;
    RankLink link_;
    distrib::LruSlots cache_;
    int pool_;
    int own_first_ = 0, own_end_ = 0;
    std::vector<std::uint64_t> brick_iterations_;
    distrib::NodeReport report_;
    distrib::RankReport rank_report_;
    // what messages bring
    std::map<int, int> awaited_;  // bricks asked for, not yet in: brick -> slot
    std::optional<int> assignment_;
    bool asked_ = false;  // a tile request is out
    std::map<int, std::vector<float>> gathered_;
    std::optional<FrameSkipping> tables_;
    // the frame
    const distrib::TilePlan* plan_ = nullptr;
    std::optional<distrib::TileScheduler> scheduler_;
    distrib::PhaseProgress progress_;
    int assigned_ = 0;
    std::map<int, int> assigned_to_;  // rank 0: tile -> the rank it went to
    std::vector<int> my_tiles_;
    std::vector<RankFinal::Tile> tile_counts_;
    Image* image_ = nullptr;
    std::vector<std::pair<int, std::vector<std::uint8_t>>> early_results_;
    std::vector<int> result_from_;  // rank 0: the tiles whose pixels have arrived
    std::vector<std::uint8_t> touched_;
    std::uint64_t skip_table_bytes_ = 0;
    bool route_over_topology_ = false;
};

}  // namespace

distrib::ClusterReport renderOnRanks(const Session& session, RenderBackend& backend,
                                     const distrib::ClusterConfig& config_in, const BrickSource& source,
                                     const FvRenderParams& params, const std::vector<FvLutEntry>& lut,
                                     const std::vector<float4>& palette, Image& out, const RankOptions& options,
                                     const distrib::PhaseProgress& produce_progress,
                                     const distrib::PhaseProgress& frame_progress) {
    const auto t0 = Clock::now();
    distrib::ClusterConfig config = config_in;
    config.nodes = session.size();
    const BrickLayout layout = brickLayout({params.dims_x, params.dims_y, params.dims_z}, backend.brickSize());
    distrib::checkClusterConfig(config, layout, backend.memory());
    const int slots = distrib::cacheSlots(config, layout, backend.memory());
    backend.prepareKernels(params);
    RankNode node(session, backend, config, source, params, layout, slots, options);

    const auto t_start = Clock::now();
    const FrameSkipping skipping = node.start(lut, produce_progress);
    const double start_s = secondsSince(t_start);

    const auto t_frame = Clock::now();
    const distrib::TilePlan plan = distrib::planTiles(params, layout, skipping, config.tile);
    distrib::checkTilesFit(slots, distrib::brickBytes(layout), plan.tiles, plan.tile_bricks);
    backend.beginFrame(params, lut, palette, skipping);
    node.renderTiles(plan, frame_progress);
    node.gatherImage(out);
    const double frame_s = secondsSince(t_frame);
    return node.finish(plan, secondsSince(t0), start_s, frame_s);
}

}  // namespace fracvol::mpi
