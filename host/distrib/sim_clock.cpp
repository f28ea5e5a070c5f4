#include "host/distrib/sim_clock.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace fracvol::distrib {

NetworkModel transputerNetwork() { return {"transputer", 5e-6, 1.7e6, true}; }

NetworkModel clusterNetwork() { return {"cluster", 1.5e-6, 12.5e9, true}; }

std::optional<NetworkModel> networkPreset(std::string_view name) {
    for (NetworkModel model : {transputerNetwork(), clusterNetwork()}) {
        if (model.name == name) return model;
    }
    return std::nullopt;
}

LinkClock::LinkClock(const topology::Graph& graph, NetworkModel model)
    : model_(std::move(model)), outgoing_(static_cast<std::size_t>(graph.nodeCount())) {
    // Written as !(x > 0) so a NaN is refused too.
    if (!(model_.link_bytes_per_s > 0.0) || !(model_.hop_latency_s >= 0.0)) {
        throw std::invalid_argument(
            "link clock: network '" + model_.name + "' needs bandwidth > 0 and latency >= 0, got " +
            std::to_string(model_.link_bytes_per_s) + " B/s and " + std::to_string(model_.hop_latency_s) + " s");
    }
    for (auto [a, b] : graph.edges()) {
        outgoing_[static_cast<std::size_t>(a)].emplace_back(b, static_cast<int>(busy_.size()));
        outgoing_[static_cast<std::size_t>(b)].emplace_back(a, static_cast<int>(busy_.size()) + 1);
        busy_.emplace_back();
        busy_.emplace_back();
    }
}

int LinkClock::directedLink(int from, int to) const {
    if (from >= 0 && from < static_cast<int>(outgoing_.size())) {
        for (auto [neighbour, index] : outgoing_[static_cast<std::size_t>(from)]) {
            if (neighbour == to) return index;
        }
    }
    throw std::invalid_argument("link clock: no link " + std::to_string(from) + " -> " + std::to_string(to));
}

double LinkClock::transfer(const std::vector<int>& route, std::uint64_t bytes, double start) {
    if (route.empty()) throw std::invalid_argument("link clock: empty route");
    // Look every link up before touching one, so a bad route leaves the clock as it was.
    std::vector<int> links;
    for (std::size_t i = 0; i + 1 < route.size(); ++i) links.push_back(directedLink(route[i], route[i + 1]));
    const double occupied = static_cast<double>(bytes) / model_.link_bytes_per_s;
    double at = start;
    for (int link : links) {
        const double begin = model_.contention ? book(busy_[static_cast<std::size_t>(link)], at, occupied) : at;
        busy_s_ += occupied;
        at = begin + model_.hop_latency_s + occupied;
    }
    return at;
}

double LinkClock::book(std::map<double, double>& busy, double at, double length) {
    // the earliest gap at or after `at` that holds the message
    auto next = busy.upper_bound(at);
    if (next != busy.begin()) {
        const auto before = std::prev(next);
        at = std::max(at, before->second);
    }
    while (next != busy.end() && next->first < at + length) {
        at = std::max(at, next->second);
        ++next;
    }
    // book [at, at + length), merged with the intervals it touches
    double begin = at, end = at + length;
    auto it = busy.lower_bound(begin);
    if (it != busy.begin() && std::prev(it)->second >= begin) {
        --it;
        begin = it->first;
        end = std::max(end, it->second);
        it = busy.erase(it);
    }
    while (it != busy.end() && it->first <= end) {
        end = std::max(end, it->second);
        it = busy.erase(it);
    }
    busy.emplace(begin, end);
    return at;
}

}  // namespace fracvol::distrib
