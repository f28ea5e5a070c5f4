#include "host/mpi/mpi_session.h"

#include <algorithm>
#include <cstdlib>
#include <string>
#include <thread>

#include "host/common/error.h"

namespace fracvol::mpi {

void check(int rc, const char* call) {
    if (rc == MPI_SUCCESS) return;
    char text[MPI_MAX_ERROR_STRING];
    int length = 0;
    MPI_Error_string(rc, text, &length);
    throw RuntimeError(std::string(call) + ": " + std::string(text, std::size_t(length)));
}

Session::Session(int* argc, char*** argv) {
    int initialised = 0;
    MPI_Initialized(&initialised);
    if (!initialised) check(MPI_Init(argc, argv), "MPI_Init");
    check(MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN), "MPI_Comm_set_errhandler");
    check(MPI_Comm_rank(MPI_COMM_WORLD, &rank_), "MPI_Comm_rank");
    check(MPI_Comm_size(MPI_COMM_WORLD, &size_), "MPI_Comm_size");
    MPI_Comm local;
    check(MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &local),
          "MPI_Comm_split_type");
    MPI_Comm_size(local, &local_size_);
    MPI_Comm_rank(local, &local_rank_);
    MPI_Comm_free(&local);
    check(MPI_Comm_dup(MPI_COMM_WORLD, &control_), "MPI_Comm_dup");
    MPI_Comm_set_errhandler(control_, MPI_ERRORS_RETURN);
}

Session::~Session() {
    int finalized = 0;
    MPI_Finalized(&finalized);
    if (finalized) return;
    if (control_ != MPI_COMM_NULL) MPI_Comm_free(&control_);
    MPI_Finalize();
}

void Session::abort(int code) const {
    MPI_Abort(MPI_COMM_WORLD, code);
    std::_Exit(code);  // MPI_Abort does not return; should it, the process still ends
}

int pinDeviceThreads(const Session& session, int requested) {
    int cores = requested;
    if (cores <= 0) {
        if (const char* set = std::getenv("POCL_MAX_PTHREAD_COUNT"); set && *set) return std::atoi(set);
        const int host = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
        cores = std::max(1, host / session.localRanks());
    }
    // PoCL 3.1 (Debian 12) reads the first; later PoCL releases the second
    setenv("POCL_MAX_PTHREAD_COUNT", std::to_string(cores).c_str(), 1);
    setenv("POCL_CPU_MAX_CU_NUM", std::to_string(cores).c_str(), 1);
    return cores;
}

}  // namespace fracvol::mpi
