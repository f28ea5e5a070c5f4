#include "host/common/progress_bar.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

namespace fracvol {

bool stderrIsTerminal() { return isatty(STDERR_FILENO) != 0; }

ProgressBar::ProgressBar(std::string label, bool enabled)
    : label_(std::move(label)), enabled_(enabled), start_(std::chrono::steady_clock::now()) {}

ProgressBar::~ProgressBar() { finish(); }

void ProgressBar::update(double fraction) {
    if (!enabled_) return;
    fraction = std::clamp(fraction, 0.0, 1.0);
    const int permille = static_cast<int>(fraction * 1000);
    if (permille == last_permille_) return;
    last_permille_ = permille;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(fraction * kWidth);
    char eta[32] = "ETA --";
    if (fraction > 0.0) std::snprintf(eta, sizeof eta, "ETA %.1f s", elapsed * (1.0 - fraction) / fraction);
    std::fprintf(stderr, "\r%-10s [%.*s%*s] %5.1f%%  %.1f s  %s   ", label_.c_str(), filled,
                 "##############################", kWidth - filled, "", fraction * 100.0, elapsed, eta);
    std::fflush(stderr);
    drawn_ = true;
}

void ProgressBar::finish() {
    if (drawn_) {
        std::fprintf(stderr, "\r\033[K");
        std::fflush(stderr);
        drawn_ = false;
    }
}

}  // namespace fracvol
