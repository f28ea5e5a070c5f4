#pragma once
// MPI for one process of `mpirun -np P fracvol render --mpi`: initialised on construction and
// finalised on destruction; errors return codes (MPI_ERRORS_RETURN) instead of aborting, so that
// each becomes a RuntimeError naming the call and MPI's own words for the code.
#include <string>

#include <mpi.h>

namespace fracvol::mpi {

// RuntimeError "CALL: MPI's error string" unless rc is MPI_SUCCESS.
void check(int rc, const char* call);

class Session {
public:
    // setup_timeout_s: MPI_Init and the communicators' set-up are collective and cannot time out,
    // so a watchdog ends this process (exit code 1, which makes mpirun end the job) when they are
    // not done by then: another rank stopped before it got there.
    explicit Session(double setup_timeout_s);
    ~Session();
    Session(const Session&) = delete;
    Session& operator=(const Session&) = delete;

    int rank() const { return rank_; }
    int size() const { return size_; }
    // Ranks of this job on this host (this one included) and this one's index among them.
    int localRanks() const { return local_size_; }
    int localRank() const { return local_rank_; }
    MPI_Comm comm() const { return MPI_COMM_WORLD; }
    // A second communicator for what is not a node's message (the end of the tiles, the reports),
    // so that polling for messages never takes one of those.
    MPI_Comm control() const { return control_; }

    // Ends the whole job with exit code `code` (MPI_Abort): for a rank that found another gone,
    // so that none is left waiting.
    [[noreturn]] void abort(int code) const;

private:
    void initialise();

    int rank_ = 0, size_ = 1, local_size_ = 1, local_rank_ = 0;
    MPI_Comm control_ = MPI_COMM_NULL;
};

// Every rank's outcome of a step (0: it succeeded, else its exit code), agreed: `worst` is the
// largest code, `reporter` the rank that should print its error (rank 0 when it has one, else the
// lowest that has; -1 when none failed). Point to point through rank 0 with a deadline, not a
// blocking collective: RuntimeError naming the rank that did not report within timeout_s.
struct Verdict {
    int worst = 0;
    int reporter = -1;
};
Verdict agreeOutcome(const Session& session, int code, double timeout_s);

// Cores this rank's OpenCL device may use: `requested` when > 0, else POCL_MAX_PTHREAD_COUNT when
// the user set it, else the host's cores shared among its ranks (at least 1). Sets PoCL's worker
// thread count to it (POCL_MAX_PTHREAD_COUNT, and POCL_CPU_MAX_CU_NUM for later PoCL releases)
// before any device is made, so that P ranks on one host do not each start a thread per core;
// returns the count.
int pinDeviceThreads(const Session& session, int requested);

}  // namespace fracvol::mpi
