#include "tools/cluster_options.h"

#include <algorithm>
#include <cstdlib>

#include "host/common/error.h"
#include "host/distrib/scheduler.h"
#include "host/distrib/sim_clock.h"
#include "topology/generators.h"

namespace fracvol::cli {

int wholeNumber(const char* flag, const std::string& text, int lo, int hi) {
    const bool digits = !text.empty() && text.size() <= 9 &&
                        std::all_of(text.begin(), text.end(), [](unsigned char c) { return c >= '0' && c <= '9'; });
    const long v = digits ? std::stol(text) : -1;
    if (!digits || v < lo || v > hi)
        throw InputError(std::string(flag) + " '" + text.substr(0, 40) + "': expected a whole number in " +
                         std::to_string(lo) + ".." + std::to_string(hi));
    return static_cast<int>(v);
}

topology::Kind topologyOption(const char* flag, const std::string& text) {
    const auto kind = topology::parseKind(text);
    if (!kind)
        throw InputError(std::string(flag) + " '" + text.substr(0, 40) + "': expected one of " +
                         topology::kindNameList());
    return *kind;
}

distrib::Schedule scheduleOption(const char* flag, const std::string& text) {
    const auto schedule = distrib::parseSchedule(text);
    if (!schedule)
        throw InputError(std::string(flag) + " '" + text.substr(0, 40) + "': expected dynamic, static or interleaved");
    return *schedule;
}

distrib::NetworkModel networkOption(const char* flag, const std::string& text) {
    const auto network = distrib::networkPreset(text);
    if (!network) throw InputError(std::string(flag) + " '" + text.substr(0, 40) + "': expected cluster or transputer");
    return *network;
}

std::uint64_t cacheBytesOption(const char* flag, const std::string& text) {
    char* end = nullptr;
    const double mb = std::strtod(text.c_str(), &end);
    if (text.empty() || end != text.c_str() + text.size() || !(mb > 0) || mb > 1e9)
        throw InputError(std::string(flag) + " '" + text.substr(0, 40) + "': expected a positive number of MiB");
    const auto bytes = static_cast<std::uint64_t>(mb * double(1 << 20));
    return bytes == 0 ? 1 : bytes;  // smaller than any brick: refused as such
}

double workScaleOption(const char* flag, const std::string& text) {
    char* end = nullptr;
    const double f = std::strtod(text.c_str(), &end);
    if (text.empty() || end != text.c_str() + text.size() || !(f > 0) || f > 1e9)
        throw InputError(std::string(flag) + " '" + text.substr(0, 40) + "': expected a positive factor, at most 1e9");
    return f;
}

distrib::ClusterConfig clusterConfig(const ClusterOptionText& o) {
    distrib::ClusterConfig c;
    if (o.nodes) c.nodes = wholeNumber("--nodes", *o.nodes, 1, topology::kMaxNodes);
    c.topology = topologyOption("--topology", o.topology);
    c.schedule = scheduleOption("--schedule", o.schedule);
    c.network = networkOption("--network", o.network);
    if (o.tile) c.tile = wholeNumber("--tile", *o.tile, 1, 16384);
    if (o.cache_mb) c.cache_bytes = cacheBytesOption("--cache-mb", *o.cache_mb);
    if (o.work_scale) c.costs = distrib::scaleWorkCosts(c.costs, workScaleOption("--work-scale", *o.work_scale));
    if (auto why = topology::unavailableReason(c.topology, c.nodes))
        throw InputError("--topology " + o.topology + " with --nodes " + std::to_string(c.nodes) + ": " + *why);
    return c;
}

}  // namespace fracvol::cli
