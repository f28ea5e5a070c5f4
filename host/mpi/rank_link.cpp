#include "host/mpi/rank_link.h"

#include <cstring>
#include <thread>

#include "host/common/error.h"

namespace fracvol::mpi {

namespace {
using Clock = std::chrono::steady_clock;
constexpr int kHeartbeatTag = 200;

// A frame's header: kind, from, to, id (distrib::kMessageHeaderBytes).
void writeHeader(std::uint8_t* out, std::uint32_t kind, std::uint32_t from, std::uint32_t to, std::uint32_t id) {
    const std::uint32_t words[4] = {kind, from, to, id};
    std::memcpy(out, words, sizeof words);
}
static_assert(distrib::kMessageHeaderBytes == 4 * sizeof(std::uint32_t));
}  // namespace

RankLink::RankLink(const Session& session, const topology::Graph& graph, bool route_over_topology, double timeout_s)
    : comm_(session.comm()),
      control_(session.control()),
      rank_(session.rank()),
      size_(session.size()),
      route_(route_over_topology),
      timeout_s_(timeout_s),
      routing_(graph),
      last_heard_(std::size_t(session.size()), Clock::now()),
      last_beat_(Clock::now()) {}

RankLink::~RankLink() {
    // a send still pending when the rank gives up (an error elsewhere): cancel rather than leak
    for (Outgoing& o : outgoing_) {
        MPI_Cancel(&o.request);
        MPI_Request_free(&o.request);
    }
    for (MPI_Request& r : beats_) MPI_Request_free(&r);
}

void RankLink::heartbeat() {
    const auto now = Clock::now();
    if (std::chrono::duration<double>(now - last_beat_).count() < timeout_s_ / 4) return;
    last_beat_ = now;
    while (!beats_.empty()) {  // the earlier ones, done by now unless a rank is gone
        int done = 0;
        MPI_Test(&beats_.front(), &done, MPI_STATUS_IGNORE);
        if (!done) break;
        beats_.pop_front();
    }
    for (int r = 0; r < size_; ++r) {
        if (r == rank_) continue;
        beats_.push_back(MPI_REQUEST_NULL);
        check(MPI_Isend(&beat_byte_, 1, MPI_BYTE, r, kHeartbeatTag, control_, &beats_.back()), "MPI_Isend (heartbeat)");
    }
}

void RankLink::takeHeartbeats() {
    for (;;) {
        int flag = 0;
        MPI_Status status;
        check(MPI_Iprobe(MPI_ANY_SOURCE, kHeartbeatTag, control_, &flag, &status), "MPI_Iprobe (heartbeat)");
        if (!flag) return;
        char byte = 0;
        check(MPI_Recv(&byte, 1, MPI_BYTE, status.MPI_SOURCE, kHeartbeatTag, control_, MPI_STATUS_IGNORE),
              "MPI_Recv (heartbeat)");
        last_heard_[std::size_t(status.MPI_SOURCE)] = Clock::now();
    }
}

int RankLink::nextHop(int to) const { return route_ ? routing_.nextHop(rank_, to) : to; }

void RankLink::post(int dest, int tag, std::vector<std::uint8_t> frame) {
    outgoing_.push_back({dest, MPI_REQUEST_NULL, std::move(frame)});
    Outgoing& o = outgoing_.back();
    check(MPI_Isend(o.frame.data(), static_cast<int>(o.frame.size()), MPI_BYTE, dest, tag, comm_, &o.request),
          "MPI_Isend");
}

void RankLink::send(distrib::MessageKind kind, int to, std::uint32_t id, const std::vector<std::uint8_t>& payload) {
    std::vector<std::uint8_t> frame(distrib::kMessageHeaderBytes + payload.size());
    if (!payload.empty()) std::memcpy(frame.data() + distrib::kMessageHeaderBytes, payload.data(), payload.size());
    sendFrame(kind, to, id, std::move(frame));
}

void RankLink::sendFrame(distrib::MessageKind kind, int to, std::uint32_t id, std::vector<std::uint8_t> frame) {
    if (to == rank_ || to < 0 || to >= size_)
        throw RuntimeError("RankLink::send: rank " + std::to_string(rank_) + " to rank " + std::to_string(to));
    if (frame.size() < distrib::kMessageHeaderBytes || frame.size() > std::size_t(INT32_MAX))
        throw RuntimeError("a " + std::string(distrib::messageKindName(kind)) + " message of " +
                           std::to_string(frame.size()) + " bytes: not one MPI message");
    writeHeader(frame.data(), static_cast<std::uint32_t>(kind), std::uint32_t(rank_), std::uint32_t(to), id);
    sent_.push_back({static_cast<std::uint32_t>(kind), std::uint32_t(rank_), std::uint32_t(to),
                     frame.size() - distrib::kMessageHeaderBytes});
    counters_.messages_sent++;
    counters_.bytes_sent += frame.size();
    post(nextHop(to), static_cast<int>(kind), std::move(frame));
}

void RankLink::reap() {
    while (!outgoing_.empty()) {
        int done = 0;
        check(MPI_Test(&outgoing_.front().request, &done, MPI_STATUS_IGNORE), "MPI_Test (a send)");
        if (!done) return;
        outgoing_.pop_front();
    }
}

bool RankLink::poll(const Handler& handle) {
    reap();
    takeHeartbeats();
    bool any = false;
    for (;;) {
        int flag = 0;
        MPI_Status status;
        check(MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, comm_, &flag, &status), "MPI_Iprobe");
        if (!flag) return any;
        int count = 0;
        check(MPI_Get_count(&status, MPI_BYTE, &count), "MPI_Get_count");
        std::vector<std::uint8_t> frame(static_cast<std::size_t>(count));
        check(MPI_Recv(frame.data(), count, MPI_BYTE, status.MPI_SOURCE, status.MPI_TAG, comm_, MPI_STATUS_IGNORE),
              "MPI_Recv");
        any = true;
        last_heard_[std::size_t(status.MPI_SOURCE)] = Clock::now();
        if (frame.size() < distrib::kMessageHeaderBytes)
            throw RuntimeError("rank " + std::to_string(status.MPI_SOURCE) + " sent a message of " +
                               std::to_string(count) + " bytes, shorter than a header");
        std::uint32_t words[4];
        std::memcpy(words, frame.data(), sizeof words);
        if (words[0] >= distrib::kMessageKindCount || int(words[1]) >= size_ || int(words[2]) >= size_)
            throw RuntimeError("rank " + std::to_string(status.MPI_SOURCE) + " sent a malformed header");
        const int to = static_cast<int>(words[2]);
        if (to != rank_) {  // passing through, hop by hop
            counters_.messages_forwarded++;
            counters_.bytes_forwarded += frame.size();
            post(nextHop(to), status.MPI_TAG, std::move(frame));
            continue;
        }
        counters_.messages_received++;
        counters_.bytes_received += frame.size();
        Envelope e;
        e.kind = static_cast<distrib::MessageKind>(words[0]);
        e.from = static_cast<int>(words[1]);
        e.to = to;
        e.id = words[3];
        e.frame = std::move(frame);
        handle(std::move(e));
    }
}

void RankLink::wait(const std::function<bool()>& done, const Handler& handle, const std::string& what,
                    const std::function<std::vector<int>()>& waited_on) {
    const auto t0 = Clock::now();
    int idle = 0;
    while (!done()) {
        heartbeat();
        if (poll(handle)) {
            idle = 0;
            continue;
        }
        if (done()) break;
        const auto now = Clock::now();
        for (int r : waited_on())
            if (r != rank_ && std::chrono::duration<double>(now - last_heard_[std::size_t(r)]).count() > timeout_s_)
                throw RuntimeError("rank " + std::to_string(r) + " stopped answering: rank " + std::to_string(rank_) +
                                   " heard nothing from it for " + std::to_string(int(timeout_s_)) +
                                   " s while waiting for " + what + " (--mpi-timeout)");
        // spin briefly, then sleep: the rank's device threads (rendering its tile on the same core,
        // where mpirun bound it) need the core more than a poll does, and a sleeping poller is
        // woken by its timer sooner than a yielding one gets the core back (bench/README.md)
        if (++idle > 16) std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    counters_.wait_s += std::chrono::duration<double>(Clock::now() - t0).count();
}

void RankLink::flush(const Handler& handle) {
    wait([&] { reap(); return outgoing_.empty(); }, handle, "its messages to be received",
         [&] { return outgoing_.empty() ? std::vector<int>{} : std::vector<int>{outgoing_.front().dest}; });
}

}  // namespace fracvol::mpi
