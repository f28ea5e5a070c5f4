#pragma once
// The nodes' messages between MPI ranks: each message is its Message header (kind, from, to, id as
// four uint32, distrib::kMessageHeaderBytes) and its payload in one MPI point-to-point message,
// tagged by kind, so the bytes on the wire are the bytes distrib::Traffic counts. Sends never
// block (MPI_Isend, buffers kept until done); receiving is polling, so a rank that waits for one
// message answers every other meanwhile (a brick request while it waits for a reply: no
// deadlock). Every wait has a deadline: a rank that stops answering ends it with a RuntimeError
// naming that rank, never a hang. A rank is answering while anything arrives from it: besides its
// messages, every rank sends the others a heartbeat (outside the counted messages, on the
// session's control communicator) every quarter of the timeout while it waits or produces, so a
// busy rank is not taken for a dead one, and a rank waiting on a dead one is not blamed for it.
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <string>
#include <vector>

#include "host/distrib/traffic.h"
#include "host/mpi/mpi_session.h"
#include "topology/graph.h"
#include "topology/routing.h"

namespace fracvol::mpi {

struct Envelope {
    distrib::MessageKind kind{};
    int from = 0;  // the rank that sent it first
    int to = 0;    // the rank it is for
    std::uint32_t id = 0;
    // the message as it arrived, header first: the payload is not copied out of it
    std::vector<std::uint8_t> frame;
    const std::uint8_t* payload() const { return frame.data() + distrib::kMessageHeaderBytes; }
    std::size_t payloadSize() const { return frame.size() - distrib::kMessageHeaderBytes; }
};

// One message as its sender counted it: replayed into a distrib::Traffic on rank 0, it gives the
// run's per-link, per-kind figures exactly as the in-process transport counts them.
struct SentRecord {
    std::uint32_t kind, from, to;
    std::uint64_t payload_bytes;
};

struct LinkCounters {
    std::uint64_t messages_sent = 0, bytes_sent = 0;          // this rank's own messages
    std::uint64_t messages_received = 0, bytes_received = 0;  // those for this rank
    std::uint64_t messages_forwarded = 0, bytes_forwarded = 0;
    double wait_s = 0;  // in wait(): blocked on others
};

class RankLink {
public:
    // route_over_topology: each message goes hop by hop along the graph's shortest route, through
    // the ranks between (the paper's links made real); otherwise straight to its rank, MPI
    // routing it. timeout_s: how long a wait may go without any message arriving.
    RankLink(const Session& session, const topology::Graph& graph, bool route_over_topology, double timeout_s);
    ~RankLink();
    RankLink(const RankLink&) = delete;
    RankLink& operator=(const RankLink&) = delete;

    int rank() const { return rank_; }
    int size() const { return size_; }

    // Sends a message of `kind` to rank `to` (never to itself); counted and recorded.
    void send(distrib::MessageKind kind, int to, std::uint32_t id, const std::vector<std::uint8_t>& payload);
    // The same with the payload already in `frame` after kMessageHeaderBytes left for the header
    // (no copy).
    void sendFrame(distrib::MessageKind kind, int to, std::uint32_t id, std::vector<std::uint8_t> frame);

    using Handler = std::function<void(Envelope&&)>;
    // Handles every message that has arrived for this rank, forwards those for others; returns
    // whether there was any.
    bool poll(const Handler& handle);
    // Polls until done() holds. RuntimeError when one of the ranks waited_on() names has sent
    // nothing for the timeout: "rank R stopped answering: ... waited for WHAT".
    void wait(const std::function<bool()>& done, const Handler& handle, const std::string& what,
              const std::function<std::vector<int>()>& waited_on);
    // Sends the heartbeat when a quarter of the timeout has passed since the last (between long
    // pieces of work that do not poll).
    void heartbeat();
    // Waits (as wait) until every send of this rank has completed.
    void flush(const Handler& handle);

    const std::vector<SentRecord>& sent() const { return sent_; }
    const LinkCounters& counters() const { return counters_; }
    double timeout() const { return timeout_s_; }

private:
    void post(int dest, int tag, std::vector<std::uint8_t> frame);
    void takeHeartbeats();
    void reap();
    int nextHop(int to) const;

    MPI_Comm comm_, control_;
    int rank_, size_;
    bool route_;
    double timeout_s_;
    topology::RoutingTable routing_;
    struct Outgoing {
        int dest;
        MPI_Request request;
        std::vector<std::uint8_t> frame;
    };
    std::deque<Outgoing> outgoing_;
    std::vector<SentRecord> sent_;
    LinkCounters counters_;
    std::vector<std::chrono::steady_clock::time_point> last_heard_;  // per rank
    std::chrono::steady_clock::time_point last_beat_;
    std::deque<MPI_Request> beats_;
    char beat_byte_ = 0;
};

}  // namespace fracvol::mpi
