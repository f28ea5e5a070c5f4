#pragma once
// Messages between nodes: what each costs and when it arrives. The nodes' code talks to a
// Transport only, so the in-process one (counted and timed on the modelled network) and an MPI
// one (the next issue: the same messages between ranks) are interchangeable.
#include "host/distrib/sim_clock.h"
#include "host/distrib/traffic.h"
#include "topology/graph.h"

namespace fracvol::distrib {

class Transport {
public:
    virtual ~Transport() = default;
    // Sends m at time t; returns when it has arrived at m.to. A message to oneself is none: it
    // arrives at t and is not counted.
    virtual double send(const Message& m, double t) = 0;
    virtual const Traffic& traffic() const = 0;
};

// In one process, in simulated time: every message counted per link and hop (Traffic) and timed
// store-and-forward along its shortest route with contention (LinkClock).
class SimulatedTransport final : public Transport {
public:
    SimulatedTransport(const topology::Graph& graph, const NetworkModel& network);
    double send(const Message& m, double t) override;
    const Traffic& traffic() const override { return traffic_; }

private:
    Traffic traffic_;
    LinkClock links_;
};

}  // namespace fracvol::distrib
