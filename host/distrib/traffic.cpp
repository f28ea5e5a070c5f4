#include "host/distrib/traffic.h"

#include <stdexcept>
#include <string>

namespace fracvol::distrib {

std::string_view messageKindName(MessageKind kind) {
    switch (kind) {
        case MessageKind::kBrickRequest:
            return "brick-request";
        case MessageKind::kBrickReply:
            return "brick-reply";
        case MessageKind::kTileRequest:
            return "tile-request";
        case MessageKind::kTileAssignment:
            return "tile-assignment";
        case MessageKind::kTileResult:
            return "tile-result";
        case MessageKind::kCellMinMax:
            return "cell-minmax";
        case MessageKind::kSkipTables:
            return "skip-tables";
        case MessageKind::kBrickDelivery:
            return "brick-delivery";
    }
    return "unknown";
}

Traffic::Traffic(const topology::Graph& graph)
    : routing_(graph),
      nodes_(static_cast<std::size_t>(graph.nodeCount())),
      incident_(static_cast<std::size_t>(graph.nodeCount())) {
    for (auto [a, b] : graph.edges()) {
        const int index = static_cast<int>(links_.size());
        links_.push_back({a, b});
        incident_[static_cast<std::size_t>(a)].emplace_back(b, index);
        incident_[static_cast<std::size_t>(b)].emplace_back(a, index);
    }
}

void Traffic::checkNode(int node) const {
    if (node < 0 || node >= nodeCount()) {
        throw std::invalid_argument("traffic: node " + std::to_string(node) + " is outside 0.." +
                                    std::to_string(nodeCount() - 1));
    }
}

int Traffic::hops(int from, int to) const {
    checkNode(from);
    checkNode(to);
    return routing_.hops(from, to);
}

std::vector<int> Traffic::route(int from, int to) const {
    checkNode(from);
    checkNode(to);
    return routing_.route(from, to);
}

int Traffic::linkIndex(int a, int b) const {
    if (a < 0 || a >= nodeCount()) return -1;
    for (auto [neighbour, index] : incident_[static_cast<std::size_t>(a)]) {
        if (neighbour == b) return index;
    }
    return -1;
}

const KindTraffic& Traffic::kind(MessageKind k) const {
    const auto index = static_cast<std::size_t>(k);
    if (index >= kMessageKindCount)
        throw std::invalid_argument("traffic: unknown message kind " + std::to_string(index));
    return kinds_[index];
}

int Traffic::send(const Message& m) {
    const auto kind_index = static_cast<std::size_t>(m.kind);
    if (kind_index >= kMessageKindCount) {
        throw std::invalid_argument("traffic: unknown message kind " + std::to_string(kind_index));
    }
    const auto path = route(m.from, m.to);
    if (m.from == m.to) return 0;  // a node's own cache or tile: nothing crosses a link
    const int hop_count = static_cast<int>(path.size()) - 1;
    const std::uint64_t bytes = m.bytes();
    for (std::size_t i = 0; i + 1 < path.size(); ++i) {
        auto& link = links_[static_cast<std::size_t>(linkIndex(path[i], path[i + 1]))];
        ++link.messages;
        link.bytes += bytes;
        if (i > 0) ++nodes_[static_cast<std::size_t>(path[i])].messages_forwarded;
    }
    auto& sender = nodes_[static_cast<std::size_t>(m.from)];
    ++sender.messages_sent;
    sender.bytes_sent += bytes;
    sender.hop_bytes += static_cast<std::uint64_t>(hop_count) * bytes;
    auto& receiver = nodes_[static_cast<std::size_t>(m.to)];
    ++receiver.messages_received;
    receiver.bytes_received += bytes;
    for (KindTraffic* t : {&kinds_[kind_index], &total_}) {
        ++t->messages;
        t->bytes += bytes;
        t->hop_bytes += static_cast<std::uint64_t>(hop_count) * bytes;
    }
    return hop_count;
}

}  // namespace fracvol::distrib
