#include "host/mpi/mpi_session.h"

#include <algorithm>
#include <malloc.h>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <chrono>
#include <vector>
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

Session::Session(double setup_timeout_s) {
    std::mutex mutex;
    std::condition_variable cv;
    bool ready = false;
    std::thread watchdog([&] {
        std::unique_lock<std::mutex> lock(mutex);
        if (cv.wait_for(lock, std::chrono::duration<double>(setup_timeout_s), [&] { return ready; })) return;
        const char* rank = std::getenv("OMPI_COMM_WORLD_RANK");
        std::fprintf(stderr,
                     "fracvol: runtime error (rank %s): MPI did not start within %d s (--mpi-timeout): a rank "
                     "stopped before it\n",
                     rank ? rank : "?", int(setup_timeout_s));
        std::fflush(stderr);
        std::_Exit(1);
    });
    const auto disarm = [&] {
        {
            std::lock_guard<std::mutex> lock(mutex);
            ready = true;
        }
        cv.notify_all();
        watchdog.join();
    };
    try {
        initialise();
    } catch (...) {
        disarm();
        throw;
    }
    disarm();
}

void Session::initialise() {
    // Messages of a brick (a few hundred KiB) come and go by the thousand: from the heap, reused,
    // rather than each a fresh mapping whose every page faults in (glibc maps from 128 KiB)
    mallopt(M_MMAP_THRESHOLD, 64 << 20);
    mallopt(M_TRIM_THRESHOLD, 256 << 20);
    int initialised = 0;
    MPI_Initialized(&initialised);
    if (!initialised) check(MPI_Init(nullptr, nullptr), "MPI_Init");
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

namespace {
constexpr int kOutcomeTag = 400, kVerdictTag = 401;

// Polls `request` until done; false when timeout_s pass first.
bool completeWithin(MPI_Request& request, double timeout_s) {
    const auto t0 = std::chrono::steady_clock::now();
    for (;;) {
        int done = 0;
        check(MPI_Test(&request, &done, MPI_STATUS_IGNORE), "MPI_Test");
        if (done) return true;
        if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > timeout_s) return false;
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
}
}  // namespace

Verdict agreeOutcome(const Session& session, int code, double timeout_s) {
    int verdict[2] = {0, -1};
    if (session.rank() != 0) {
        MPI_Request sent, got;
        check(MPI_Isend(&code, 1, MPI_INT, 0, kOutcomeTag, session.control(), &sent), "MPI_Isend (an outcome)");
        check(MPI_Irecv(verdict, 2, MPI_INT, 0, kVerdictTag, session.control(), &got), "MPI_Irecv (the verdict)");
        if (!completeWithin(got, timeout_s) || !completeWithin(sent, timeout_s))
            throw RuntimeError("rank 0 stopped answering: rank " + std::to_string(session.rank()) +
                               " had no word from it for " + std::to_string(int(timeout_s)) +
                               " s while setting up (--mpi-timeout)");
        return {verdict[0], verdict[1]};
    }
    std::vector<int> codes(std::size_t(session.size()), 0);
    codes[0] = code;
    for (int r = 1; r < session.size(); ++r) {
        MPI_Request got;
        check(MPI_Irecv(&codes[std::size_t(r)], 1, MPI_INT, r, kOutcomeTag, session.control(), &got),
              "MPI_Irecv (an outcome)");
        if (!completeWithin(got, timeout_s)) {
            MPI_Cancel(&got);
            MPI_Request_free(&got);
            throw RuntimeError("rank " + std::to_string(r) + " stopped answering: rank 0 had no word from it for " +
                               std::to_string(int(timeout_s)) + " s while setting up (--mpi-timeout)");
        }
    }
    for (int r = 0; r < session.size(); ++r) {
        verdict[0] = std::max(verdict[0], codes[std::size_t(r)]);
        if (codes[std::size_t(r)] != 0 && verdict[1] < 0) verdict[1] = r;
    }
    std::vector<MPI_Request> sends(std::size_t(session.size()), MPI_REQUEST_NULL);
    for (int r = 1; r < session.size(); ++r)
        check(MPI_Isend(verdict, 2, MPI_INT, r, kVerdictTag, session.control(), &sends[std::size_t(r)]),
              "MPI_Isend (the verdict)");
    for (int r = 1; r < session.size(); ++r)
        if (!completeWithin(sends[std::size_t(r)], timeout_s))
            throw RuntimeError("rank " + std::to_string(r) + " stopped answering: it did not take the set-up's "
                               "verdict within " + std::to_string(int(timeout_s)) + " s (--mpi-timeout)");
    return {verdict[0], verdict[1]};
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
