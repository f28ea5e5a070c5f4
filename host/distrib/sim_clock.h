#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "topology/graph.h"

namespace fracvol::distrib {

struct NetworkModel {
    std::string name;
    double hop_latency_s;
    double link_bytes_per_s;  // per direction of a link
    bool contention = true;   // a directed link carries one message at a time
};

// The paper's hardware: Inmos T800 links run at 20 Mbit/s and carry about 1.7 MB/s per direction
// (T800 datasheet: 1.74 MB/s unidirectional, 2.35 MB/s both ways); 5 us per hop is our estimate of
// a software store-and-forward step on a 20 MHz Transputer, not a datasheet figure.
NetworkModel transputerNetwork();
// A modern cluster: 100 Gb/s links (12.5 GB/s) and about 1.5 us per hop, typical of InfiniBand or
// RoCE switch-plus-NIC latency.
NetworkModel clusterNetwork();
// "transputer", "cluster" (the presets' names); nullopt for anything else.
std::optional<NetworkModel> networkPreset(std::string_view name);

// Simulated time on the links of a processor network.
class LinkClock {
public:
    // Throws std::invalid_argument for a non-positive bandwidth or a negative latency.
    LinkClock(const topology::Graph& graph, NetworkModel model);

    const NetworkModel& model() const { return model_; }

    // Store-and-forward along route (node ids, first to last): at each hop the message waits for
    // the earliest time that directed link is free for as long as it needs (with contention),
    // occupies it for bytes / bandwidth and arrives latency + bytes / bandwidth after it started
    // on the link. Returns the arrival time at the last node; a one-node route returns start.
    // Links keep the intervals they are booked for, so messages may be sent out of time order
    // (a simulation books a tile's result before another node's earlier request): a later call
    // with an earlier start takes a gap before bookings made already, and never moves them.
    // Throws std::invalid_argument for an empty route or consecutive nodes without a link.
    double transfer(const std::vector<int>& route, std::uint64_t bytes, double start);

    // Sum over directed links of the time they were occupied.
    double busySeconds() const { return busy_s_; }

private:
    int directedLink(int from, int to) const;
    // Books `length` seconds of a link at the earliest free time >= at; returns that time.
    static double book(std::map<double, double>& busy, double at, double length);

    NetworkModel model_;
    // Per node, (neighbour, directed link index).
    std::vector<std::vector<std::pair<int, int>>> outgoing_;
    std::vector<std::map<double, double>> busy_;  // per directed link: booked [start, end), disjoint
    double busy_s_ = 0.0;
};

}  // namespace fracvol::distrib
