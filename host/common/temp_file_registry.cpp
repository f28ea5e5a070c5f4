#include "host/common/temp_file_registry.h"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <charconv>
#include <climits>
#include <cstring>

namespace fracvol {
namespace {

// The one table of process-wide state in fracvol: a signal handler can reach
// nothing else. Fixed slots of fixed size, so the handler neither allocates
// nor locks (both are unsafe in a handler).
constexpr int kSlots = 32;
enum SlotState : int { kFree = 0, kFilling = 1, kLive = 2 };
struct Slot {
    std::atomic<int> state{kFree};
    char path[PATH_MAX];
};
Slot g_slots[kSlots];

extern "C" void removeTempFilesAndReraise(int sig) {
    for (Slot& s : g_slots)
        if (s.state.load() == kLive) ::unlink(s.path);
    // then end as the signal would have: default action, re-raised
    struct sigaction dfl {};
    dfl.sa_handler = SIG_DFL;
    sigemptyset(&dfl.sa_mask);
    ::sigaction(sig, &dfl, nullptr);
    ::raise(sig);
}

// At every registration, so that a signal whose action became the default
// since (a child process resetting it, say) is covered too.
void installHandlers() {
    for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
        struct sigaction old {};
        if (::sigaction(sig, nullptr, &old) != 0) continue;
        if ((old.sa_flags & SA_SIGINFO) || old.sa_handler != SIG_DFL) continue;  // ignored, or someone else's
        struct sigaction sa {};
        sa.sa_handler = removeTempFilesAndReraise;
        sigemptyset(&sa.sa_mask);
        for (int other : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&sa.sa_mask, other);
        ::sigaction(sig, &sa, nullptr);
    }
}

}  // namespace

int registerTempFile(const std::filesystem::path& tmp) {
    installHandlers();
    const std::string& p = tmp.native();
    if (p.size() >= PATH_MAX) return -1;
    for (int i = 0; i < kSlots; ++i) {
        int expected = kFree;
        if (!g_slots[i].state.compare_exchange_strong(expected, kFilling)) continue;
        std::memcpy(g_slots[i].path, p.c_str(), p.size() + 1);
        g_slots[i].state.store(kLive);
        return i;
    }
    return -1;
}

void unregisterTempFile(int handle) {
    if (handle >= 0 && handle < kSlots) g_slots[handle].state.store(kFree);
}

void removeTempFilesOfDeadProcesses(const std::filesystem::path& dir, const std::string& prefix) {
    std::error_code ec;
    for (std::filesystem::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
        const std::string name = it->path().filename().string();
        if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
        // PID "-" N and nothing else after the prefix
        const char* first = name.data() + prefix.size();
        const char* last = name.data() + name.size();
        long pid = 0;
        auto [dash, e1] = std::from_chars(first, last, pid);
        if (e1 != std::errc() || dash == last || *dash != '-' || pid <= 0 || pid == ::getpid()) continue;
        unsigned long n = 0;
        auto [tail, e2] = std::from_chars(dash + 1, last, n);
        if (e2 != std::errc() || tail != last) continue;
        if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;  // alive, or not ours to judge
        std::error_code ignored;
        if (it->is_regular_file(ignored)) std::filesystem::remove(it->path(), ignored);
    }
}

}  // namespace fracvol
