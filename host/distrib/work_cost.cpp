#include "host/distrib/work_cost.h"

#include <array>
#include <cmath>
#include <cstdio>

namespace fracvol::distrib {

WorkCosts defaultWorkCosts() {
    // `render --calibrate` fits wall time on the whole device (2 cores); a node is one core, so
    // each figure is twice the fit's
    WorkCosts c;
    c.per_tile = 50e-6;
    c.per_ray = 0;
    c.per_sample = 16e-9;
    c.per_skipped = 0.8e-9;
    c.per_cell = 7.6e-9;
    c.per_iteration = 20e-9;
    c.origin = "one core of the project's 2-core AMD EPYC (Zen 5), bench/README.md";
    return c;
}

WorkCosts scaleWorkCosts(WorkCosts c, double factor) {
    c.per_tile *= factor;
    c.per_ray *= factor;
    c.per_sample *= factor;
    c.per_skipped *= factor;
    c.per_cell *= factor;
    c.per_iteration *= factor;
    if (factor != 1.0) {
        char buf[48];
        std::snprintf(buf, sizeof buf, " x %.4g", factor);
        c.origin += buf;
    }
    return c;
}

double workSeconds(const WorkCosts& c, const WorkCounts& n, int tiles) {
    return c.per_tile * tiles + c.per_ray * double(n.rays) + c.per_sample * double(n.samples) +
           c.per_skipped * double(n.skipped) + c.per_cell * double(n.cells) + c.per_iteration * double(n.iterations);
}

namespace {

constexpr int kTerms = 5;
std::array<double, kTerms> terms(const WorkCounts& n) {
    return {1.0, double(n.rays), double(n.samples), double(n.skipped), double(n.cells)};
}

// Solves the normal equations over the terms in `use` (Gaussian elimination with pivoting).
std::array<double, kTerms> leastSquares(const std::vector<WorkCounts>& tiles, const std::vector<double>& seconds,
                                        const std::array<bool, kTerms>& use) {
    // scale each term so the matrix is well conditioned
    std::array<double, kTerms> scale{};
    for (const auto& t : tiles) {
        const auto x = terms(t);
        for (int i = 0; i < kTerms; ++i) scale[i] = std::max(scale[i], std::fabs(x[i]));
    }
    std::vector<int> idx;
    for (int i = 0; i < kTerms; ++i)
        if (use[i] && scale[i] > 0) idx.push_back(i);
    const int m = static_cast<int>(idx.size());
    std::vector<std::vector<double>> a(m, std::vector<double>(m + 1, 0.0));
    for (std::size_t k = 0; k < tiles.size(); ++k) {
        const auto x = terms(tiles[k]);
        for (int i = 0; i < m; ++i) {
            const double xi = x[idx[i]] / scale[idx[i]];
            for (int j = 0; j < m; ++j) a[i][j] += xi * x[idx[j]] / scale[idx[j]];
            a[i][m] += xi * seconds[k];
        }
    }
    for (int c = 0; c < m; ++c) {
        int pivot = c;
        for (int r = c + 1; r < m; ++r)
            if (std::fabs(a[r][c]) > std::fabs(a[pivot][c])) pivot = r;
        std::swap(a[c], a[pivot]);
        if (std::fabs(a[c][c]) < 1e-300) continue;
        for (int r = 0; r < m; ++r) {
            if (r == c) continue;
            const double f = a[r][c] / a[c][c];
            for (int j = c; j <= m; ++j) a[r][j] -= f * a[c][j];
        }
    }
    std::array<double, kTerms> out{};
    for (int i = 0; i < m; ++i)
        out[idx[i]] = std::fabs(a[i][i]) < 1e-300 ? 0.0 : a[i][m] / a[i][i] / scale[idx[i]];
    return out;
}

}  // namespace

WorkCosts fitWorkCosts(const std::vector<WorkCounts>& tiles, const std::vector<double>& seconds,
                       std::uint64_t iterations, double production_seconds) {
    std::array<bool, kTerms> use{};
    use.fill(true);
    std::array<double, kTerms> x{};
    // drop negative coefficients one at a time and refit: a cost is never negative
    for (int round = 0; round < kTerms; ++round) {
        x = leastSquares(tiles, seconds, use);
        int worst = -1;
        for (int i = 0; i < kTerms; ++i)
            if (use[i] && x[i] < 0 && (worst < 0 || x[i] < x[worst])) worst = i;
        if (worst < 0) break;
        use[worst] = false;
        x[worst] = 0;
    }
    WorkCosts c;
    c.per_tile = x[0];
    c.per_ray = x[1];
    c.per_sample = x[2];
    c.per_skipped = x[3];
    c.per_cell = x[4];
    c.per_iteration = iterations > 0 ? production_seconds / double(iterations) : 0.0;
    c.origin = "fitted to this render's " + std::to_string(tiles.size()) + " tiles";
    return c;
}

std::string describeWorkCosts(const WorkCosts& c) {
    char buf[320];
    std::snprintf(buf, sizeof buf,
                  "tile %.3g us + ray %.3g ns + sample %.3g ns + skipped %.3g ns + cell %.3g ns; iteration %.3g ns (%s)",
                  c.per_tile * 1e6, c.per_ray * 1e9, c.per_sample * 1e9, c.per_skipped * 1e9, c.per_cell * 1e9,
                  c.per_iteration * 1e9, c.origin.c_str());
    return buf;
}

}  // namespace fracvol::distrib
