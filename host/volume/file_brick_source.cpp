#include "host/volume/file_brick_source.h"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cstring>
#include <thread>

#include "host/common/error.h"
#include "host/render/brick_pool.h"
#include "kernels/shared/brick_source.h"

namespace fracvol::volume {
namespace {

template <typename T>
void fillApron(const std::uint8_t* voxels, const std::array<int, 3>& n, const std::array<int, 3>& o, int E,
               double scale, double offset, float* out) {
    const T* v = reinterpret_cast<const T*>(voxels);
    for (int jz = 0; jz < E; ++jz) {
        const int gz = shared::fv_apron_voxel(o[2], jz, n[2]);
        for (int jy = 0; jy < E; ++jy) {
            const int gy = shared::fv_apron_voxel(o[1], jy, n[1]);
            const T* row = v + std::size_t(n[0]) * (std::size_t(gy) + std::size_t(n[1]) * std::size_t(gz));
            for (int jx = 0; jx < E; ++jx) {
                const int gx = shared::fv_apron_voxel(o[0], jx, n[0]);
                *out++ = static_cast<float>(scale * static_cast<double>(row[gx]) + offset);
            }
        }
    }
}

void fillApronOf(const Volume& vol, const std::array<int, 3>& n, const std::array<int, 3>& o, int E, double scale,
                 double offset, float* out) {
    withVoxelType(vol.header.type,
                  [&](auto t) { fillApron<decltype(t)>(vol.voxels.data(), n, o, E, scale, offset, out); });
}

}  // namespace

FileBrickSource::FileBrickSource(std::shared_ptr<const Volume> volume, ValueWindow window, int threads)
    : volume_(std::move(volume)), threads_(threads > 0 ? threads : int(std::max(1u, std::thread::hardware_concurrency()))) {
    if (!(window.hi > window.lo)) throw InputError("the value window must have hi > lo");
    const double width = window.hi - window.lo;
    scale_ = volume_->header.rescale_slope / width;
    offset_ = (volume_->header.rescale_intercept - window.lo) / width;
}

float FileBrickSource::mappedValue(int x, int y, int z) const {
    const auto& d = volume_->header.dims;
    const std::int64_t i = x + d[0] * (y + d[1] * std::int64_t(z));
    const double stored = (volume_->value(i) - volume_->header.rescale_intercept) / volume_->header.rescale_slope;
    return static_cast<float>(scale_ * stored + offset_);
}

ProducedBricks FileBrickSource::produce(RenderBackend& backend, int pool, const std::vector<BrickPlacement>& placements,
                                        int cell_shift) const {
    const auto t0 = std::chrono::steady_clock::now();
    const int B = backend.brickSize();
    const int shift = std::countr_zero(unsigned(B));
    const auto& hd = volume_->header.dims;
    const std::array<int, 3> n{int(hd[0]), int(hd[1]), int(hd[2])};
    if (cell_shift < 1 || cell_shift > shift)
        throw RuntimeError("FileBrickSource: cell shift " + std::to_string(cell_shift) + " outside [1, " +
                           std::to_string(shift) + "]");
    const int E = shared::fv_apron_edge(shift), e = shared::fv_slot_edge(shift);
    const std::size_t slot_voxels = std::size_t(e) * e * e;
    const int per = shared::fv_brick_cells_along(shift, cell_shift);
    const std::size_t cells = std::size_t(per) * per * per;
    ProducedBricks out;
    out.cell_minmax.resize(2 * cells * placements.size());
    out.brick_iterations.assign(placements.size(), 0);

    // In batches, a brick's bytes made by a worker each, written by this thread (writeBrick is
    // not thread-safe), so that at most a batch of bricks is held on the host.
    const std::size_t batch = std::size_t(4 * threads_);
    std::vector<std::vector<std::uint8_t>> bytes(batch);
    for (std::size_t first = 0; first < placements.size(); first += batch) {
        const std::size_t count = std::min(batch, placements.size() - first);
        auto work = [&](std::size_t worker) {
            std::vector<float> apron(std::size_t(E) * E * E);
            const std::vector<std::uint8_t> periods(apron.size(), 0);
            for (std::size_t k = worker; k < count; k += std::size_t(threads_)) {
                const BrickPlacement pl = placements[first + k];
                const shared::FvBrickId id = shared::fv_brick_id(pl.brick, n[0], n[1], n[2], shift);
                const std::array<int, 3> o{shared::fv_brick_origin(id.x, shift, 0), shared::fv_brick_origin(id.y, shift, 0),
                                           shared::fv_brick_origin(id.z, shift, 0)};
                fillApronOf(*volume_, n, o, E, scale_, offset_, apron.data());
                std::vector<std::uint8_t>& b = bytes[k];
                b.assign(slot_voxels * kPoolBytesPerVoxel + 1, 0);
                float* values = reinterpret_cast<float*>(b.data());
                std::uint32_t* gradients = reinterpret_cast<std::uint32_t*>(b.data() + slot_voxels * 4);
                std::uint8_t* slot_periods = b.data() + slot_voxels * 8;
                std::uint8_t* periodic = b.data() + slot_voxels * 9;
                for (int lz = 0; lz < e; ++lz)
                    for (int ly = 0; ly < e; ++ly)
                        shared::fv_brick_fill_row_from_apron(apron.data(), periods.data(), n[0], n[1], n[2], shift,
                                                             pl.brick, 0, ly, lz, values, gradients, slot_periods,
                                                             periodic);
                float* mm = out.cell_minmax.data() + 2 * cells * (first + k);
                for (int c = 0; c < static_cast<int>(cells); ++c) {
                    mm[2 * c] = FV_INFINITY;
                    mm[2 * c + 1] = -FV_INFINITY;
                    shared::fv_slot_cell_minmax(values, 0, n[0], n[1], n[2], shift, pl.brick, cell_shift, c % per,
                                                (c / per) % per, c / (per * per), &mm[2 * c], &mm[2 * c + 1]);
                }
            }
        };
        std::vector<std::thread> workers;
        for (int w = 1; w < threads_ && std::size_t(w) < count; ++w) workers.emplace_back(work, std::size_t(w));
        work(0);
        for (auto& t : workers) t.join();
        for (std::size_t k = 0; k < count; ++k) backend.writeBrick(pool, placements[first + k].slot, std::move(bytes[k]));
    }
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
}

}  // namespace fracvol::volume
