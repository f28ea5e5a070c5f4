#pragma once
// The "Fractal Volumes" paper's parallel renderer over MPI ranks: each rank is one node of
// host/distrib with its own device, brick cache and block of the volume's bricks. At start each
// produces its block and sends the bricks' cell min/max to rank 0, which sends every rank the
// frame's skipping tables; then rank 0 hands out tiles on demand (the nodes' TileScheduler),
// each rank fetches the bricks a tile lacks from their owner ranks by id (the owner produces one
// again from the fractal, central storage, when it no longer holds it) and renders it; at the end
// the tiles' pixels are gathered on rank 0. The messages are the in-process nodes' (same kinds,
// same bytes, counted on the same logical topology), and each tile's pixels are a pure function
// of the scene and the same bricks, so the image is byte-identical to a single-process render for
// any rank count, topology, schedule and tile size.
#include <functional>

#include "host/distrib/cluster_render.h"
#include "host/mpi/mpi_session.h"

namespace fracvol::mpi {

struct RankOptions {
    bool route_over_topology = false;  // forward each message hop by hop through the ranks between
    double timeout_s = 30;             // a wait with no message for this long names the rank waited on
    int cores = 0;                     // this rank's device threads, for the report
};

// Every rank calls it with the same arguments. On rank 0, `out` is the whole image and the
// report covers every rank (per-rank figures in ranks, messages replayed on the logical topology,
// and the prediction of simulateOnNodes for the same run); on the others `out` holds only their
// own tiles and the report only their own counts. InputError (on every rank alike) as
// renderOnNodes for configurations and caches that cannot work; RuntimeError naming the rank
// that stopped answering.
distrib::ClusterReport renderOnRanks(const Session& session, RenderBackend& backend,
                                     const distrib::ClusterConfig& config, const BrickSource& source,
                                     const FvRenderParams& params, const std::vector<FvLutEntry>& lut,
                                     const std::vector<float4>& palette, Image& out, const RankOptions& options,
                                     const distrib::PhaseProgress& produce_progress = {},
                                     const distrib::PhaseProgress& frame_progress = {});

}  // namespace fracvol::mpi
