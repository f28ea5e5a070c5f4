#include "tools/simulate_command.h"

#include <CLI/CLI.hpp>

#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "host/common/error.h"
#include "host/common/progress_bar.h"
#include "host/distrib/cluster_render.h"
#include "host/distrib/scheduler.h"
#include "host/distrib/sim_clock.h"
#include "host/distrib/work_cost.h"
#include "host/render/render_job.h"
#include "host/scene/scene_json.h"
#include "tools/cluster_options.h"
#include "tools/scene_options.h"
#include "topology/generators.h"

namespace fracvol::cli {
namespace {

struct SimulateOptions {
    std::string scene_file;
    // lists and numbers as text, parsed here so every refusal names its option and element
    std::string nodes = "8,16,32,63";
    std::string topologies = "amp,hypercube,mesh,ring";
    std::string schedules = "static,dynamic";
    std::optional<std::string> tile, cache_mb, width, height, device, work_scale;
    std::string network = "cluster";
    std::vector<std::string> sets;
    std::string backend = "opencl";
    bool csv = false;
    bool quiet = false;
};

// "a,b,c" -> {"a", "b", "c"}; an empty list or element is refused naming `flag`.
std::vector<std::string> splitList(const char* flag, const std::string& text) {
    std::vector<std::string> items;
    std::size_t from = 0;
    while (true) {
        const std::size_t comma = text.find(',', from);
        items.push_back(text.substr(from, comma == std::string::npos ? std::string::npos : comma - from));
        if (comma == std::string::npos) break;
        from = comma + 1;
    }
    for (const std::string& item : items)
        if (item.empty())
            throw InputError(std::string(flag) + " '" + text.substr(0, 40) +
                             "': an empty element; expected a comma-separated list");
    return items;
}

struct Run {
    distrib::ClusterConfig config;
    std::optional<std::string> unavailable;  // why the topology has no network of that many nodes
    distrib::ClusterReport report;
};

std::uint64_t total(const distrib::ClusterReport& r, std::uint64_t distrib::NodeReport::*field) {
    std::uint64_t s = 0;
    for (const auto& n : r.nodes) s += n.*field;
    return s;
}

std::string describeNetwork(const distrib::NetworkModel& m) {
    const bool giga = m.link_bytes_per_s >= 1e9;
    char buf[200];
    std::snprintf(buf, sizeof buf, "%s network (%.3g us per hop, %.4g %s per link direction, %s)", m.name.c_str(),
                  m.hop_latency_s * 1e6, m.link_bytes_per_s / (giga ? 1e9 : 1e6), giga ? "GB/s" : "MB/s",
                  m.contention ? "store-and-forward with contention" : "store-and-forward, no contention");
    return buf;
}

std::string headerLine(const SimulateOptions& o, const Scene& scene, const RenderResult& rec,
                       const distrib::ClusterConfig& base) {
    const auto& c = rec.cluster;
    char buf[2048];
    std::snprintf(buf, sizeof buf,
                  "\"Fractal Volumes\" (after Chalmers 1991) parallel renderer in simulated time: %s "
                  "(%dx%d, lattice %dx%dx%d, %d tiles of %d px, %d bricks of %.1f KiB, %d needed); %s; "
                  "work costs %s; %s; recorded by one render on 1 node in %.2f s on %s",
                  o.scene_file.empty() ? "the default scene" : ("scene " + o.scene_file).c_str(), scene.render.width, scene.render.height,
                  scene.lattice.dims[0], scene.lattice.dims[1], scene.lattice.dims[2], c.tiles, base.tile, c.bricks,
                  c.brick_bytes / 1024.0, c.bricks_needed, describeNetwork(base.network).c_str(),
                  distrib::describeWorkCosts(base.costs).c_str(),
                  base.cache_bytes == 0 ? "caches hold the whole volume"
                                        : ("caches of " + std::to_string(base.cache_bytes >> 10) + " KiB").c_str(),
                  rec.wall_seconds, rec.device.c_str());
    return buf;
}

void printTable(const std::vector<Run>& runs) {
    std::printf("%5s %-12s %-11s %12s %10s %9s %7s %9s %12s %12s %9s %9s %9s %9s %9s\n", "nodes", "topology",
                "schedule", "makespan s", "efficiency", "imbalance", "comm%", "messages", "bytes", "hop-bytes", "hits",
                "misses", "start s", "tile eff", "tile imb");
    for (const Run& run : runs) {
        const std::string topo(topology::kindName(run.config.topology));
        const std::string sched(distrib::scheduleName(run.config.schedule));
        if (run.unavailable) {
            std::printf("%5d %-12s %-11s unavailable: %s\n", run.config.nodes, topo.c_str(), sched.c_str(),
                        run.unavailable->c_str());
            continue;
        }
        const auto& r = run.report;
        std::printf("%5d %-12s %-11s %12.6g %10.4g %9.4f %7.2f %9llu %12.6g %12.6g %9llu %9llu %9.4g %9.4f %9.4f\n",
                    run.config.nodes,
                    topo.c_str(), sched.c_str(), r.makespan_s, r.efficiency, r.imbalance, 100.0 * r.comm_share,
                    static_cast<unsigned long long>(r.messages), double(r.bytes), double(r.hop_bytes),
                    static_cast<unsigned long long>(total(r, &distrib::NodeReport::hits)),
                    static_cast<unsigned long long>(total(r, &distrib::NodeReport::misses)), r.tiles_start_s,
                    r.tile_efficiency, r.tile_imbalance);
    }
}

// Exact integers; doubles with 12 significant digits (what `render --stats-json` gives agrees to them).
void printCsv(const std::vector<Run>& runs) {
    std::printf("nodes,topology,schedule,makespan_s,efficiency,imbalance,comm_share,messages,bytes,hop_bytes,hits,"
                "misses,tiles_start_s,tile_efficiency,tile_imbalance\n");
    for (const Run& run : runs) {
        if (run.unavailable) continue;
        const auto& r = run.report;
        std::printf("%d,%s,%s,%.12g,%.12g,%.12g,%.12g,%llu,%llu,%llu,%llu,%llu,%.12g,%.12g,%.12g\n", run.config.nodes,
                    std::string(topology::kindName(run.config.topology)).c_str(),
                    std::string(distrib::scheduleName(run.config.schedule)).c_str(), r.makespan_s, r.efficiency,
                    r.imbalance, r.comm_share, static_cast<unsigned long long>(r.messages),
                    static_cast<unsigned long long>(r.bytes), static_cast<unsigned long long>(r.hop_bytes),
                    static_cast<unsigned long long>(total(r, &distrib::NodeReport::hits)),
                    static_cast<unsigned long long>(total(r, &distrib::NodeReport::misses)), r.tiles_start_s,
                    r.tile_efficiency, r.tile_imbalance);
    }
}

int run(const SimulateOptions& o) {
    // every option is checked before the scene is rendered
    std::vector<int> nodes;
    for (const std::string& n : splitList("--nodes", o.nodes))
        nodes.push_back(wholeNumber("--nodes", n, 1, topology::kMaxNodes));
    std::vector<topology::Kind> kinds;
    for (const std::string& t : splitList("--topology", o.topologies)) kinds.push_back(topologyOption("--topology", t));
    std::vector<distrib::Schedule> schedules;
    for (const std::string& s : splitList("--schedule", o.schedules))
        schedules.push_back(scheduleOption("--schedule", s));
    distrib::ClusterConfig base;
    if (o.tile) base.tile = wholeNumber("--tile", *o.tile, 1, 16384);
    if (o.cache_mb) base.cache_bytes = cacheBytesOption("--cache-mb", *o.cache_mb);
    base.network = networkOption("--network", o.network);
    if (o.work_scale) base.costs = distrib::scaleWorkCosts(base.costs, workScaleOption("--work-scale", *o.work_scale));
    const std::string device = deviceSelector(o.backend, o.device);
    const Scene scene = sceneFromOptions(o.scene_file, o.sets, o.width, o.height);

    std::vector<Run> runs;
    for (int n : nodes)
        for (topology::Kind k : kinds)
            for (distrib::Schedule s : schedules) {
                Run r;
                r.config = base;
                r.config.nodes = n;
                r.config.topology = k;
                r.config.schedule = s;
                r.unavailable = topology::unavailableReason(k, n);
                runs.push_back(std::move(r));
            }

    // the recording render: one node, the tile size of the runs, no image written; its trace holds
    // every count the runs need (per tile its work and bricks, per brick its iterations)
    auto backend = makeBackend(o.backend, device);
    const bool progress = !o.quiet && stderrIsTerminal();
    distrib::ClusterConfig recording = base;
    recording.nodes = 1;
    recording.cache_bytes = 0;
    const RenderResult rec = renderScene(scene, *backend, progress, recording);

    {
        ProgressBar bar("simulate", progress);
        std::size_t done = 0;
        for (Run& r : runs) {
            if (!r.unavailable) r.report = distrib::simulateOnNodes(r.config, rec.cluster.trace);
            bar.update(double(++done) / runs.size());
        }
    }

    const std::string header = headerLine(o, scene, rec, base);
    if (o.csv) {
        if (!o.quiet) {
            std::fprintf(stderr, "fracvol simulate: %s\n", header.c_str());
            for (const Run& r : runs)
                if (r.unavailable)
                    std::fprintf(stderr, "fracvol simulate: skipped %s %s with %d nodes: %s\n",
                                 std::string(topology::kindName(r.config.topology)).c_str(),
                                 std::string(distrib::scheduleName(r.config.schedule)).c_str(), r.config.nodes,
                                 r.unavailable->c_str());
        }
        printCsv(runs);
    } else {
        std::printf("%s\n", header.c_str());
        printTable(runs);
    }
    return 0;
}

}  // namespace

std::function<int()> addSimulateCommand(CLI::App& app) {
    auto o = std::make_shared<SimulateOptions>();
    auto* sub = app.add_subcommand(
        "simulate",
        "Study the \"Fractal Volumes\" paper's parallel renderer (after Chalmers 1991): render the scene once on one "
        "node, then replay its frame on every combination of --nodes, --topology and --schedule in simulated time "
        "and tabulate makespan, efficiency, imbalance, communication and traffic (docs/nodes.md)");
    sub->footer(
        "Simulated time comes from deterministic counts (rays, samples, macro cells, quaternion iterations, "
        "message bytes and hops) through the work-cost and link models, never from a clock: the same scene and "
        "options give the same table on any machine. Only the recording render's time is real. Combinations "
        "without a network (hypercube with 63 nodes) are a row saying why in the table and are left out of --csv "
        "(a note on stderr says which).");
    sub->add_option("scene", o->scene_file, "Scene file (JSON, see docs/scene.md); without it the built-in default");
    sub->add_option("--nodes", o->nodes, "Node counts, comma-separated")->capture_default_str();
    sub->add_option("--topology", o->topologies, "Networks, comma-separated, from: " + topology::kindNameList())
        ->capture_default_str();
    sub->add_option("--schedule", o->schedules, "Schedules, comma-separated, from: static, interleaved, dynamic")
        ->capture_default_str();
    sub->add_option("--tile", o->tile, "Tile edge in pixels (default 32)");
    sub->add_option("--cache-mb", o->cache_mb, "Brick cache per node in MiB (default: the whole volume)");
    sub->add_option("--network", o->network, "Link model: cluster (100 Gb/s) or transputer (T800 links, 1.7 MB/s)")
        ->capture_default_str();
    sub->add_option("--work-scale", o->work_scale, "Nodes compute this many times slower than one core of this "
                                                   "machine (default 1; about 1000 for Transputers)");
    sub->add_option("--width", o->width, "Image width in pixels (overrides render.width)");
    sub->add_option("--height", o->height, "Image height in pixels (overrides render.height)");
    sub->add_option("--set", o->sets, "Override a scene key: --set lattice.dims=[96,96,96] (repeatable)")
        ->allow_extra_args(false);
    sub->add_flag("--csv", o->csv, "Print CSV on stdout instead of the table: nodes,topology,schedule,makespan_s,"
                                   "efficiency,imbalance,comm_share,messages,bytes,hop_bytes,hits,misses");
    sub->add_option("--backend", o->backend, "opencl or reference, for the recording render")->capture_default_str();
    sub->add_option("--device", o->device, "OpenCL device: index or name substring (see 'fracvol devices')");
    sub->add_flag("-q,--quiet", o->quiet, "No progress bars and, with --csv, no notes on stderr");
    return [o] { return run(*o); };
}

}  // namespace fracvol::cli
