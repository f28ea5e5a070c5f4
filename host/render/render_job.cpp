#include "host/render/render_job.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "host/common/error.h"
#include "host/common/host_memory.h"
#include "host/common/progress_bar.h"
#include "host/reference/reference_backend.h"
#include "host/render/brick_pool.h"
#include "host/render/opencl_backend.h"

namespace fracvol {

std::unique_ptr<RenderBackend> makeBackend(const std::string& backend, const std::string& device) {
    if (backend == "opencl") return std::make_unique<OpenClBackend>(device);
    if (backend == "reference") return std::make_unique<ReferenceBackend>();
    throw InputError("--backend '" + backend + "': expected opencl or reference");
}

void checkFrameFitsMemory(int width, int height, std::uint64_t host_bytes) {
    const std::uint64_t pixels = std::uint64_t(width) * std::uint64_t(height);
    // the frame on the host: float4 colour (twice while converting), depth, three sample counters
    const std::uint64_t frame_bytes = pixels * (2 * sizeof(float4) + sizeof(float) + 3 * sizeof(std::uint32_t));
    if (frame_bytes > host_bytes / 2)
        throw InputError("render.width x render.height = " + std::to_string(width) + "x" + std::to_string(height) +
                         " needs " + std::to_string(frame_bytes >> 20) +
                         " MiB for the frame, more than half of this machine's memory");
}

RenderResult renderScene(const Scene& scene, RenderBackend& backend, bool show_progress,
                         const distrib::ClusterConfig& config, const NodesRenderer& renderer) {
    const FractalBrickSource fractal(makeFractalParams(scene.fractal, scene.lattice));
    return renderScene(scene, fractal, backend, show_progress, config, renderer);
}

RenderResult renderScene(const Scene& scene, const BrickSource& source, RenderBackend& backend, bool show_progress,
                         const distrib::ClusterConfig& config, const NodesRenderer& renderer) {
    const auto t0 = std::chrono::steady_clock::now();
    backend.configureBricks(scene.lattice.brick_size);
    checkFrameFitsMemory(scene.render.width, scene.render.height, hostMemoryBytes());
    const BrickLayout layout = brickLayout(scene.lattice.dims, scene.lattice.brick_size);
    checkPoolIndexing(scene.lattice.dims, scene.lattice.brick_size);
    distrib::checkClusterConfig(config, layout, backend.memory());
    RenderResult r;
    r.lattice_voxels = std::uint64_t(layout.dims[0]) * layout.dims[1] * layout.dims[2];
    r.backend = backend.name();
    r.device = backend.deviceName();
    r.kernel_path = backend.kernelPath();
    const FvRenderParams params = makeRenderParams(scene);
    {
        ProgressBar produce_bar("bricks", show_progress);
        ProgressBar frame_bar("render", show_progress);
        const NodesRenderer& render_on = renderer ? renderer : NodesRenderer(distrib::renderOnNodes);
        r.cluster = render_on(backend, config, source, params,
                              bakeTransferFunction(scene.transfer), periodPalette(scene.transfer), r.image,
                              [&](double f) { produce_bar.update(f); }, [&](double f) { frame_bar.update(f); });
    }
    const distrib::ClusterReport& c = r.cluster;
    r.frame.rays = std::uint64_t(params.width) * params.height;
    for (const auto& n : c.nodes) {
        r.frame.samples += n.work.samples;
        r.frame.samples_skipped += n.work.skipped;
        r.frame.cells_visited += n.work.cells;
    }
    r.frame.seconds = c.frame_real_s;
    r.frame.bricks = std::uint64_t(c.bricks);
    r.frame.bricks_touched = c.bricks_touched;
    r.kernel_build_seconds = backend.kernelBuildSeconds();
    r.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
}

namespace {
double perSecond(double count, double seconds) { return seconds > 0 ? count / seconds : 0.0; }
// the wall time not in any measured part
double setupSeconds(const RenderResult& r) {
    const double parts = r.cluster.produce_real_s + r.frame.seconds + r.output_seconds;
    return std::max(0.0, r.wall_seconds - parts);
}
std::uint64_t sum(const RenderResult& r, std::uint64_t distrib::NodeReport::*field) {
    std::uint64_t s = 0;
    for (const auto& n : r.cluster.nodes) s += n.*field;
    return s;
}
}  // namespace

std::string summaryLine(const RenderResult& r) {
    char buf[1024];
    const auto& c = r.cluster;
    std::snprintf(buf, sizeof buf,
                  "%dx%d in %.2f s (set-up %.2f s of which kernel builds %.2f s, bricks %.2f s, frame %.3f s, "
                  "output %.2f s) on %s (kernel path %s): %llu rays, %.3g samples (%.3g skipped, %.3g macro cells), "
                  "%llu of %llu bricks touched, %llu produced, %.3g samples/s, %.3g quaternion iterations/s; "
                  "%d %s, %d tiles of %d",
                  r.image.width, r.image.height, r.wall_seconds, setupSeconds(r), r.kernel_build_seconds,
                  c.produce_real_s, r.frame.seconds, r.output_seconds, r.device.c_str(), r.kernel_path.c_str(),
                  static_cast<unsigned long long>(r.frame.rays), double(r.frame.samples),
                  double(r.frame.samples_skipped), double(r.frame.cells_visited),
                  static_cast<unsigned long long>(r.frame.bricks_touched),
                  static_cast<unsigned long long>(r.frame.bricks),
                  static_cast<unsigned long long>(sum(r, &distrib::NodeReport::produced)),
                  perSecond(double(r.frame.samples), c.kernel_real_s),
                  perSecond(double(c.iterations), c.produce_real_s), c.config.nodes,
                  c.ranks.empty() ? (c.config.nodes == 1 ? "node" : "nodes") : (c.config.nodes == 1 ? "MPI rank" : "MPI ranks"),
                  c.tiles, c.config.tile);
    return buf;
}

namespace {
// MPI ranks: what each measured in real time, and the real traffic against the simulation's.
std::string rankTable(const RenderResult& r) {
    const auto& c = r.cluster;
    std::string out;
    char line[512];
    std::snprintf(line, sizeof line, "%5s %6s %10s %7s %8s %8s %8s %8s %8s %10s %8s\n", "rank", "tiles", "samples",
                  "cores", "busy s", "wait s", "fetched", "served", "messages", "MB sent", "real s");
    out += line;
    for (const auto& k : c.ranks) {
        std::snprintf(line, sizeof line, "%5d %6d %10.3g %7d %8.3f %8.3f %8llu %8llu %8llu %10.2f %8.3f\n", k.rank,
                      k.tiles, double(k.samples), k.cores, k.busy_s, k.wait_s,
                      static_cast<unsigned long long>(k.bricks_fetched),
                      static_cast<unsigned long long>(k.bricks_served),
                      static_cast<unsigned long long>(k.messages_sent), k.bytes_sent / 1e6, k.real_s);
        out += line;
    }
    std::snprintf(line, sizeof line,
                  "messages (%s, %s schedule, %s): %llu, %.4g bytes, %.4g hop-bytes; the in-process simulation of "
                  "the same run predicts %llu, %.4g bytes\n",
                  c.route_over_topology ? "routed hop by hop over the topology" : "routed by MPI, hops counted",
                  std::string(distrib::scheduleName(c.config.schedule)).c_str(),
                  std::string(topology::kindName(c.config.topology)).c_str(),
                  static_cast<unsigned long long>(c.messages), double(c.bytes), double(c.hop_bytes),
                  static_cast<unsigned long long>(c.predicted_messages), double(c.predicted_bytes));
    out += line;
    return out;
}
}  // namespace

std::string nodeTable(const RenderResult& r) {
    const auto& c = r.cluster;
    if (!c.ranks.empty()) return rankTable(r);
    if (c.config.nodes <= 1) return {};
    std::string out;
    char line[512];
    std::snprintf(line, sizeof line, "%5s %6s %10s %6s %9s %9s %8s %9s %12s %8s\n", "node", "tiles", "samples",
                  "busy%", "hits", "misses", "evicted", "messages", "hop-bytes", "real s");
    out += line;
    double real = 0;
    for (const auto& n : c.nodes) {
        const double busy = c.makespan_s > 0 ? 100.0 * (n.render_s + n.produce_s) / c.makespan_s : 0.0;
        std::snprintf(line, sizeof line, "%5d %6d %10.3g %6.1f %9llu %9llu %8llu %9llu %12.4g %8.3f\n", n.id,
                      n.tiles, double(n.work.samples), busy, static_cast<unsigned long long>(n.hits),
                      static_cast<unsigned long long>(n.misses), static_cast<unsigned long long>(n.evictions),
                      static_cast<unsigned long long>(n.traffic.messages_sent + n.traffic.messages_received),
                      double(n.traffic.hop_bytes), n.real_s);
        out += line;
        real += n.real_s;
    }
    std::snprintf(line, sizeof line,
                  "simulated (%s network, %s schedule, %s): makespan %.4g s, efficiency %.3f, imbalance %.3f, "
                  "communication %.1f%%; start %.4g s (imbalance %.3f), tiles: efficiency %.3f, imbalance %.3f; "
                  "%llu messages, %.4g bytes, %.4g hop-bytes\n",
                  c.config.network.name.c_str(), std::string(distrib::scheduleName(c.config.schedule)).c_str(),
                  std::string(topology::kindName(c.config.topology)).c_str(), c.makespan_s, c.efficiency,
                  c.imbalance, 100.0 * c.comm_share, c.tiles_start_s, c.start_imbalance, c.tile_efficiency,
                  c.tile_imbalance, static_cast<unsigned long long>(c.messages), double(c.bytes),
                  double(c.hop_bytes));
    out += line;
    std::snprintf(line, sizeof line,
                  "real: the nodes %.2f s + set-up %.2f s + frame bookkeeping %.2f s + output %.2f s = %.2f s "
                  "(the nodes share one device and run one at a time)\n",
                  real, setupSeconds(r), std::max(0.0, c.produce_real_s + r.frame.seconds - real), r.output_seconds,
                  r.wall_seconds);
    out += line;
    out += "work costs: " + distrib::describeWorkCosts(c.config.costs) + "\n";
    return out;
}

namespace {
// Messages and bytes per kind, by the kind's name (and hop-bytes where counted).
nlohmann::ordered_json kindsJson(const std::array<distrib::KindTraffic, distrib::kMessageKindCount>& kinds,
                                 bool hop_bytes) {
    nlohmann::ordered_json out;
    for (std::size_t k = 0; k < kinds.size(); ++k) {
        auto& entry = out[std::string(distrib::messageKindName(static_cast<distrib::MessageKind>(k)))];
        entry = {{"messages", kinds[k].messages}, {"bytes", kinds[k].bytes}};
        if (hop_bytes) entry["hop_bytes"] = kinds[k].hop_bytes;
    }
    return out;
}
}  // namespace

std::string statsJson(const RenderResult& r) {
    const auto& c = r.cluster;
    nlohmann::ordered_json j;
    j["width"] = r.image.width;
    j["height"] = r.image.height;
    j["backend"] = r.backend;
    j["device"] = r.device;
    j["kernel_path"] = r.kernel_path;
    j["seconds_total"] = r.wall_seconds;  // setup, produce, frame and output seconds add up to it
    j["setup_seconds"] = setupSeconds(r);
    j["kernel_build_seconds"] = r.kernel_build_seconds;
    j["produce_seconds"] = c.produce_real_s;
    j["frame_seconds"] = r.frame.seconds;
    j["output_seconds"] = r.output_seconds;
    j["kernel_seconds"] = c.kernel_real_s;
    j["lattice_voxels"] = r.lattice_voxels;
    j["quaternion_iterations"] = c.iterations;
    j["quaternion_iterations_per_second"] = perSecond(double(c.iterations), c.produce_real_s);
    j["rays"] = r.frame.rays;
    j["samples"] = r.frame.samples;
    j["samples_skipped"] = r.frame.samples_skipped;
    j["cells_visited"] = r.frame.cells_visited;
    j["samples_per_second"] = perSecond(double(r.frame.samples), c.kernel_real_s);
    j["bricks"] = r.frame.bricks;
    j["bricks_touched"] = r.frame.bricks_touched;
    j["bricks_needed"] = c.bricks_needed;
    j["max_tile_bricks"] = c.max_tile_bricks;
    j["brick_bytes"] = c.brick_bytes;
    j["cache_slots_per_node"] = c.slots;
    j["nodes"] = c.config.nodes;
    j["topology"] = std::string(topology::kindName(c.config.topology));
    j["schedule"] = std::string(distrib::scheduleName(c.config.schedule));
    j["tile"] = c.config.tile;
    j["tiles"] = c.tiles;
    j["network"] = {{"name", c.config.network.name},
                    {"hop_latency_s", c.config.network.hop_latency_s},
                    {"link_bytes_per_s", c.config.network.link_bytes_per_s},
                    {"contention", c.config.network.contention}};
    j["work_costs"] = {{"per_tile_s", c.config.costs.per_tile},       {"per_ray_s", c.config.costs.per_ray},
                       {"per_sample_s", c.config.costs.per_sample},   {"per_skipped_s", c.config.costs.per_skipped},
                       {"per_cell_s", c.config.costs.per_cell},       {"per_iteration_s", c.config.costs.per_iteration},
                       {"origin", c.config.costs.origin}};
    j["simulated"] = {{"makespan_s", c.makespan_s},
                      {"efficiency", c.efficiency},
                      {"imbalance", c.imbalance},
                      {"communication_share", c.comm_share},
                      {"tiles_start_s", c.tiles_start_s},
                      {"tile_efficiency", c.tile_efficiency},
                      {"tile_imbalance", c.tile_imbalance},
                      {"start_imbalance", c.start_imbalance}};
    j["messages"] = c.messages;
    j["message_bytes"] = c.bytes;
    j["hop_bytes"] = c.hop_bytes;
    j["message_kinds"] = kindsJson(c.kinds, true);
    nlohmann::ordered_json nodes = nlohmann::ordered_json::array();
    for (const auto& n : c.nodes)
        nodes.push_back({{"id", n.id},
                         {"tiles", n.tiles},
                         {"rays", n.work.rays},
                         {"samples", n.work.samples},
                         {"samples_skipped", n.work.skipped},
                         {"cells_visited", n.work.cells},
                         {"bricks_owned", n.bricks_owned},
                         {"bricks_requested", n.bricks_requested},
                         {"hits", n.hits},
                         {"misses", n.misses},
                         {"evictions", n.evictions},
                         {"produced", n.produced},
                         {"served", n.served},
                         {"messages_sent", n.traffic.messages_sent},
                         {"bytes_sent", n.traffic.bytes_sent},
                         {"messages_received", n.traffic.messages_received},
                         {"bytes_received", n.traffic.bytes_received},
                         {"messages_forwarded", n.traffic.messages_forwarded},
                         {"hop_bytes", n.traffic.hop_bytes},
                         {"render_s", n.render_s},
                         {"produce_s", n.produce_s},
                         {"wait_s", n.wait_s},
                         {"finish_s", n.finish_s},
                         {"real_s", n.real_s}});
    j["per_node"] = nodes;
    nlohmann::ordered_json links = nlohmann::ordered_json::array();
    for (const auto& l : c.links) links.push_back({{"a", l.a}, {"b", l.b}, {"messages", l.messages}, {"bytes", l.bytes}});
    j["per_link"] = links;
    if (!c.ranks.empty()) {
        j["mpi"] = {{"ranks", c.config.nodes},
                    {"route_over_topology", c.route_over_topology},
                    {"predicted_messages", c.predicted_messages},
                    {"predicted_message_bytes", c.predicted_bytes}};
        j["mpi"]["predicted_message_kinds"] = kindsJson(c.predicted_kinds, false);
        nlohmann::ordered_json ranks = nlohmann::ordered_json::array();
        for (const auto& k : c.ranks)
            ranks.push_back({{"rank", k.rank},
                             {"host", k.host},
                             {"cores", k.cores},
                             {"tiles", k.tiles},
                             {"samples", k.samples},
                             {"busy_s", k.busy_s},
                             {"kernel_s", k.kernel_s},
                             {"produce_s", k.produce_s},
                             {"wait_s", k.wait_s},
                             {"wait_start_s", k.wait_start_s},
                             {"wait_tile_s", k.wait_tile_s},
                             {"wait_brick_s", k.wait_brick_s},
                             {"wait_device_s", k.wait_device_s},
                             {"wait_end_s", k.wait_end_s},
                             {"serve_s", k.serve_s},
                             {"real_s", k.real_s},
                             {"bricks_produced", k.produced},
                             {"bricks_fetched", k.bricks_fetched},
                             {"bricks_served", k.bricks_served},
                             {"messages_sent", k.messages_sent},
                             {"bytes_sent", k.bytes_sent},
                             {"messages_received", k.messages_received},
                             {"bytes_received", k.bytes_received},
                             {"messages_forwarded", k.messages_forwarded}});
        j["per_rank"] = ranks;
    }
    return j.dump(2) + "\n";
}

}  // namespace fracvol
