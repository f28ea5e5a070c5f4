// The multi-resolution device as the C++ twin: kernels/shared/lod*.h run in host loops over the
// same data layout as the OpenCL buffers, so the two can be compared pixel for pixel.
#include <chrono>
#include <cstring>

#include "host/common/error.h"
#include "host/reference/reference_lod_device.h"
#include "kernels/shared/fractal.h"
#include "kernels/shared/lod.h"

namespace fracvol {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

class ReferenceLodDevice final : public LodDevice {
public:
    std::string name() const override { return "reference"; }
    std::string deviceName() const override { return "the C++ twin (host)"; }
    bool supportsDouble() const override { return true; }
    std::uint64_t memoryBytes() const override { return std::uint64_t(1) << 40; }
    bool buffersInHostMemory() const override { return true; }

    void createPool(int brick_shift, int slots) override {
        brick_shift_ = brick_shift;
        slots_ = slots;
        const std::size_t n = std::size_t(slots) * shared::fv_slot_voxels(brick_shift);
        values_.assign(n, 0.0f);
        gradients_.assign(n, 0);
        periods_.assign(n + FV_BYTE_GATHER_PAD, 0);
        masks_.assign(2 * std::size_t(slots), 0);
        touched_.assign(std::size_t(slots), 0);
    }

    LodProduced produce(const FvFractalParams& p, const FractalParams64& p64,
                        const std::vector<LodBrickJob>& jobs) override {
        const auto t0 = Clock::now();
        const int s = brick_shift_, E = shared::fv_apron_edge(s), n = shared::fv_apron_voxels(s);
        LodProduced out;
        out.cell_minmax.resize(jobs.size() * 128);
        std::vector<float> apron(n);
        std::vector<std::uint8_t> apron_periods(n);
        for (std::size_t k = 0; k < jobs.size(); ++k) {
            const LodBrickJob& job = jobs[k];
            const auto& b = job.bounds;
            const auto& r = job.reals;
            for (int j = 0; j < n; ++j) {
                const int jx = shared::clamp(j % E, b[0], b[3]), jy = shared::clamp((j / E) % E, b[1], b[4]),
                          jz = shared::clamp(j / (E * E), b[2], b[5]);
                if (job.f64) {
                    const shared::FvFractalPoint f = shared::fv_fractal_point_f64(
                        &p, p64.data(), r[0] + double(jx) * r[3], r[1] + double(jy) * r[4], r[2] + double(jz) * r[5]);
                    apron[j] = f.value;
                    apron_periods[j] = std::uint8_t(std::min(f.period, 255));
                    out.iterations += std::uint64_t(f.iterations);
                } else {
                    // the expressions of fv_lod_apron_f32, lane by lane
                    const shared::FvFractalLanes f = shared::fv_fractal_lanes(
                        &p, float(r[0]) + float(jx) * float(r[3]), float(r[1]) + float(jy) * float(r[4]),
                        float(r[2]) + float(jz) * float(r[5]));
                    apron[j] = f.value;
                    apron_periods[j] = std::uint8_t(std::min(f.period, 255));
                    out.iterations += std::uint64_t(f.iterations);
                }
            }
            fillSlot(job, apron.data(), apron_periods.data(), out.cell_minmax.data() + 128 * k);
        }
        out.seconds = since(t0);
        return out;
    }

    LodProduced produceFromAprons(const std::vector<LodBrickJob>& jobs, const std::vector<float>& apron_values) override {
        const auto t0 = Clock::now();
        const std::size_t n = std::size_t(shared::fv_apron_voxels(brick_shift_));
        checkAprons(jobs, apron_values);
        LodProduced out;
        out.cell_minmax.resize(jobs.size() * 128);
        const std::vector<std::uint8_t> periods(n, 0);
        for (std::size_t k = 0; k < jobs.size(); ++k)
            fillSlot(jobs[k], apron_values.data() + k * n, periods.data(), out.cell_minmax.data() + 128 * k);
        out.seconds = since(t0);
        return out;
    }

    void setCellMasks(const std::vector<int>& slots, const std::vector<std::uint32_t>& masks) override {
        for (std::size_t i = 0; i < slots.size(); ++i) {
            masks_[2 * std::size_t(slots[i])] = masks[2 * i];
            masks_[2 * std::size_t(slots[i]) + 1] = masks[2 * i + 1];
        }
    }

    void readSlot(int slot, std::uint8_t* out) override {
        const std::size_t v = shared::fv_slot_voxels(brick_shift_), o = std::size_t(slot) * v;
        std::memcpy(out, values_.data() + o, v * 4);
        std::memcpy(out + v * 4, gradients_.data() + o, v * 4);
        std::memcpy(out + v * 8, periods_.data() + o, v);
    }
    void writeSlot(int slot, const std::uint8_t* in) override {
        const std::size_t v = shared::fv_slot_voxels(brick_shift_), o = std::size_t(slot) * v;
        std::memcpy(values_.data() + o, in, v * 4);
        std::memcpy(gradients_.data() + o, in + v * 4, v * 4);
        std::memcpy(periods_.data() + o, in + v * 8, v);
    }

    void beginFrame(const FvRenderParams& params, const std::vector<FvLutEntry>& lut,
                    const std::vector<float4>& palette, const std::vector<FvLodLevel>& levels,
                    std::size_t table_entries) override {
        params_ = params;
        lut_ = packLut(lut);
        palette_ = palette;
        if (palette_.empty()) palette_.push_back(float4{});
        levels_ = levels;
        table_.assign(table_entries, -1);
        requested_.assign(table_entries, 0);
    }
    void updatePageTable(const std::vector<int>& table, std::size_t first, std::size_t count) override {
        std::copy(table.begin() + std::ptrdiff_t(first), table.begin() + std::ptrdiff_t(first + count),
                  table_.begin() + std::ptrdiff_t(first));
    }

    void updatePageEntries(const std::vector<int>& table, const std::vector<int>& entries) override {
        for (int e : entries) table_[std::size_t(e)] = table[std::size_t(e)];
    }

    LodTilePass renderTile(const FvLodParams& q, const std::vector<std::uint32_t>& list,
                           const std::vector<FvLodResume>& resume) override {
        const auto t0 = Clock::now();
        LodTilePass pass;
        const std::size_t pixels = list.empty() ? std::size_t(q.tile_w) * q.tile_h : list.size();
        checkResume(pixels, resume);
        pass.rgba.resize(pixels);
        pass.counts.resize(3 * pixels);
        pass.resume.resize(pixels);
        std::vector<int> misses(kLodMissCapacity);
        std::uint32_t miss_count = 0;
        std::fill(touched_.begin(), touched_.end(), 0);
        shared::FvLodView V{values_.data(), gradients_.data(), periods_.data(), masks_.data(), levels_.data(),
                            table_.data(), requested_.data(), misses.data(), &miss_count, touched_.data(),
                            &pass.status};
        for (std::size_t i = 0; i < pixels; ++i) {
                const int x = list.empty() ? q.tile_x + int(i % std::size_t(q.tile_w)) : int(list[i] & 0xffffu);
                const int y = list.empty() ? q.tile_y + int(i / std::size_t(q.tile_w)) : int(list[i] >> 16);
                FvLodResume state{};
                state.level = -1;
                if (!resume.empty()) state = resume[i];
                const shared::FvLodPixel px =
                    shared::fv_lod_march(&params_, &q, lut_.data(), palette_.data(), &V, x, y, &state);
                pass.resume[i] = state;
                pass.rgba[i] = px.rgba;
                pass.counts[3 * i] = px.samples;
                pass.counts[3 * i + 1] = px.skipped;
                pass.counts[3 * i + 2] = px.misses;
            }
        const std::size_t listed = std::min<std::size_t>(miss_count, kLodMissCapacity);
        pass.misses.assign(misses.begin(), misses.begin() + std::ptrdiff_t(listed));
        pass.misses_truncated = miss_count > std::uint32_t(kLodMissCapacity);
        if (pass.misses_truncated)
            std::fill(requested_.begin(), requested_.end(), 0);
        else
            for (int e : pass.misses) requested_[std::size_t(e)] = 0;
        pass.touched = touched_;
        pass.seconds = since(t0);
        return pass;
    }

private:
    // The slot of `job` from its apron block, and its cells' min/max (kernels/lod.cl's
    // fv_lod_bricks_from_apron and fv_lod_cells_minmax).
    void fillSlot(const LodBrickJob& job, const float* apron, const std::uint8_t* apron_periods, float* minmax) {
        const int s = brick_shift_, e = shared::fv_slot_edge(s);
        const int* b = job.bounds.data();
        for (int lz = 0; lz < e; ++lz)
            for (int ly = 0; ly < e; ++ly)
                shared::fv_lod_fill_row(apron, apron_periods, b, s, job.slot, ly, lz, values_.data(),
                                        gradients_.data(), periods_.data());
        for (int c = 0; c < 64; ++c) {
            float lo = FV_INFINITY, hi = -FV_INFINITY;
            shared::fv_lod_cell_minmax(values_.data(), b, s, job.slot, s - 2, c % 4, (c / 4) % 4, c / 16, &lo, &hi);
            minmax[2 * c] = lo;
            minmax[2 * c + 1] = hi;
        }
    }

    std::vector<float> values_;
    std::vector<std::uint32_t> gradients_;
    std::vector<std::uint8_t> periods_;
    std::vector<std::uint32_t> masks_;
    std::vector<std::uint8_t> touched_;
    FvRenderParams params_{};
    std::vector<std::uint32_t> lut_;
    std::vector<float4> palette_;
    std::vector<FvLodLevel> levels_;
    std::vector<int> table_;
    std::vector<std::uint32_t> requested_;
};

}  // namespace

std::unique_ptr<LodDevice> makeReferenceLodDevice() { return std::make_unique<ReferenceLodDevice>(); }

}  // namespace fracvol
