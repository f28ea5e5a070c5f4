// The multi-resolution device on OpenCL: kernels/lod.cl on one device, one in-order queue.
#include <chrono>
#include <cstring>
#include <optional>

#include "host/cl/cl_error.h"
#include "host/cl/device.h"
#include "host/cl/host_backed_buffer.h"
#include "host/cl/launch.h"
#include "host/cl/program_cache.h"
#include "host/common/error.h"
#include "host/render/lod_device.h"
#include "kernels/shared/lod.h"
#include "kernels/sources.h"

namespace fracvol {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

constexpr int kLanes = 16;  // FV_LANES of kernels/lod.cl's float apron kernel

class OpenClLodDevice final : public LodDevice {
public:
    OpenClLodDevice(const std::string& selector, const std::string& extra) {
        info_ = cl_util::selectDevice(selector);
        cl_util::requireDeviceCanRunKernels(info_);
        try {
            context_ = cl::Context(info_.device);
            queue_ = cl::CommandQueue(context_, info_.device);
        } catch (const cl::Error& e) {
            cl_util::rethrow(e, "creating a context and queue on " + info_.name);
        }
        const std::string ext = info_.device.getInfo<CL_DEVICE_EXTENSIONS>();
        fp64_ = ext.find("cl_khr_fp64") != std::string::npos;
        programs_.emplace(context_, info_.device, extra);
    }
    ~OpenClLodDevice() override {
        try {
            if (queue_()) queue_.finish();
        } catch (const cl::Error&) {
        }
    }

    std::string name() const override { return "opencl"; }
    std::string deviceName() const override { return info_.name; }
    bool supportsDouble() const override { return fp64_; }
    std::uint64_t memoryBytes() const override { return info_.global_mem_bytes; }
    bool buffersInHostMemory() const override { return info_.type == "CPU"; }

    void prepare() override {
        try {
            cl::Program& prog = program();
            // PoCL generates each kernel's code at its creation or first launch: create them now
            for (const char* name : {"fv_lod_render", "fv_lod_apron_f32", "fv_lod_bricks_from_apron", "fv_lod_cells_minmax"})
                (void)cl::Kernel(prog, name);
        } catch (const cl::Error& e) {
            cl_util::rethrow(e, "building kernels/lod.cl");
        }
    }

    void createPool(int brick_shift, int slots) override {
        brick_shift_ = brick_shift;
        slots_ = slots;
        const std::size_t n = std::size_t(slots) * shared::fv_slot_voxels(brick_shift);
        try {
            // nothing queued may still use the old pool's memory once it is freed below
            queue_.finish();
            values_ = gradients_ = periods_ = cl::Buffer();
            // on a CPU device in huge pages of ours (host/cl/host_backed_buffer.h)
            const bool cpu = buffersInHostMemory();
            values_ = cl_util::hostBackedBuffer(context_, n * sizeof(float), cpu, host_values_);
            gradients_ = cl_util::hostBackedBuffer(context_, n * sizeof(std::uint32_t), cpu, host_gradients_);
            periods_ = cl_util::hostBackedBuffer(context_, n + FV_BYTE_GATHER_PAD, cpu, host_periods_);
            masks_ = cl::Buffer(context_, CL_MEM_READ_WRITE, 2 * std::size_t(slots) * sizeof(std::uint32_t));
            touched_ = cl::Buffer(context_, CL_MEM_READ_WRITE, std::size_t(slots));
            const cl_uint zero = 0;
            queue_.enqueueFillBuffer(masks_, zero, 0, 2 * std::size_t(slots) * sizeof(std::uint32_t));
            const cl_uchar z8 = 0;
            queue_.enqueueFillBuffer(periods_, z8, 0, n + FV_BYTE_GATHER_PAD);
        } catch (const cl::Error& e) {
            cl_util::rethrow(e, "allocating the brick pool of " + std::to_string(slots) + " slots");
        }
    }

    LodProduced produce(const FvFractalParams& p, const FractalParams64& p64,
                        const std::vector<LodBrickJob>& jobs) override {
        const auto t0 = Clock::now();
        LodProduced out;
        out.cell_minmax.resize(jobs.size() * 128);
        // float and double jobs are two batches through the same slot and min/max kernels
        for (const bool f64 : {false, true}) {
            std::vector<std::size_t> batch;
            for (std::size_t k = 0; k < jobs.size(); ++k)
                if (jobs[k].f64 == f64) batch.push_back(k);
            if (!batch.empty()) produceBatch(p, p64, jobs, batch, f64, out);
        }
        out.seconds = since(t0);
        return out;
    }

    void produceBatch(const FvFractalParams& p, const FractalParams64& p64, const std::vector<LodBrickJob>& jobs,
                      const std::vector<std::size_t>& batch, bool f64, LodProduced& out) {
        if (f64 && !fp64_)
            throw InputError("device " + info_.name +
                             " has no cl_khr_fp64, which the bricks of this zoom need (fractal.precision = double or "
                             "auto): choose a device with double precision or set fractal.precision = float");
        const int s = brick_shift_, n = shared::fv_apron_voxels(s);
        const int packets = (n + kLanes - 1) / kLanes;
        const std::size_t count = batch.size();
        std::vector<int> bounds, slots;
        std::vector<float> reals32;
        std::vector<double> reals64;
        for (std::size_t k : batch) {
            const LodBrickJob& j = jobs[k];
            bounds.insert(bounds.end(), j.bounds.begin(), j.bounds.end());
            slots.push_back(j.slot);
            for (double r : j.reals) {
                if (f64)
                    reals64.push_back(r);
                else
                    reals32.push_back(float(r));
            }
        }
        const std::size_t words = f64 ? count * std::size_t(n) : count * std::size_t(packets);
        std::vector<cl_uint> iterations(words);
        try {
            makeKernels();
            auto input = [&](const void* data, std::size_t bytes) {
                return cl::Buffer(context_, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, bytes, const_cast<void*>(data));
            };
            cl::Buffer params = input(&p, sizeof(p));
            cl::Buffer bounds_buf = input(bounds.data(), bounds.size() * sizeof(int));
            // the batch's scratch, kept between batches (fresh buffers cost page faults each time)
            const cl::Buffer& apron = scratch(apron_, apron_bytes_, count * n * sizeof(float));
            const cl::Buffer& apron_periods = scratch(apron_periods_, apron_periods_bytes_, count * n);
            const cl::Buffer& iter_buf = scratch(iterations_, iterations_bytes_, words * sizeof(cl_uint));
            if (f64) {
                cl::Buffer p64buf = input(p64.data(), p64.size() * sizeof(double));
                cl::Buffer reals = input(reals64.data(), reals64.size() * sizeof(double));
                cl_util::launch(queue_, apron64_, cl::NDRange(roundUp(n, 64), count), cl::NDRange(64, 1), params,
                                p64buf, bounds_buf, reals, int(count), s, apron, apron_periods, iter_buf);
            } else {
                cl::Buffer reals = input(reals32.data(), reals32.size() * sizeof(float));
                // one work-item per group: the kernel is vectorised by hand (as fv_fractal_apron)
                cl_util::launch(queue_, apron32_, cl::NDRange(packets, count), cl::NDRange(1, 1), params, bounds_buf,
                                reals, int(count), s, apron, apron_periods, iter_buf);
            }
            queue_.enqueueReadBuffer(iter_buf, CL_FALSE, 0, words * sizeof(cl_uint), iterations.data());
            fillSlots(apron, apron_periods, bounds_buf, slots, batch, out);
        } catch (const cl::Error& err) {
            cl_util::rethrow(err, std::string("making bricks (kernels/lod.cl, ") + (f64 ? "double" : "float") + ")");
        }
        for (cl_uint i : iterations) out.iterations += i;
    }

    LodProduced produceFromAprons(const std::vector<LodBrickJob>& jobs, const std::vector<float>& apron_values) override {
        const auto t0 = Clock::now();
        const std::size_t n = std::size_t(shared::fv_apron_voxels(brick_shift_)), count = jobs.size();
        checkAprons(jobs, apron_values);
        LodProduced out;
        out.cell_minmax.resize(count * 128);
        if (count == 0) return out;
        std::vector<int> bounds, slots;
        std::vector<std::size_t> order;
        for (std::size_t k = 0; k < count; ++k) {
            bounds.insert(bounds.end(), jobs[k].bounds.begin(), jobs[k].bounds.end());
            slots.push_back(jobs[k].slot);
            order.push_back(k);
        }
        try {
            makeKernels();
            const cl::Buffer& apron = scratch(apron_, apron_bytes_, apron_values.size() * sizeof(float));
            queue_.enqueueWriteBuffer(apron, CL_FALSE, 0, apron_values.size() * sizeof(float), apron_values.data());
            const cl::Buffer& apron_periods = scratch(apron_periods_, apron_periods_bytes_, count * n);
            const cl_uchar zero = 0;
            queue_.enqueueFillBuffer(apron_periods, zero, 0, count * n);
            cl::Buffer bounds_buf(context_, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, bounds.size() * sizeof(int),
                                  bounds.data());
            fillSlots(apron, apron_periods, bounds_buf, slots, order, out);
        } catch (const cl::Error& err) {
            cl_util::rethrow(err, "making bricks from host aprons (kernels/lod.cl)");
        }
        out.seconds = since(t0);
        return out;
    }

    // The slots of a batch from its apron blocks (on the device), and their cells' min/max into
    // `out` at the batch's indices.
    void fillSlots(const cl::Buffer& apron, const cl::Buffer& apron_periods, const cl::Buffer& bounds_buf,
                   const std::vector<int>& slots, const std::vector<std::size_t>& batch, LodProduced& out) {
        const int s = brick_shift_, e = shared::fv_slot_edge(s);
        const std::size_t count = slots.size();
        std::vector<float> minmax(count * 128);
        cl::Buffer slots_buf(context_, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, slots.size() * sizeof(int),
                             const_cast<int*>(slots.data()));
        cl::Buffer minmax_buf(context_, CL_MEM_WRITE_ONLY, minmax.size() * sizeof(float));
        cl_util::launch(queue_, fill_, cl::NDRange(std::size_t(e), std::size_t(e) * e, count), cl::NDRange(std::size_t(e), 1, 1),
                        apron, apron_periods,
                        bounds_buf, s, slots_buf, int(count), values_, gradients_, periods_);
        cl_util::launch(queue_, minmax_, cl::NDRange(64, count), cl::NullRange, values_, bounds_buf, s, slots_buf,
                        int(count), s - 2, minmax_buf);
        queue_.enqueueReadBuffer(minmax_buf, CL_TRUE, 0, minmax.size() * sizeof(float), minmax.data());
        for (std::size_t b = 0; b < count; ++b)
            std::copy(minmax.begin() + std::ptrdiff_t(128 * b), minmax.begin() + std::ptrdiff_t(128 * (b + 1)),
                      out.cell_minmax.begin() + std::ptrdiff_t(128 * batch[b]));
    }

    // `buffer`, at least `bytes` long (grown, never shrunk).
    const cl::Buffer& scratch(cl::Buffer& buffer, std::size_t& size, std::size_t bytes) {
        if (bytes > size || !buffer()) {
            buffer = cl::Buffer(context_, CL_MEM_READ_WRITE, std::max<std::size_t>(bytes, 1));
            size = bytes;
        }
        return buffer;
    }

    void makeKernels() {
        if (made_) return;
        cl::Program& prog = program();
        apron32_ = cl::Kernel(prog, "fv_lod_apron_f32");
        if (fp64_) apron64_ = cl::Kernel(prog, "fv_lod_apron_f64");
        fill_ = cl::Kernel(prog, "fv_lod_bricks_from_apron");
        minmax_ = cl::Kernel(prog, "fv_lod_cells_minmax");
        made_ = true;
    }

    void setCellMasks(const std::vector<int>& slots, const std::vector<std::uint32_t>& masks) override {
        try {
            for (std::size_t i = 0; i < slots.size(); ++i)
                queue_.enqueueWriteBuffer(masks_, CL_FALSE, 2 * std::size_t(slots[i]) * 4, 8, masks.data() + 2 * i);
            queue_.finish();
        } catch (const cl::Error& e) {
            cl_util::rethrow(e, "writing the bricks' occupancy masks");
        }
    }

    void readSlot(int slot, std::uint8_t* out) override {
        const std::size_t v = shared::fv_slot_voxels(brick_shift_), o = std::size_t(slot) * v;
        try {
            queue_.enqueueReadBuffer(values_, CL_FALSE, o * 4, v * 4, out);
            queue_.enqueueReadBuffer(gradients_, CL_FALSE, o * 4, v * 4, out + v * 4);
            queue_.enqueueReadBuffer(periods_, CL_TRUE, o, v, out + v * 8);
        } catch (const cl::Error& e) {
            cl_util::rethrow(e, "reading brick slot " + std::to_string(slot));
        }
    }
    void writeSlot(int slot, const std::uint8_t* in) override {
        const std::size_t v = shared::fv_slot_voxels(brick_shift_), o = std::size_t(slot) * v;
        try {
            queue_.enqueueWriteBuffer(values_, CL_FALSE, o * 4, v * 4, in);
            queue_.enqueueWriteBuffer(gradients_, CL_FALSE, o * 4, v * 4, in + v * 4);
            queue_.enqueueWriteBuffer(periods_, CL_TRUE, o, v, in + v * 8);
        } catch (const cl::Error& e) {
            cl_util::rethrow(e, "writing brick slot " + std::to_string(slot));
        }
    }

    void beginFrame(const FvRenderParams& params, const std::vector<FvLutEntry>& lut,
                    const std::vector<float4>& palette, const std::vector<FvLodLevel>& levels,
                    std::size_t table_entries) override {
        try {
            params_ = cl::Buffer(context_, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof(params),
                                 const_cast<FvRenderParams*>(&params));
            std::vector<std::uint32_t> packed = packLut(lut);
            lut_ = cl::Buffer(context_, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, packed.size() * 4, packed.data());
            std::vector<float4> pal = palette;
            if (pal.empty()) pal.push_back(float4{});
            palette_ = cl::Buffer(context_, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, pal.size() * sizeof(float4), pal.data());
            std::vector<FvLodLevel> lv = levels;
            levels_ = cl::Buffer(context_, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, lv.size() * sizeof(FvLodLevel), lv.data());
            const std::size_t entries = std::max<std::size_t>(1, table_entries);
            table_ = cl::Buffer(context_, CL_MEM_READ_WRITE, entries * sizeof(int));
            requested_ = cl::Buffer(context_, CL_MEM_READ_WRITE, entries * sizeof(cl_uint));
            const cl_int minus_one = -1;
            queue_.enqueueFillBuffer(table_, minus_one, 0, entries * sizeof(int));
            const cl_uint zero = 0;
            queue_.enqueueFillBuffer(requested_, zero, 0, entries * sizeof(cl_uint));
            table_entries_ = entries;
            if (!render_made_) {
                render_ = cl::Kernel(program(), "fv_lod_render");
                clear_ = cl::Kernel(program(), "fv_lod_clear_requests");
                scatter_ = cl::Kernel(program(), "fv_lod_set_entries");
                misses_ = cl::Buffer(context_, CL_MEM_READ_WRITE, kLodMissCapacity * sizeof(int));
                miss_count_ = cl::Buffer(context_, CL_MEM_READ_WRITE, sizeof(cl_uint));
                status_ = cl::Buffer(context_, CL_MEM_READ_WRITE, sizeof(cl_uint));
                render_made_ = true;
            }
            queue_.finish();
        } catch (const cl::Error& e) {
            cl_util::rethrow(e, "setting up a multi-resolution frame");
        }
    }

    void updatePageTable(const std::vector<int>& table, std::size_t first, std::size_t count) override {
        if (count == 0) return;
        try {
            queue_.enqueueWriteBuffer(table_, CL_TRUE, first * sizeof(int), count * sizeof(int), table.data() + first);
        } catch (const cl::Error& e) {
            cl_util::rethrow(e, "writing the page table");
        }
    }

    void updatePageEntries(const std::vector<int>& table, const std::vector<int>& entries) override {
        if (entries.empty()) return;
        std::vector<int> pairs;
        pairs.reserve(2 * entries.size());
        for (int e : entries) {
            pairs.push_back(e);
            pairs.push_back(table[std::size_t(e)]);
        }
        try {
            cl::Buffer buf(context_, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, pairs.size() * sizeof(int), pairs.data());
            cl_util::launch(queue_, scatter_, cl::NDRange(entries.size()), cl::NullRange, buf, int(entries.size()),
                            table_);
        } catch (const cl::Error& e) {
            cl_util::rethrow(e, "kernel fv_lod_set_entries");
        }
    }

    LodTilePass renderTile(const FvLodParams& q, const std::vector<std::uint32_t>& list,
                           const std::vector<FvLodResume>& resume) override {
        const auto t0 = Clock::now();
        LodTilePass pass;
        const std::size_t pixels = list.empty() ? std::size_t(q.tile_w) * q.tile_h : list.size();
        checkResume(pixels, resume);
        pass.rgba.resize(pixels);
        pass.counts.resize(3 * pixels);
        pass.touched.resize(std::size_t(slots_));
        pass.resume.resize(pixels);
        try {
            if (pixels > out_pixels_) {
                out_rgba_ = cl::Buffer(context_, CL_MEM_WRITE_ONLY, pixels * sizeof(float4));
                out_counts_ = cl::Buffer(context_, CL_MEM_WRITE_ONLY, 3 * pixels * sizeof(cl_uint));
                resume_ = cl::Buffer(context_, CL_MEM_READ_WRITE, pixels * sizeof(FvLodResume));
                out_pixels_ = pixels;
            }
            if (!resume.empty())
                queue_.enqueueWriteBuffer(resume_, CL_FALSE, 0, pixels * sizeof(FvLodResume), resume.data());
            const int resume_in = resume.empty() ? 0 : 1;
            cl::Buffer qbuf(context_, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof(q), const_cast<FvLodParams*>(&q));
            const cl_uint zero = 0;
            const cl_uchar z8 = 0;
            queue_.enqueueFillBuffer(miss_count_, zero, 0, sizeof(cl_uint));
            queue_.enqueueFillBuffer(status_, zero, 0, sizeof(cl_uint));
            queue_.enqueueFillBuffer(touched_, z8, 0, std::size_t(slots_));
            if (list.empty()) {
                cl_util::launch(queue_, render_, cl::NDRange(roundUp(q.tile_w, 8), roundUp(q.tile_h, 8)),
                                cl::NDRange(8, 8), params_, qbuf, lut_, palette_, levels_, table_, values_, gradients_,
                                periods_, masks_, requested_, misses_, miss_count_, touched_, status_, out_counts_,
                                0, resume_, resume_in, out_rgba_, out_counts_);
            } else {
                cl::Buffer list_buf(context_, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, list.size() * sizeof(cl_uint),
                                    const_cast<std::uint32_t*>(list.data()));
                cl_util::launch(queue_, render_, cl::NDRange(roundUp(int(list.size()), 64)), cl::NDRange(64), params_,
                                qbuf, lut_, palette_, levels_, table_, values_, gradients_, periods_, masks_,
                                requested_, misses_, miss_count_, touched_, status_, list_buf, int(list.size()),
                                resume_, resume_in, out_rgba_, out_counts_);
            }
            cl_uint miss_count = 0;
            queue_.enqueueReadBuffer(out_rgba_, CL_FALSE, 0, pixels * sizeof(float4), pass.rgba.data());
            queue_.enqueueReadBuffer(out_counts_, CL_FALSE, 0, 3 * pixels * sizeof(cl_uint), pass.counts.data());
            queue_.enqueueReadBuffer(touched_, CL_FALSE, 0, std::size_t(slots_), pass.touched.data());
            queue_.enqueueReadBuffer(resume_, CL_FALSE, 0, pixels * sizeof(FvLodResume), pass.resume.data());
            queue_.enqueueReadBuffer(status_, CL_FALSE, 0, sizeof(cl_uint), &pass.status);
            queue_.enqueueReadBuffer(miss_count_, CL_TRUE, 0, sizeof(cl_uint), &miss_count);
            const std::size_t listed = std::min<std::size_t>(miss_count, kLodMissCapacity);
            pass.misses.resize(listed);
            if (listed > 0) queue_.enqueueReadBuffer(misses_, CL_TRUE, 0, listed * sizeof(int), pass.misses.data());
            pass.misses_truncated = miss_count > cl_uint(kLodMissCapacity);
            if (pass.misses_truncated) {
                queue_.enqueueFillBuffer(requested_, zero, 0, table_entries_ * sizeof(cl_uint));
            } else if (listed > 0) {
                cl_util::launch(queue_, clear_, cl::NDRange(listed), cl::NullRange, misses_, int(listed), requested_);
            }
            queue_.finish();
        } catch (const cl::Error& e) {
            cl_util::rethrow(e, "ray casting a multi-resolution tile (kernel fv_lod_render)");
        }
        pass.seconds = since(t0);
        return pass;
    }

private:
    static std::size_t roundUp(int n, int m) { return std::size_t((n + m - 1) / m * m); }
    cl::Program& program() { return programs_->get(kernels::klodSource, "lod.cl"); }

    cl_util::DeviceInfo info_;
    cl::Context context_;
    cl::CommandQueue queue_;
    std::optional<cl_util::ProgramCache> programs_;
    bool fp64_ = false;
    bool made_ = false, render_made_ = false;
    cl::Kernel apron32_, apron64_, fill_, minmax_, render_, clear_, scatter_;
    cl::Buffer apron_, apron_periods_, iterations_;  // production scratch (scratch())
    cl::Buffer resume_;                               // the pass's rays' states, out_pixels_ of them
    std::size_t apron_bytes_ = 0, apron_periods_bytes_ = 0, iterations_bytes_ = 0;
    // the memory under the pool on a CPU device: declared first, so that it outlives the buffers
    std::shared_ptr<cl_util::HostMemory> host_values_, host_gradients_, host_periods_;
    cl::Buffer values_, gradients_, periods_, masks_, touched_;
    cl::Buffer params_, lut_, palette_, levels_, table_, requested_, misses_, miss_count_, status_;
    cl::Buffer out_rgba_, out_counts_;
    std::size_t out_pixels_ = 0, table_entries_ = 1;
};

}  // namespace

std::unique_ptr<LodDevice> makeOpenClLodDevice(const std::string& selector, const std::string& extra) {
    return std::make_unique<OpenClLodDevice>(selector, extra);
}

}  // namespace fracvol
