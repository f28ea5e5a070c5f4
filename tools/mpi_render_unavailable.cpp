// render --mpi in a build without MPI (FRACVOL_MPI=OFF, or libopenmpi-dev missing).
#include "host/common/error.h"
#include "tools/render_steps.h"

namespace fracvol::cli {

int runRenderOnRanks(const RenderOptions&) {
    throw InputError("--mpi: this fracvol was built without MPI; install libopenmpi-dev and configure with "
                     "-DFRACVOL_MPI=ON (docs/mpi.md)");
}

}  // namespace fracvol::cli
