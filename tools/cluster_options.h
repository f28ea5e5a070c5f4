#pragma once
// The command-line options of the virtual nodes (--nodes, --topology, --schedule, --tile,
// --cache-mb, --network), parsed the same way by `fracvol render` and `fracvol simulate`:
// every refusal is an InputError that names the option and quotes the bad text.
#include <cstdint>
#include <optional>
#include <string>

#include "host/distrib/cluster_render.h"

namespace fracvol::cli {

// A whole number in decimal digits for `flag`, in [lo, hi].
int wholeNumber(const char* flag, const std::string& text, int lo, int hi);

// One value each; `flag` names the option in the message.
topology::Kind topologyOption(const char* flag, const std::string& text);
distrib::Schedule scheduleOption(const char* flag, const std::string& text);
distrib::NetworkModel networkOption(const char* flag, const std::string& text);
// A positive factor of the work costs (--work-scale).
double workScaleOption(const char* flag, const std::string& text);
// MiB (a positive decimal number) -> bytes.
std::uint64_t cacheBytesOption(const char* flag, const std::string& text);

// The options as typed; absent ones keep ClusterConfig's defaults.
struct ClusterOptionText {
    std::optional<std::string> nodes, tile, cache_mb;
    std::string topology = "amp";
    std::string schedule = "dynamic";
    std::string network = "cluster";
    std::optional<std::string> work_scale;
};

// All of them, and the topology checked to exist for that many nodes.
distrib::ClusterConfig clusterConfig(const ClusterOptionText& o);

}  // namespace fracvol::cli
