#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <utility>
#include <vector>

#include "topology/graph.h"
#include "topology/routing.h"

namespace fracvol::distrib {

// The last three belong to the start: after producing its bricks a node sends their cell min/max to
// node 0, which sends every node the frame's skipping tables (no tile can know its bricks before);
// a brick produced by another node than its owner (a dynamic start) is delivered to the owner.
enum class MessageKind {
    kBrickRequest,
    kBrickReply,
    kTileRequest,
    kTileAssignment,
    kTileResult,
    kCellMinMax,
    kSkipTables,
    kBrickDelivery
};
inline constexpr std::size_t kMessageKindCount = 8;

// "brick-request", "brick-reply", "tile-request", "tile-assignment", "tile-result".
std::string_view messageKindName(MessageKind kind);

// Every message carries kind, from, to and an id as four uint32; a brick reply adds the brick's
// bytes and a tile result the tile's pixels, which the caller passes as payload_bytes.
inline constexpr std::uint64_t kMessageHeaderBytes = 16;

struct Message {
    MessageKind kind;
    int from;
    int to;
    std::uint64_t payload_bytes = 0;

    std::uint64_t bytes() const { return kMessageHeaderBytes + payload_bytes; }
};

// One undirected link (a < b); Traffic::links() keeps the order of Graph::edges().
struct LinkTraffic {
    int a;
    int b;
    std::uint64_t messages = 0;
    std::uint64_t bytes = 0;
};

struct NodeTraffic {
    std::uint64_t messages_sent = 0;
    std::uint64_t bytes_sent = 0;
    std::uint64_t messages_received = 0;
    std::uint64_t bytes_received = 0;
    std::uint64_t hop_bytes = 0;           // charged to the sender: hops x bytes
    std::uint64_t messages_forwarded = 0;  // passed through as an intermediate node
};

struct KindTraffic {
    std::uint64_t messages = 0;
    std::uint64_t bytes = 0;
    std::uint64_t hop_bytes = 0;
};

// Counts messages along the topology's shortest routes: per link, per node and per kind.
class Traffic {
public:
    // Builds a RoutingTable, so a disconnected graph throws std::invalid_argument.
    explicit Traffic(const topology::Graph& graph);

    int nodeCount() const { return routing_.nodeCount(); }

    // Counts one message along route(from, to) and returns its hop count. from == to costs nothing
    // and is not counted (returns 0). Throws std::invalid_argument for out-of-range nodes or kind.
    int send(const Message& m);

    // Both throw std::invalid_argument for out-of-range nodes.
    int hops(int from, int to) const;
    std::vector<int> route(int from, int to) const;

    const std::vector<LinkTraffic>& links() const { return links_; }
    const std::vector<NodeTraffic>& nodes() const { return nodes_; }
    // Indexed by static_cast<std::size_t>(MessageKind).
    const std::array<KindTraffic, kMessageKindCount>& kinds() const { return kinds_; }
    const KindTraffic& kind(MessageKind k) const;

    std::uint64_t totalMessages() const { return total_.messages; }
    // Each message's bytes once, however far it travels.
    std::uint64_t totalBytes() const { return total_.bytes; }
    // Sum over messages of hops x bytes: the load the links carried.
    std::uint64_t totalHopBytes() const { return total_.hop_bytes; }

    // Index into links() of the link between a and b in either order; -1 when there is none.
    int linkIndex(int a, int b) const;

private:
    void checkNode(int node) const;

    topology::RoutingTable routing_;
    std::vector<LinkTraffic> links_;
    std::vector<NodeTraffic> nodes_;
    std::array<KindTraffic, kMessageKindCount> kinds_{};
    KindTraffic total_;
    // Per node, (neighbour, link index): degrees are small (four links on a Transputer), so a
    // linear look-up beats a hash.
    std::vector<std::vector<std::pair<int, int>>> incident_;
};

}  // namespace fracvol::distrib
