#include "host/lod/file_levels.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <thread>

#include "host/common/error.h"
#include "kernels/shared/brick_source.h"

namespace fracvol::lod {
namespace {

using Clock = std::chrono::steady_clock;

std::size_t voxelsOf(const Dims64& n) { return std::size_t(n[0]) * std::size_t(n[1]) * std::size_t(n[2]); }

// Runs f(z) for z in [0, count) on `threads` threads, planes interleaved.
void forPlanes(std::int64_t count, int threads, const std::function<void(std::int64_t)>& f) {
    std::vector<std::thread> workers;
    auto work = [&](int w) {
        for (std::int64_t z = w; z < count; z += threads) f(z);
    };
    for (int w = 1; w < threads && w < count; ++w) workers.emplace_back(work, w);
    work(0);
    for (auto& t : workers) t.join();
}

// Level L + 1 (`out`, dims m) from level L (read through `at`, dims n): the tent [1 2 1] / 4
// along each axis about the even voxels, the volume's faces repeated. Fixed order of sums, so
// the result does not depend on the thread count.
template <typename At>
void filterLevel(const At& at, const Dims64& n, const Dims64& m, std::vector<float>& out, int threads) {
    out.resize(voxelsOf(m));
    static constexpr float w[3] = {0.25f, 0.5f, 0.25f};
    forPlanes(m[2], threads, [&](std::int64_t z) {
        std::int64_t zs[3], ys[3], xs[3];
        for (int d = 0; d < 3; ++d) zs[d] = std::clamp<std::int64_t>(2 * z - 1 + d, 0, n[2] - 1);
        for (std::int64_t y = 0; y < m[1]; ++y) {
            for (int d = 0; d < 3; ++d) ys[d] = std::clamp<std::int64_t>(2 * y - 1 + d, 0, n[1] - 1);
            float* row = out.data() + std::size_t(m[0]) * std::size_t(y + m[1] * z);
            for (std::int64_t x = 0; x < m[0]; ++x) {
                for (int d = 0; d < 3; ++d) xs[d] = std::clamp<std::int64_t>(2 * x - 1 + d, 0, n[0] - 1);
                float sz = 0.0f;
                for (int dz = 0; dz < 3; ++dz) {
                    float sy = 0.0f;
                    for (int dy = 0; dy < 3; ++dy) {
                        float sx = 0.0f;
                        for (int dx = 0; dx < 3; ++dx) sx += w[dx] * at(xs[dx], ys[dy], zs[dz]);
                        sy += w[dy] * sx;
                    }
                    sz += w[dz] * sy;
                }
                row[x] = sz;
            }
        }
    });
}

}  // namespace

std::uint64_t FileLevels::bytesFor(const Pyramid& pyramid) {
    std::uint64_t bytes = 0;
    for (int l = 1; l < pyramid.levels; ++l) bytes += std::uint64_t(voxelsOf(pyramid.dims(l))) * sizeof(float);
    return bytes;
}

FileLevels::FileLevels(std::shared_ptr<const volume::Volume> volume, volume::ValueWindow window, const Pyramid& pyramid,
                       int threads)
    : volume_(std::move(volume)), pyramid_(pyramid) {
    const auto t0 = Clock::now();
    const auto& d = volume_->header.dims;
    if (pyramid.dims0 != Dims64{d[0], d[1], d[2]})
        throw InputError("the levels' lattice (" + std::to_string(pyramid.dims0[0]) + " x " +
                         std::to_string(pyramid.dims0[1]) + " x " + std::to_string(pyramid.dims0[2]) +
                         ") is not the volume's (" + std::to_string(d[0]) + " x " + std::to_string(d[1]) + " x " +
                         std::to_string(d[2]) + ")");
    if (!(window.hi > window.lo)) throw InputError("the value window must have hi > lo");
    const double width = window.hi - window.lo;
    scale_ = volume_->header.rescale_slope / width;
    offset_ = (volume_->header.rescale_intercept - window.lo) / width;
    if (threads <= 0) threads = int(std::max(1u, std::thread::hardware_concurrency()));
    filtered_.resize(std::size_t(std::max(0, pyramid.levels - 1)));
    for (int l = 1; l < pyramid.levels; ++l) {
        const Dims64 n = pyramid.dims(l - 1), m = pyramid.dims(l);
        auto& out = filtered_[std::size_t(l - 1)];
        if (l == 1) {
            volume::withVoxelType(volume_->header.type, [&](auto t) {
                using T = decltype(t);
                const T* v = reinterpret_cast<const T*>(volume_->voxels.data());
                const auto at = [&](std::int64_t x, std::int64_t y, std::int64_t z) {
                    return float(scale_ * double(v[std::size_t(x) + std::size_t(n[0]) * std::size_t(y + n[1] * z)]) +
                                 offset_);
                };
                filterLevel(at, n, m, out, threads);
                return 0;
            });
        } else {
            const std::vector<float>& in = filtered_[std::size_t(l - 2)];
            const auto at = [&](std::int64_t x, std::int64_t y, std::int64_t z) {
                return in[std::size_t(x) + std::size_t(n[0]) * std::size_t(y + n[1] * z)];
            };
            filterLevel(at, n, m, out, threads);
        }
    }
    filter_seconds_ = std::chrono::duration<double>(Clock::now() - t0).count();
}

float FileLevels::value(int level, std::int64_t x, std::int64_t y, std::int64_t z) const {
    const Dims64 n = pyramid_.dims(level);
    const std::size_t i = std::size_t(x) + std::size_t(n[0]) * std::size_t(y + n[1] * z);
    if (level > 0) return filtered_[std::size_t(level - 1)][i];
    return volume::withVoxelType(volume_->header.type, [&](auto t) {
        using T = decltype(t);
        return float(scale_ * double(reinterpret_cast<const T*>(volume_->voxels.data())[i]) + offset_);
    });
}

void FileLevels::fillApron(const BrickKey& key, float* out) const {
    const int B = pyramid_.brickSize(), E = B + 3;
    const std::array<int, 6> b = apronBounds(pyramid_, key);
    const std::int64_t o[3] = {key.x * B - 1, key.y * B - 1, key.z * B - 1};
    const Dims64 n = pyramid_.dims(key.level);
    const auto fill = [&](const auto& row_at) {
        for (int jz = 0; jz < E; ++jz) {
            const std::int64_t z = o[2] + std::clamp(jz, b[2], b[5]);
            for (int jy = 0; jy < E; ++jy) {
                const std::int64_t y = o[1] + std::clamp(jy, b[1], b[4]);
                const std::size_t row = std::size_t(n[0]) * std::size_t(y + n[1] * z);
                for (int jx = 0; jx < E; ++jx) *out++ = row_at(row + std::size_t(o[0] + std::clamp(jx, b[0], b[3])));
            }
        }
    };
    if (key.level > 0) {
        const std::vector<float>& level = filtered_[std::size_t(key.level - 1)];
        fill([&](std::size_t i) { return level[i]; });
        return;
    }
    volume::withVoxelType(volume_->header.type, [&](auto t) {
        using T = decltype(t);
        const T* v = reinterpret_cast<const T*>(volume_->voxels.data());
        fill([&](std::size_t i) { return float(scale_ * double(v[i]) + offset_); });
        return 0;
    });
}

std::pair<float, float> FileLevels::brickRange(const BrickKey& key) const {
    // the slot holds apron indices 1 .. B + 1 (clamped to the lattice)
    const int B = pyramid_.brickSize();
    const std::array<int, 6> b = apronBounds(pyramid_, key);
    const std::int64_t o[3] = {key.x * B - 1, key.y * B - 1, key.z * B - 1};
    float lo = INFINITY, hi = -INFINITY;
    for (int jz = 1; jz <= B + 1; ++jz)
        for (int jy = 1; jy <= B + 1; ++jy)
            for (int jx = 1; jx <= B + 1; ++jx) {
                const float v = value(key.level, o[0] + std::clamp(jx, b[0], b[3]), o[1] + std::clamp(jy, b[1], b[4]),
                                      o[2] + std::clamp(jz, b[2], b[5]));
                lo = std::min(lo, v);
                hi = std::max(hi, v);
            }
    return {lo, hi};
}

std::string fileStoreKey(const volume::Volume& volume, volume::ValueWindow window, int brick_size) {
    const auto& h = volume.header;
    std::ostringstream s;
    s.precision(17);
    s << "fracvol multi-resolution bricks v1, file volume, levels by the tent [1 2 1] / 4\n";
    for (const auto& f : h.files) {
        std::error_code ec;
        const auto size = std::filesystem::file_size(f, ec);
        const auto mtime = std::filesystem::last_write_time(f, ec);
        s << "file " << std::filesystem::absolute(f).lexically_normal().string() << " size " << (ec ? 0 : size)
          << " mtime " << (ec ? 0 : mtime.time_since_epoch().count()) << "\n";
    }
    s << "dims " << h.dims[0] << " " << h.dims[1] << " " << h.dims[2] << " " << volume::voxelTypeName(h.type)
      << " rescale " << h.rescale_slope << " " << h.rescale_intercept << "\n";
    s << "window " << window.lo << " " << window.hi << "\nbrick " << brick_size << "\n";
    return s.str();
}

bool FileLodSource::provedEmpty(const BrickKey& key) const {
    const auto [lo, hi] = levels_->brickRange(key);
    return cell_empty_(lo, hi);
}

LodMade FileLodSource::make(LodDevice& device, const std::vector<BrickKey>& keys, const std::vector<int>& slots) const {
    const auto t0 = Clock::now();
    const std::size_t n = std::size_t(shared::fv_apron_voxels(levels_->pyramid().shift));
    std::vector<float> aprons(n * keys.size());
    std::vector<LodBrickJob> jobs(keys.size());
    for (std::size_t k = 0; k < keys.size(); ++k) {
        levels_->fillApron(keys[k], aprons.data() + n * k);
        jobs[k].slot = slots[k];
        jobs[k].bounds = apronBounds(levels_->pyramid(), keys[k]);
    }
    const double fill_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    LodMade made;
    made.produced = device.produceFromAprons(jobs, aprons);
    made.produced.seconds += fill_seconds;
    return made;
}

}  // namespace fracvol::lod
