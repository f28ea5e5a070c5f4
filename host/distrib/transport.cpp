#include "host/distrib/transport.h"

namespace fracvol::distrib {

SimulatedTransport::SimulatedTransport(const topology::Graph& graph, const NetworkModel& network)
    : traffic_(graph), links_(graph, network) {}

double SimulatedTransport::send(const Message& m, double t) {
    if (m.from == m.to) return t;
    traffic_.send(m);
    return links_.transfer(traffic_.route(m.from, m.to), m.bytes(), t);
}

}  // namespace fracvol::distrib
