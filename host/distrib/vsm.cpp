#include "host/distrib/vsm.h"

#include <algorithm>

#include "host/distrib/owner.h"

namespace fracvol::distrib {

namespace {
// Bricks produced per call: enough to fill the device, little scratch memory.
constexpr int kProduceBatch = 32;
}  // namespace

VirtualSharedMemory::VirtualSharedMemory(std::vector<Node>& nodes, int bricks, std::uint64_t brick_bytes,
                                         Transport& transport, BrickMover& mover, const WorkCosts& costs)
    : nodes_(nodes), bricks_(bricks), brick_bytes_(brick_bytes), transport_(transport), mover_(mover), costs_(costs) {}

double VirtualSharedMemory::produce(int n, const std::vector<int>& bricks, bool pin, bool as_work) {
    Node& node = nodes_[n];
    double seconds = 0;
    const int batch = std::min(kProduceBatch, node.cache.slots());
    for (std::size_t first = 0; first < bricks.size(); first += batch) {
        std::vector<SlotPlacement> placements;
        for (std::size_t i = first; i < std::min(bricks.size(), first + batch); ++i) {
            const LruSlots::Placement p = node.cache.insert(bricks[i]);
            if (p.evicted >= 0) node.report.evictions++;
            if (pin) node.cache.pin(bricks[i]);
            placements.push_back({bricks[i], p.slot});
        }
        WorkCounts w;
        for (std::uint64_t its : mover_.produce(n, placements)) w.iterations += its;
        iterations_ += w.iterations;
        node.report.produced += placements.size();
        seconds += workSeconds(costs_, w, 0);
    }
    if (as_work) node.report.produce_s += seconds;
    return seconds;
}

double VirtualSharedMemory::deliver(int from, int to, int b, double t) {
    Node& owner = nodes_[to];
    int slot = owner.cache.slotOf(b);
    if (slot < 0) {
        const LruSlots::Placement p = owner.cache.insert(b);
        if (p.evicted >= 0) owner.report.evictions++;
        slot = p.slot;
    }
    mover_.copy(from, nodes_[from].cache.slotOf(b), to, slot);
    return transport_.send({MessageKind::kBrickDelivery, from, to, brick_bytes_}, t);
}

double VirtualSharedMemory::fetch(int n, const std::vector<int>& bricks, double t) {
    Node& node = nodes_[n];
    std::vector<int> missing;
    for (int b : bricks) {
        node.report.bricks_requested++;
        if (node.cache.slotOf(b) >= 0) {
            node.report.hits++;
            node.cache.touch(b);
            node.cache.pin(b);
        } else {
            node.report.misses++;
            missing.push_back(b);
        }
    }
    std::vector<int> own;  // bricks of its own block it no longer holds: central storage again
    double arrived = t;
    const int N = static_cast<int>(nodes_.size());
    for (int b : missing) {
        const int o = ownerOf(b, bricks_, N);
        if (o == n) {
            own.push_back(b);
            continue;
        }
        double at = transport_.send({MessageKind::kBrickRequest, n, o, 0}, t);
        Node& owner = nodes_[o];
        int slot = owner.cache.slotOf(b);
        if (slot < 0) {
            at += produce(o, {b}, false, false);  // the owner asks central storage for it
            slot = owner.cache.slotOf(b);
        } else {
            owner.cache.touch(b);
        }
        owner.report.served++;
        const LruSlots::Placement p = node.cache.insert(b);
        if (p.evicted >= 0) node.report.evictions++;
        node.cache.pin(b);
        mover_.copy(o, slot, n, p.slot);
        arrived = std::max(arrived, transport_.send({MessageKind::kBrickReply, o, n, brick_bytes_}, at));
    }
    const double own_done = own.empty() ? t : t + produce(n, own, true);
    return std::max(arrived, own_done);
}

}  // namespace fracvol::distrib
