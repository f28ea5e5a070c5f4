#pragma once
// A one-line progress bar on stderr: percent, elapsed, ETA. Silent when
// stderr is not a terminal or when disabled (--quiet), so logs stay clean.
#include <chrono>
#include <string>

namespace fracvol {

class ProgressBar {
public:
    ProgressBar(std::string label, bool enabled);
    ~ProgressBar();
    void update(double fraction);
    void finish();

private:
    std::string label_;
    bool enabled_;
    bool drawn_ = false;
    int last_permille_ = -1;
    std::chrono::steady_clock::time_point start_;
};

// True when stderr is an interactive terminal.
bool stderrIsTerminal();

}  // namespace fracvol
