// render --mpi: every rank parses the same options and renders its share (host/mpi); rank 0
// writes the outputs. Each refusal is reported once (by rank 0, or by the one rank that alone
// found it) and every rank exits with its code; a rank that fails mid-frame ends the whole job.
#include <chrono>
#include <cstdio>
#include <optional>
#include <string>

#include "host/common/error.h"
#include "host/common/progress_bar.h"
#include "host/mpi/mpi_session.h"
#include "host/mpi/rank_render.h"
#include "tools/render_steps.h"

namespace fracvol::cli {

namespace {

double parseTimeout(const std::optional<std::string>& text) {
    if (!text) return 30.0;
    try {
        std::size_t used = 0;
        const double v = std::stod(*text, &used);
        if (used == text->size() && v > 0 && v <= 86400) return v;
    } catch (const std::exception&) {
    }
    throw InputError("--mpi-timeout '" + *text + "': expected seconds in (0, 86400]");
}

int parseCores(const std::optional<std::string>& text) {
    if (!text) return 0;
    if (!text->empty() && text->size() <= 4 && text->find_first_not_of("0123456789") == std::string::npos) {
        const int v = std::stoi(*text);
        if (v >= 1) return v;
    }
    throw InputError("--cores-per-rank '" + *text + "': expected a whole number of cores, at least 1");
}

// Runs `step` on every rank and agrees on the outcome (mpi::agreeOutcome): 0 when all succeeded,
// else the largest exit code, the error printed once, by the rank agreeOutcome names.
template <typename Step>
int together(const mpi::Session& session, double timeout_s, Step&& step) {
    int code = 0;
    std::string error;
    try {
        step();
    } catch (const InputError& e) {
        code = 2;
        error = e.what();
    } catch (const std::exception& e) {
        code = 1;
        error = e.what();
    }
    const mpi::Verdict verdict = mpi::agreeOutcome(session, code, timeout_s);
    if (verdict.reporter == session.rank())
        std::fprintf(stderr, "fracvol: %s%s: %s\n", code == 2 ? "error" : "runtime error",
                     session.rank() == 0 ? "" : (" (rank " + std::to_string(session.rank()) + ")").c_str(),
                     error.c_str());
    return verdict.worst;
}

}  // namespace

int runRenderOnRanks(const RenderOptions& o) {
    const auto t0 = std::chrono::steady_clock::now();
    double setup_timeout = 30.0;
    try {
        setup_timeout = parseTimeout(o.mpi_timeout);
    } catch (const InputError&) {  // reported once, by rank 0, after the start
    }
    mpi::Session session(setup_timeout);
    const bool root = session.rank() == 0;
    std::optional<RenderSetup> setup;
    mpi::RankOptions options;
    // a rank that stops while setting up is found by agreeOutcome's deadline: the whole job ends
    const auto fail = [&](const std::exception& e) {
        std::fprintf(stderr, "fracvol: runtime error (rank %d): %s\n", session.rank(), e.what());
        std::fflush(stderr);
        session.abort(1);
    };
    int code = 0;
    try {
        code = together(session, options.timeout_s, [&] {
            if (o.nodes) throw InputError("--nodes " + *o.nodes + " with --mpi: the ranks are the nodes (mpirun -np P)");
            options.timeout_s = parseTimeout(o.mpi_timeout);
            options.route_over_topology = o.route_over_topology;
            const int cores = parseCores(o.cores_per_rank);
            setup = prepareRender(o, root, !root);
            setup->cluster.nodes = session.size();
            options.cores = mpi::pinDeviceThreads(session, cores);
        });
    } catch (const std::exception& e) {
        fail(e);
    }
    if (code) return code;
    std::unique_ptr<RenderBackend> backend;
    try {
        code = together(session, options.timeout_s, [&] { backend = makeRenderBackend(o); });
    } catch (const std::exception& e) {
        fail(e);
    }
    if (code) return code;

    const bool progress = root && !o.quiet && stderrIsTerminal();
    const auto on_ranks = [&](RenderBackend& b, const distrib::ClusterConfig& c, const BrickSource& f,
                              const FvRenderParams& p, const std::vector<FvLutEntry>& lut,
                              const std::vector<float4>& palette, Image& out, const distrib::PhaseProgress& pp,
                              const distrib::PhaseProgress& fp) {
        return mpi::renderOnRanks(session, b, c, f, p, lut, palette, out, options, pp, fp);
    };
    RenderResult result;
    try {
        result = renderSetup(*setup, *backend, progress, on_ranks);
    } catch (const InputError& e) {
        // found alike by every rank (a configuration or cache that cannot work): reported once
        if (root) throw;
        return 2;
    } catch (const std::exception& e) {
        // one rank's failure (another rank stopped answering, a device error): the others may
        // be waiting for this one, so the whole job ends here
        fail(e);
    }
    if (root) writeRenderOutputs(o, setup->scene, result, t0);
    return 0;
}

}  // namespace fracvol::cli
