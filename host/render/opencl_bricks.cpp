// Pools of brick slots on the device, bricks produced by id into them, copies between them.
#include "host/render/opencl_state.h"

#include "host/cl/host_backed_buffer.h"

namespace fracvol {

using namespace opencl_detail;

namespace {
// A batch of bricks produced at once: enough work-items to fill the device, little scratch memory
// (an apron block of bricks of 32 is 210 KiB).
constexpr int kProduceBatch = 32;
}  // namespace

int OpenClBackend::createPool(const BrickLayout& layout, int slots) {
    checkSlotIndexing(layout, slots);
    DevicePool pool;
    pool.layout = layout;
    pool.slots = slots;
    const std::size_t n = std::size_t(slots) * layout.slotVoxels();
    const bool in_host_memory = s_->info.type == "CPU";
    // in host memory of ours on a CPU device, in huge pages (host/cl/host_backed_buffer.h)
    const auto buffer = [&](std::size_t bytes, std::shared_ptr<cl_util::HostMemory>& host) {
        return cl_util::hostBackedBuffer(s_->context, bytes, in_host_memory, host);
    };
    try {
        pool.values = buffer(n * sizeof(float), pool.host_values);
        pool.gradients = buffer(n * sizeof(std::uint32_t), pool.host_gradients);
        pool.periods = buffer(n + FV_BYTE_GATHER_PAD, pool.host_periods);
        pool.slot_periodic = buffer(std::size_t(slots) + FV_BYTE_GATHER_PAD, pool.host_flags);
        const cl_uchar zero = 0;
        s_->queue.enqueueFillBuffer(pool.slot_periodic, zero, 0, std::size_t(slots) + FV_BYTE_GATHER_PAD);
        s_->queue.enqueueFillBuffer(pool.periods, zero, n, FV_BYTE_GATHER_PAD);
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "allocating a brick pool (" + std::to_string(slots) + " slots, " +
                                formatGiB(poolBytes(layout, slots)) + ")");
    }
    s_->pools.push_back(std::move(pool));
    return static_cast<int>(s_->pools.size()) - 1;
}

void OpenClBackend::releasePool(int id) {
    if (id == 0) throw RuntimeError("releasePool: pool 0 is the lattice's");
    DevicePool& pool = s_->pool(id);
    // nothing on the queues may still use its buffers (or the host memory under them) once gone
    try {
        s_->queue.finish();
        if (s_->transfer_queue) s_->transfer_queue->finish();
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "releasing a pool");
    }
    s_->writes.clear();
    pool = DevicePool{};
}

ProducedBricks OpenClBackend::produceFractalBricks(const FvFractalParams& p, int pool_id,
                                                   const std::vector<BrickPlacement>& placements, int cell_shift) {
    DevicePool& target = s_->pool(pool_id);
    const BrickLayout& layout = target.layout;
    checkProduction(layout, target.slots, placements, cell_shift);
    ProducedBricks out;
    const int per = shared::fv_brick_cells_along(layout.shift, cell_shift);
    const std::size_t cells = std::size_t(per) * per * per;
    out.cell_minmax.resize(2 * cells * placements.size());
    if (placements.empty()) return out;
    const int apron = shared::fv_apron_voxels(layout.shift);
    const int packets = (apron + kFractalLanes - 1) / kFractalLanes;
    const int e = shared::fv_slot_edge(layout.shift);
    auto& q = s_->queue;
    try {
        auto& pr = s_->producerFor(kProduceBatch, apron, packets, cells);
        cl::Buffer params(s_->context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof p, const_cast<FvFractalParams*>(&p));
        std::vector<cl_uint> its(std::size_t(kProduceBatch) * packets);
        q.finish();
        const auto t0 = Clock::now();
        for (std::size_t first = 0; first < placements.size(); first += kProduceBatch) {
            const int count = static_cast<int>(std::min<std::size_t>(kProduceBatch, placements.size() - first));
            std::vector<cl_int> b(count), sl(count);
            for (int k = 0; k < count; ++k) {
                const BrickPlacement& pl = placements[first + k];
                b[k] = pl.brick;
                sl[k] = pl.slot;
            }
            q.enqueueWriteBuffer(pr.bricks, CL_FALSE, 0, count * sizeof(cl_int), b.data());
            q.enqueueWriteBuffer(pr.slots, CL_FALSE, 0, count * sizeof(cl_int), sl.data());
            cl_util::launch(q, pr.apron, cl::NDRange(packets, count), cl::NDRange(1, 1), params, pr.bricks, count,
                            layout.shift, pr.apron_values, pr.apron_periods, pr.iterations);
            cl_util::launch(q, pr.clear, cl::NDRange(count), cl::NullRange, pr.slots, count, target.slot_periodic);
            cl_util::launch(q, pr.fill, cl::NDRange(std::size_t(e) * e, count), cl::NullRange, pr.apron_values,
                            pr.apron_periods, layout.dims[0], layout.dims[1], layout.dims[2], layout.shift, pr.bricks,
                            pr.slots, count, target.values, target.gradients, target.periods, target.slot_periodic);
            cl_util::launch(q, pr.minmax, cl::NDRange(cells, count), cl::NullRange, target.values, layout.dims[0],
                            layout.dims[1], layout.dims[2], layout.shift, pr.bricks, pr.slots, count, cell_shift,
                            pr.cell_minmax);
            q.enqueueReadBuffer(pr.cell_minmax, CL_FALSE, 0, 2 * cells * count * sizeof(float),
                                out.cell_minmax.data() + 2 * cells * first);
            q.enqueueReadBuffer(pr.iterations, CL_TRUE, 0, std::size_t(count) * packets * sizeof(cl_uint), its.data());
            for (int k = 0; k < count; ++k) {
                std::uint64_t brick = 0;
                for (int i = 0; i < packets; ++i) brick += its[std::size_t(k) * packets + i];
                out.brick_iterations.push_back(brick);
                out.iterations += brick;
            }
        }
        out.seconds = secondsSince(t0);
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "producing fractal bricks");
    }
    return out;
}

void OpenClBackend::copyBrick(int from_pool, int from_slot, int to_pool, int to_slot) {
    DevicePool& a = s_->pool(from_pool);
    DevicePool& b = s_->pool(to_pool);
    if (a.layout.shift != b.layout.shift || a.layout.dims != b.layout.dims)
        throw RuntimeError("copyBrick: the pools hold bricks of different layouts");
    if (from_slot < 0 || from_slot >= a.slots || to_slot < 0 || to_slot >= b.slots)
        throw RuntimeError("copyBrick: slot outside its pool");
    const std::size_t v = a.layout.slotVoxels();
    try {
        auto& q = s_->queue;
        q.enqueueCopyBuffer(a.values, b.values, from_slot * v * sizeof(float), to_slot * v * sizeof(float),
                            v * sizeof(float));
        q.enqueueCopyBuffer(a.gradients, b.gradients, from_slot * v * sizeof(std::uint32_t),
                            to_slot * v * sizeof(std::uint32_t), v * sizeof(std::uint32_t));
        q.enqueueCopyBuffer(a.periods, b.periods, from_slot * v, to_slot * v, v);
        q.enqueueCopyBuffer(a.slot_periodic, b.slot_periodic, from_slot, to_slot, 1);
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "copying a brick between pools");
    }
}

void OpenClBackend::readBrickInto(int pool, int slot, std::uint8_t* out) {
    DevicePool& p = s_->pool(pool);
    if (slot < 0 || slot >= p.slots) throw RuntimeError("readBrick: slot outside its pool");
    const std::size_t v = p.layout.slotVoxels(), s0 = std::size_t(slot);
    try {
        std::vector<cl::Event> after;  // a write to this slot still on its way
        for (const auto& w : s_->writes)
            if (w.pool == pool && w.slot == slot) after.push_back(w.done);
        if (p.host_values) {
            // straight from the host memory the buffers use: tiles being rendered only read it
            if (!after.empty()) cl::Event::waitForEvents(after);
            std::memcpy(out, static_cast<const float*>(p.host_values->p) + s0 * v, v * sizeof(float));
            std::memcpy(out + v * 4, static_cast<const std::uint32_t*>(p.host_gradients->p) + s0 * v,
                        v * sizeof(std::uint32_t));
            std::memcpy(out + v * 8, static_cast<const std::uint8_t*>(p.host_periods->p) + s0 * v, v);
            out[v * 9] = static_cast<const std::uint8_t*>(p.host_flags->p)[s0];
            return;
        }
        if (!s_->transfer_queue) s_->transfer_queue.emplace(s_->context, s_->info.device);
        auto& q = *s_->transfer_queue;
        const std::vector<cl::Event>* wait = after.empty() ? nullptr : &after;
        q.enqueueReadBuffer(p.values, CL_FALSE, s0 * v * sizeof(float), v * sizeof(float), out, wait);
        q.enqueueReadBuffer(p.gradients, CL_FALSE, s0 * v * sizeof(std::uint32_t), v * sizeof(std::uint32_t),
                            out + v * 4, wait);
        q.enqueueReadBuffer(p.periods, CL_FALSE, s0 * v, v, out + v * 8, wait);
        q.enqueueReadBuffer(p.slot_periodic, CL_FALSE, s0, 1, out + v * 9, wait);
        q.finish();
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "reading a brick from its pool");
    }
}

void OpenClBackend::writeBrick(int pool, int slot, std::vector<std::uint8_t> bytes, std::size_t offset) {
    DevicePool& p = s_->pool(pool);
    if (slot < 0 || slot >= p.slots) throw RuntimeError("writeBrick: slot outside its pool");
    const std::size_t v = p.layout.slotVoxels();
    if (offset > bytes.size() || bytes.size() - offset != v * kPoolBytesPerVoxel + 1)
        throw RuntimeError("writeBrick: " + std::to_string(bytes.size() - std::min(offset, bytes.size())) +
                           " bytes for a brick of " +
                           std::to_string(v * kPoolBytesPerVoxel + 1));
    try {
        // the writes that are done give their bytes back
        while (!s_->writes.empty() &&
               s_->writes.front().done.getInfo<CL_EVENT_COMMAND_EXECUTION_STATUS>() == CL_COMPLETE)
            s_->writes.pop_front();
        auto& q = s_->queue;
        s_->writes.push_back({pool, slot, std::move(bytes), {}});
        State::PendingWrite& w = s_->writes.back();
        const std::uint8_t* b = w.bytes.data() + offset;
        q.enqueueWriteBuffer(p.values, CL_FALSE, slot * v * sizeof(float), v * sizeof(float), b);
        q.enqueueWriteBuffer(p.gradients, CL_FALSE, slot * v * sizeof(std::uint32_t), v * sizeof(std::uint32_t),
                             b + v * sizeof(float));
        q.enqueueWriteBuffer(p.periods, CL_FALSE, slot * v, v, b + v * 8);
        // in order on the queue: when the last is done, all are
        q.enqueueWriteBuffer(p.slot_periodic, CL_FALSE, slot, 1, b + v * 9, nullptr, &w.done);
        q.flush();
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "writing a brick into its pool");
    }
}

}  // namespace fracvol
