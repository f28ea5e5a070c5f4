#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "host/distrib/lru_slots.h"
#include "host/distrib/owner.h"
#include "host/distrib/scheduler.h"
#include "host/distrib/sim_clock.h"
#include "host/distrib/traffic.h"
#include "topology/generators.h"

namespace fracvol::distrib {
namespace {

// ---- owner ----

// Truth: the blocks partition 0..brick_count-1 in node order, sizes differ by at most one (the
// larger ones first), and ownerOf names the node whose block holds the brick.
TEST(Owner, BlocksPartitionBricksAndAgreeWithOwnerOf) {
    for (int brick_count : {0, 1, 2, 3, 7, 16, 17, 100, 1023}) {
        for (int nodes : {1, 2, 3, 4, 5, 8, 16, 63, 200}) {
            SCOPED_TRACE("brick_count=" + std::to_string(brick_count) + " nodes=" + std::to_string(nodes));
            int expected_first = 0;
            int min_size = brick_count + 1;
            int max_size = -1;
            int previous_size = brick_count + 1;
            for (int node = 0; node < nodes; ++node) {
                const BrickRange range = ownedBricks(node, brick_count, nodes);
                ASSERT_EQ(range.first, expected_first) << "node " << node;  // contiguous, in order
                ASSERT_LE(range.first, range.end) << "node " << node;
                EXPECT_LE(range.size(), previous_size) << "node " << node;  // larger blocks first
                previous_size = range.size();
                min_size = std::min(min_size, range.size());
                max_size = std::max(max_size, range.size());
                for (int brick = range.first; brick < range.end; ++brick) {
                    ASSERT_EQ(ownerOf(brick, brick_count, nodes), node) << "brick " << brick;
                }
                expected_first = range.end;
            }
            EXPECT_EQ(expected_first, brick_count);  // covers everything, so each brick has one owner
            EXPECT_LE(max_size - min_size, 1);
            if (nodes > brick_count) {
                EXPECT_EQ(min_size, 0);
            }
        }
    }
}

// Truth: a hand-computed case, 10 bricks on 4 nodes -> 3, 3, 2, 2.
TEST(Owner, HandComputedTenOnFour) {
    const std::vector<int> expected{0, 0, 0, 1, 1, 1, 2, 2, 3, 3};
    for (int brick = 0; brick < 10; ++brick)
        EXPECT_EQ(ownerOf(brick, 10, 4), expected[static_cast<std::size_t>(brick)]);
    EXPECT_EQ(ownedBricks(2, 10, 4).first, 6);
    EXPECT_EQ(ownedBricks(2, 10, 4).end, 8);
}

TEST(Owner, RejectsBadArguments) {
    EXPECT_THROW(ownerOf(0, 4, 0), std::invalid_argument);
    EXPECT_THROW(ownerOf(-1, 4, 2), std::invalid_argument);
    EXPECT_THROW(ownerOf(4, 4, 2), std::invalid_argument);
    EXPECT_THROW(ownedBricks(0, 4, 0), std::invalid_argument);
    EXPECT_THROW(ownedBricks(2, 4, 2), std::invalid_argument);
    EXPECT_THROW(ownedBricks(0, -1, 2), std::invalid_argument);
}

// ---- LRU slots ----

// Truth: pageTable, slotOf and brickIn describe the same bijection between resident bricks and
// occupied slots.
void expectConsistent(const LruSlots& lru) {
    int resident = 0;
    for (int brick = 0; brick < lru.brickCount(); ++brick) {
        const int slot = lru.slotOf(brick);
        EXPECT_EQ(lru.pageTable()[static_cast<std::size_t>(brick)], slot) << "brick " << brick;
        if (slot >= 0) {
            ++resident;
            EXPECT_EQ(lru.brickIn(slot), brick) << "brick " << brick << " slot " << slot;
        }
    }
    for (int slot = 0; slot < lru.slots(); ++slot) {
        const int brick = lru.brickIn(slot);
        if (brick >= 0) {
            EXPECT_EQ(lru.slotOf(brick), slot) << "slot " << slot;
        }
    }
    EXPECT_EQ(resident, lru.residentCount());
    EXPECT_EQ(static_cast<int>(lru.pageTable().size()), lru.brickCount());
}

// Truth: a hand-traced access sequence on 3 slots. An access hits (touch) when resident, else
// inserts; the expected slot and evicted brick of every miss are written by hand.
TEST(LruSlots, HandTracedSequenceEvictsExpectedBricks) {
    LruSlots lru(10, 3);
    struct Step {
        int brick;
        bool hit;
        int slot;     // where the brick ends up
        int evicted;  // -1 for a hit or a free slot
    };
    // Recency after each step, least recent first, in the comments.
    const std::vector<Step> steps{
        {5, false, 0, -1},  // 5
        {2, false, 1, -1},  // 5 2
        {7, false, 2, -1},  // 5 2 7
        {5, true, 0, -1},   // 2 7 5
        {9, false, 1, 2},   // 7 5 9
        {1, false, 2, 7},   // 5 9 1
        {9, true, 1, -1},   // 5 1 9
        {2, false, 0, 5},   // 1 9 2
        {3, false, 2, 1},   // 9 2 3
        {2, true, 0, -1},   // 9 3 2
        {4, false, 1, 9},   // 3 2 4
    };
    std::uint64_t misses = 0;
    for (std::size_t i = 0; i < steps.size(); ++i) {
        const Step& s = steps[i];
        SCOPED_TRACE("step " + std::to_string(i) + " brick " + std::to_string(s.brick));
        ASSERT_EQ(lru.slotOf(s.brick) >= 0, s.hit);
        if (s.hit) {
            lru.touch(s.brick);
        } else {
            const auto placed = lru.insert(s.brick);
            EXPECT_EQ(placed.slot, s.slot);
            EXPECT_EQ(placed.evicted, s.evicted);
            ++misses;
        }
        EXPECT_EQ(lru.slotOf(s.brick), s.slot);
        expectConsistent(lru);
    }
    EXPECT_EQ(lru.insertions(), misses);
    EXPECT_EQ(lru.evictions(), misses - 3);
}

// Truth: pinned bricks are skipped even when least recently used; after unpinAll they are
// ordinary again; when every slot is pinned insert throws and changes nothing.
TEST(LruSlots, PinnedBricksAreSkippedAndAllPinnedThrows) {
    LruSlots lru(10, 3);
    lru.insert(0);  // slot 0
    lru.insert(1);  // slot 1
    lru.insert(2);  // slot 2; recency 0 1 2
    lru.pin(0);
    lru.pin(1);
    EXPECT_TRUE(lru.isPinned(0));
    auto placed = lru.insert(3);  // 0 and 1 pinned: the LRU unpinned brick is 2
    EXPECT_EQ(placed.slot, 2);
    EXPECT_EQ(placed.evicted, 2);
    expectConsistent(lru);
    lru.pin(3);
    EXPECT_THROW(lru.insert(4), std::logic_error);
    EXPECT_EQ(lru.slotOf(4), -1);
    EXPECT_EQ(lru.residentCount(), 3);
    expectConsistent(lru);
    lru.unpinAll();
    EXPECT_FALSE(lru.isPinned(0));
    placed = lru.insert(4);  // recency 0 1 3: brick 0 goes
    EXPECT_EQ(placed.slot, 0);
    EXPECT_EQ(placed.evicted, 0);
    expectConsistent(lru);
}

TEST(LruSlots, RejectsMisuse) {
    EXPECT_THROW(LruSlots(10, 0), std::invalid_argument);
    LruSlots lru(4, 2);
    EXPECT_THROW(lru.touch(1), std::logic_error);
    EXPECT_THROW(lru.pin(1), std::logic_error);
    lru.insert(1);
    EXPECT_THROW(lru.insert(1), std::logic_error);
    EXPECT_THROW(lru.slotOf(4), std::invalid_argument);
    EXPECT_THROW(lru.brickIn(2), std::invalid_argument);
    EXPECT_EQ(lru.brickIn(1), -1);
}

// ---- traffic ----

// Truth: on the chain 0-1-2-3, a brick request 0 -> 3 (header only) and its reply 3 -> 0 (header
// plus B) each cross all three links; the sender pays hops x bytes; nodes 1 and 2 forward both.
TEST(Traffic, BrickRoundTripOnFourChain) {
    constexpr std::uint64_t kB = 4096;
    Traffic traffic(topology::makeChain(4));
    EXPECT_EQ(traffic.send({MessageKind::kBrickRequest, 0, 3, 0}), 3);
    EXPECT_EQ(traffic.send({MessageKind::kBrickReply, 3, 0, kB}), 3);

    ASSERT_EQ(traffic.links().size(), 3u);
    for (std::size_t i = 0; i < 3; ++i) {
        const LinkTraffic& link = traffic.links()[i];
        EXPECT_EQ(link.a, static_cast<int>(i));
        EXPECT_EQ(link.b, static_cast<int>(i) + 1);
        EXPECT_EQ(link.messages, 2u) << "link " << i;
        EXPECT_EQ(link.bytes, 16u + 16u + kB) << "link " << i;
    }
    const auto& n = traffic.nodes();
    EXPECT_EQ(n[0].hop_bytes, 3u * 16u);
    EXPECT_EQ(n[3].hop_bytes, 3u * (16u + kB));
    EXPECT_EQ(n[0].messages_sent, 1u);
    EXPECT_EQ(n[0].bytes_sent, 16u);
    EXPECT_EQ(n[0].messages_received, 1u);
    EXPECT_EQ(n[0].bytes_received, 16u + kB);
    EXPECT_EQ(n[3].bytes_sent, 16u + kB);
    EXPECT_EQ(n[3].bytes_received, 16u);
    for (int mid : {1, 2}) {
        EXPECT_EQ(n[static_cast<std::size_t>(mid)].messages_forwarded, 2u) << "node " << mid;
        EXPECT_EQ(n[static_cast<std::size_t>(mid)].messages_sent, 0u) << "node " << mid;
        EXPECT_EQ(n[static_cast<std::size_t>(mid)].hop_bytes, 0u) << "node " << mid;
    }
    EXPECT_EQ(n[0].messages_forwarded + n[3].messages_forwarded, 0u);

    EXPECT_EQ(traffic.totalMessages(), 2u);
    EXPECT_EQ(traffic.totalBytes(), 16u + 16u + kB);
    EXPECT_EQ(traffic.totalHopBytes(), 3u * (16u + 16u + kB));
    std::uint64_t link_bytes = 0;
    for (const auto& link : traffic.links()) link_bytes += link.bytes;
    EXPECT_EQ(link_bytes, traffic.totalHopBytes());  // every hop is one link's load
    EXPECT_EQ(traffic.kind(MessageKind::kBrickRequest).messages, 1u);
    EXPECT_EQ(traffic.kind(MessageKind::kBrickRequest).bytes, 16u);
    EXPECT_EQ(traffic.kind(MessageKind::kBrickReply).bytes, 16u + kB);
    EXPECT_EQ(traffic.kind(MessageKind::kTileResult).messages, 0u);

    // A node's own brick travels nowhere.
    EXPECT_EQ(traffic.send({MessageKind::kBrickRequest, 2, 2, 0}), 0);
    EXPECT_EQ(traffic.totalMessages(), 2u);
    EXPECT_EQ(traffic.nodes()[2].messages_sent, 0u);
}

TEST(Traffic, RoutesLinksAndBadNodes) {
    Traffic traffic(topology::makeRing(6));
    EXPECT_EQ(traffic.hops(0, 3), 3);
    EXPECT_EQ(traffic.hops(0, 5), 1);
    EXPECT_EQ(traffic.route(0, 2), (std::vector<int>{0, 1, 2}));
    EXPECT_EQ(traffic.linkIndex(5, 0), traffic.linkIndex(0, 5));
    EXPECT_GE(traffic.linkIndex(0, 5), 0);
    EXPECT_EQ(traffic.linkIndex(0, 2), -1);
    EXPECT_EQ(traffic.linkIndex(-1, 2), -1);
    EXPECT_THROW(traffic.send({MessageKind::kTileRequest, 0, 6, 0}), std::invalid_argument);
    EXPECT_THROW(traffic.hops(-1, 0), std::invalid_argument);
    EXPECT_EQ(messageKindName(MessageKind::kTileAssignment), "tile-assignment");
}

// ---- scheduler ----

// Drains the scheduler by asking nodes in round-robin order until every node gets -1; returns
// the tiles each node got.
std::vector<std::vector<int>> drain(TileScheduler& scheduler, int nodes) {
    std::vector<std::vector<int>> got(static_cast<std::size_t>(nodes));
    std::vector<bool> done(static_cast<std::size_t>(nodes), false);
    int active = nodes;
    while (active > 0) {
        for (int node = 0; node < nodes; ++node) {
            if (done[static_cast<std::size_t>(node)]) continue;
            const int tile = scheduler.next(node);
            if (tile < 0) {
                done[static_cast<std::size_t>(node)] = true;
                --active;
            } else {
                got[static_cast<std::size_t>(node)].push_back(tile);
            }
        }
    }
    return got;
}

// Truth: every schedule hands out each tile exactly once and then -1; static gives contiguous,
// balanced blocks in order; interleaved gives tile i to node i % N.
TEST(TileScheduler, EveryTileOnceForEverySchedule) {
    for (Schedule schedule : {Schedule::kStatic, Schedule::kInterleaved, Schedule::kDynamic}) {
        for (auto [tx, ty] : std::vector<std::pair<int, int>>{{1, 1}, {4, 4}, {5, 3}, {7, 1}, {1, 9}, {16, 12}}) {
            for (int nodes : {1, 2, 3, 4, 7, 16, 200}) {
                SCOPED_TRACE(std::string(scheduleName(schedule)) + " " + std::to_string(tx) + "x" + std::to_string(ty) +
                             " nodes=" + std::to_string(nodes));
                TileScheduler scheduler(schedule, tx, ty, nodes);
                const int tiles = tx * ty;
                ASSERT_EQ(scheduler.tileCount(), tiles);
                const auto got = drain(scheduler, nodes);
                std::vector<int> times(static_cast<std::size_t>(tiles), 0);
                for (const auto& list : got) {
                    for (int tile : list) {
                        ASSERT_GE(tile, 0);
                        ASSERT_LT(tile, tiles);
                        ++times[static_cast<std::size_t>(tile)];
                    }
                }
                for (int t = 0; t < tiles; ++t) EXPECT_EQ(times[static_cast<std::size_t>(t)], 1) << "tile " << t;
                EXPECT_EQ(scheduler.remaining(), 0);
                for (int node = 0; node < nodes; ++node) EXPECT_EQ(scheduler.next(node), -1) << "node " << node;

                std::size_t min_size = got[0].size();
                std::size_t max_size = 0;
                int expected_first = 0;
                for (int node = 0; node < nodes; ++node) {
                    const auto& list = got[static_cast<std::size_t>(node)];
                    min_size = std::min(min_size, list.size());
                    max_size = std::max(max_size, list.size());
                    if (schedule == Schedule::kDynamic) {
                        EXPECT_TRUE(scheduler.assignedTiles(node).empty());
                        continue;
                    }
                    EXPECT_EQ(scheduler.assignedTiles(node), list) << "node " << node;
                    for (std::size_t k = 0; k < list.size(); ++k) {
                        const int expected = schedule == Schedule::kStatic ? expected_first + static_cast<int>(k)
                                                                           : node + static_cast<int>(k) * nodes;
                        EXPECT_EQ(list[k], expected) << "node " << node << " k " << k;
                    }
                    expected_first += static_cast<int>(list.size());
                }
                if (schedule != Schedule::kDynamic) {
                    EXPECT_LE(max_size - min_size, 1u);
                }
            }
        }
    }
}

// Truth: a hand-traced dynamic run on 4x4 tiles and 2 nodes (static blocks: node 0 rows 0-1,
// node 1 rows 2-3). Layout:
//    0  1  2  3
//    4  5  6  7
//    8  9 10 11
//   12 13 14 15
TEST(TileScheduler, DynamicPrefersAdjacentTilesHandTraced) {
    TileScheduler scheduler(Schedule::kDynamic, 4, 4, 2);
    const std::vector<std::pair<int, int>> requests{
        {0, 0},   // first tile of its block
        {1, 8},   // first tile of its block
        {0, 1},   // right of 0
        {0, 2},   // right of 1
        {0, 3},   // right of 2
        {0, 7},   // 3 has no right; down
        {1, 9},   // right of 8
        {0, 6},   // 7: no right; down 11 is node 1's block; left
        {0, 5},   // 6: right 7 taken, down 10 not its block; left
        {0, 4},   // left of 5
        {1, 10},  // right of 9
        {1, 11},  // right of 10
        {1, 15},  // 11: no right; down
        {1, 14},  // 15: no right, no down; left
        {1, 13},  // left of 14
        {0, 12},  // 4: its block is done, no free neighbour; steals from node 1, the only block with
                  // a free tile: the middle of what is left (12..15 from 12: 14, taken, so 12)
        {0, -1},  // all taken
        {1, -1},
    };
    for (std::size_t i = 0; i < requests.size(); ++i) {
        EXPECT_EQ(scheduler.next(requests[i].first), requests[i].second)
            << "request " << i << " node " << requests[i].first;
    }
    EXPECT_EQ(scheduler.remaining(), 0);
}

// Truth: a node whose block is done takes a free neighbour of its last tile anywhere, and without
// one steals from the block with the most free tiles (ties: the lowest id). 4x2 tiles, 4 nodes,
// blocks {0,1} {2,3} {4,5} {6,7}:
//   0 1 2 3
//   4 5 6 7
TEST(TileScheduler, DynamicStealsFromTheFullestBlockHandTraced) {
    TileScheduler scheduler(Schedule::kDynamic, 4, 2, 4);
    const std::vector<std::pair<int, int>> requests{
        {0, 0},  {1, 2},  {2, 4}, {3, 6}, {3, 7},  // right of 6, in its block
        {3, 3},  // 7: block done; no right, no down, left 6 taken; up 3 (node 1's)
        {3, 1},  // 3: no free neighbour; blocks with a free tile: node 0 (1) and node 2 (5), one each:
                 // node 0, the lower id
        {3, 5},  // 1: right 2 taken; down 5
        {0, -1}, {3, -1},
    };
    for (std::size_t i = 0; i < requests.size(); ++i) {
        EXPECT_EQ(scheduler.next(requests[i].first), requests[i].second) << "request " << i;
    }
}

TEST(TileScheduler, NamesRoundTripAndBadArguments) {
    for (Schedule s : {Schedule::kStatic, Schedule::kInterleaved, Schedule::kDynamic}) {
        EXPECT_EQ(parseSchedule(scheduleName(s)), s);
    }
    EXPECT_EQ(scheduleName(Schedule::kInterleaved), "interleaved");
    EXPECT_EQ(parseSchedule("Static"), std::nullopt);
    EXPECT_EQ(parseSchedule(""), std::nullopt);
    EXPECT_THROW(TileScheduler(Schedule::kStatic, 0, 4, 2), std::invalid_argument);
    EXPECT_THROW(TileScheduler(Schedule::kStatic, 4, 4, 0), std::invalid_argument);
    TileScheduler scheduler(Schedule::kStatic, 2, 2, 2);
    EXPECT_THROW(scheduler.next(2), std::invalid_argument);
}

// ---- simulated time ----

NetworkModel testModel(bool contention) { return {"test", 1e-3, 1000.0, contention}; }

// Truth: store-and-forward over two hops costs 2 x (latency + bytes / bandwidth).
TEST(LinkClock, OneMessageOnThreeChain) {
    LinkClock clock(topology::makeChain(3), testModel(true));
    const double arrival = clock.transfer({0, 1, 2}, 500, 10.0);
    EXPECT_DOUBLE_EQ(arrival, 10.0 + 2 * (1e-3 + 0.5));
    EXPECT_DOUBLE_EQ(clock.busySeconds(), 2 * 0.5);
    EXPECT_DOUBLE_EQ(clock.transfer({2}, 500, 3.0), 3.0);
}

// Truth: with contention two simultaneous messages on one directed link serialise (the second
// arrives bytes / bandwidth later); without contention, or in opposite directions, they don't.
TEST(LinkClock, ContentionSerialisesOneDirectionOnly) {
    const auto chain = topology::makeChain(2);
    {
        LinkClock clock(chain, testModel(true));
        const double first = clock.transfer({0, 1}, 500, 0.0);
        const double second = clock.transfer({0, 1}, 500, 0.0);
        EXPECT_DOUBLE_EQ(first, 1e-3 + 0.5);
        EXPECT_DOUBLE_EQ(second, first + 0.5);
        const double back = clock.transfer({1, 0}, 500, 0.0);
        EXPECT_DOUBLE_EQ(back, first);
    }
    {
        LinkClock clock(chain, testModel(false));
        const double first = clock.transfer({0, 1}, 500, 0.0);
        EXPECT_DOUBLE_EQ(clock.transfer({0, 1}, 500, 0.0), first);
    }
}

TEST(LinkClock, RejectsBadRoutesAndModels) {
    LinkClock clock(topology::makeChain(3), testModel(true));
    EXPECT_THROW(clock.transfer({}, 1, 0.0), std::invalid_argument);
    EXPECT_THROW(clock.transfer({0, 2}, 1, 0.0), std::invalid_argument);
    EXPECT_THROW(clock.transfer({0, 1, 7}, 1, 0.0), std::invalid_argument);
    EXPECT_DOUBLE_EQ(clock.busySeconds(), 0.0);  // a refused route occupies nothing
    EXPECT_THROW(LinkClock(topology::makeChain(2), NetworkModel{"zero", 0.0, 0.0}), std::invalid_argument);
}

// Truth: preset names round-trip and carry the documented figures.
TEST(NetworkPreset, NamesRoundTrip) {
    for (const NetworkModel& model : {transputerNetwork(), clusterNetwork()}) {
        const auto found = networkPreset(model.name);
        ASSERT_TRUE(found.has_value()) << model.name;
        EXPECT_EQ(found->name, model.name);
        EXPECT_EQ(found->link_bytes_per_s, model.link_bytes_per_s);
    }
    EXPECT_EQ(transputerNetwork().name, "transputer");
    EXPECT_DOUBLE_EQ(transputerNetwork().link_bytes_per_s, 1.7e6);
    EXPECT_DOUBLE_EQ(clusterNetwork().link_bytes_per_s, 12.5e9);
    EXPECT_FALSE(networkPreset("infiniband").has_value());
    EXPECT_FALSE(networkPreset("").has_value());
}

}  // namespace
}  // namespace fracvol::distrib
