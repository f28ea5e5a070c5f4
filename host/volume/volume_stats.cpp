#include "host/volume/volume_stats.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>

namespace fracvol::volume {
namespace {

// 8- and 16-bit voxels: one counting pass, then everything from the counts of each stored value
// (a tenth of the time of converting every voxel to double, twice: bench/README.md)
template <typename T>
void scanByCounts(const Volume& v, VolumeStats& s) {
    using U = std::make_unsigned_t<T>;
    constexpr std::size_t kValues = std::size_t(1) << (8 * sizeof(T));
    constexpr int kOffset = std::is_signed_v<T> ? int(kValues / 2) : 0;  // stored value = index - offset
    std::vector<std::uint64_t> counts(kValues, 0);
    const T* d = reinterpret_cast<const T*>(v.voxels.data());
    const std::int64_t n = v.voxelCount();
    for (std::int64_t i = 0; i < n; ++i) counts[U(U(d[i]) ^ U(kOffset))]++;
    int first = 0, last = int(kValues) - 1;
    while (counts[std::size_t(first)] == 0) ++first;
    while (counts[std::size_t(last)] == 0) --last;
    const double lo = double(first - kOffset), hi = double(last - kOffset);
    double sum = 0;
    for (int k = first; k <= last; ++k) sum += double(counts[std::size_t(k)]) * double(k - kOffset);
    const double a = v.header.rescale_slope, b = v.header.rescale_intercept;
    s.min = std::min(a * lo + b, a * hi + b);
    s.max = std::max(a * lo + b, a * hi + b);
    s.mean = a * (sum / double(n)) + b;
    s.histogram.assign(kHistogramBins, 0);
    const double width = hi - lo;
    const double per = width > 0 ? kHistogramBins / width : 0;
    for (int k = first; k <= last; ++k) {
        if (counts[std::size_t(k)] == 0) continue;
        int bin = std::min(kHistogramBins - 1, int((double(k - kOffset) - lo) * per));
        if (a < 0) bin = kHistogramBins - 1 - bin;
        s.histogram[std::size_t(bin)] += counts[std::size_t(k)];
    }
}

template <typename T>
void scan(const Volume& v, VolumeStats& s) {
    if constexpr (sizeof(T) <= 2 && std::is_integral_v<T>) {
        return scanByCounts<T>(v, s);
    }
    const T* d = reinterpret_cast<const T*>(v.voxels.data());
    const std::int64_t n = v.voxelCount();
    double lo = std::numeric_limits<double>::infinity(), hi = -lo, sum = 0;
    for (std::int64_t i = 0; i < n; ++i) {
        const double x = static_cast<double>(d[i]);
        if constexpr (std::is_floating_point_v<T>) {
            if (!std::isfinite(x)) {
                if (s.non_finite++ == 0) s.first_non_finite = i;
                continue;
            }
        }
        lo = std::min(lo, x);
        hi = std::max(hi, x);
        sum += x;
    }
    const std::int64_t finite = n - std::int64_t(s.non_finite);
    if (finite == 0) return;
    const double a = v.header.rescale_slope, b = v.header.rescale_intercept;
    s.min = std::min(a * lo + b, a * hi + b);
    s.max = std::max(a * lo + b, a * hi + b);
    s.mean = a * (sum / double(finite)) + b;
    s.histogram.assign(kHistogramBins, 0);
    const double width = hi - lo;
    const double per = width > 0 ? kHistogramBins / width : 0;
    const bool flip = a < 0;  // the physical values run the other way
    for (std::int64_t i = 0; i < n; ++i) {
        const double x = static_cast<double>(d[i]);
        if constexpr (std::is_floating_point_v<T>) {
            if (!std::isfinite(x)) continue;
        }
        int bin = std::min(kHistogramBins - 1, int((x - lo) * per));
        if (flip) bin = kHistogramBins - 1 - bin;
        s.histogram[std::size_t(bin)]++;
    }
}

}  // namespace

VolumeStats volumeStats(const Volume& v) {
    VolumeStats s;
    withVoxelType(v.header.type, [&](auto t) { scan<decltype(t)>(v, s); });
    return s;
}

namespace {
// Row by row: the first and last visible voxel of each row widen the box along x, and a row with
// any widens it along y and z. 8- and 16-bit voxels test through a table of the stored values.
template <typename T>
std::optional<std::array<std::array<std::int64_t, 3>, 2>> box(const Volume& v, double threshold) {
    const T* d = reinterpret_cast<const T*>(v.voxels.data());
    const auto& n = v.header.dims;
    const double a = v.header.rescale_slope, b = v.header.rescale_intercept;
    constexpr bool kTable = sizeof(T) <= 2 && std::is_integral_v<T>;
    std::vector<std::uint8_t> visible;
    if constexpr (kTable) {
        using U = std::make_unsigned_t<T>;
        visible.resize(std::size_t(1) << (8 * sizeof(T)));
        for (std::size_t k = 0; k < visible.size(); ++k)
            visible[k] = a * static_cast<double>(static_cast<T>(U(k))) + b >= threshold;
    }
    const auto shows = [&](T x) {
        if constexpr (kTable) {
            return visible[std::make_unsigned_t<T>(x)] != 0;
        } else {
            return a * static_cast<double>(x) + b >= threshold;
        }
    };
    std::array<std::int64_t, 3> lo{n[0], n[1], n[2]}, hi{-1, -1, -1};
    for (std::int64_t z = 0; z < n[2]; ++z)
        for (std::int64_t y = 0; y < n[1]; ++y) {
            const T* row = d + std::size_t(n[0]) * std::size_t(y + n[1] * z);
            std::int64_t first = 0;
            while (first < n[0] && !shows(row[first])) ++first;
            if (first == n[0]) continue;
            std::int64_t last = n[0] - 1;
            while (!shows(row[last])) --last;
            lo = {std::min(lo[0], first), std::min(lo[1], y), std::min(lo[2], z)};
            hi = {std::max(hi[0], last), std::max(hi[1], y), std::max(hi[2], z)};
        }
    if (hi[0] < 0) return std::nullopt;
    return std::array<std::array<std::int64_t, 3>, 2>{lo, hi};
}
}  // namespace

std::optional<std::array<std::array<std::int64_t, 3>, 2>> contentBox(const Volume& v, double threshold) {
    return withVoxelType(v.header.type, [&](auto t) { return box<decltype(t)>(v, threshold); });
}

double VolumeStats::percentile(double fraction) const {
    std::uint64_t total = 0;
    for (auto c : histogram) total += c;
    if (total == 0 || max <= min) return min;
    const double want = std::clamp(fraction, 0.0, 1.0) * double(total);
    double seen = 0;
    const double bin_width = (max - min) / kHistogramBins;
    for (int b = 0; b < kHistogramBins; ++b) {
        const double c = double(histogram[std::size_t(b)]);
        if (seen + c >= want && c > 0) return min + bin_width * (b + (want - seen) / c);
        seen += c;
    }
    return max;
}

double VolumeStats::otsuThreshold() const {
    std::uint64_t total = 0;
    double sum_all = 0;
    for (int b = 0; b < int(histogram.size()); ++b) {
        total += histogram[std::size_t(b)];
        sum_all += double(b) * double(histogram[std::size_t(b)]);
    }
    if (total == 0 || max <= min) return min;
    double w0 = 0, sum0 = 0, best = -1;
    int best_bin = 0;
    for (int b = 0; b < int(histogram.size()) - 1; ++b) {
        w0 += double(histogram[std::size_t(b)]);
        sum0 += double(b) * double(histogram[std::size_t(b)]);
        const double w1 = double(total) - w0;
        if (w0 == 0 || w1 == 0) continue;
        const double m0 = sum0 / w0, m1 = (sum_all - sum0) / w1;
        const double between = w0 * w1 * (m0 - m1) * (m0 - m1);
        if (between > best) {
            best = between;
            best_bin = b;
        }
    }
    return min + (max - min) * (best_bin + 1) / double(histogram.size());
}

}  // namespace fracvol::volume
