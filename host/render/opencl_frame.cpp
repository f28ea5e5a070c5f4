// A frame in tiles on the device: its shared buffers, tiles enqueued back to back, their counts.
#include "host/render/opencl_state.h"

namespace fracvol {

using namespace opencl_detail;

void OpenClBackend::beginFrame(const FvRenderParams& p, const std::vector<FvLutEntry>& lut,
                               const std::vector<float4>& palette, const FrameSkipping& skipping) {
    DeviceFrame& f = s_->frame;
    f = DeviceFrame{};
    f.params = p;
    f.params.skip_empty = skipping.occupancy.empty() ? 0 : p.skip_empty;  // frameOccupancy: nothing to skip
    const std::size_t pixels = std::size_t(p.width) * p.height;
    auto& ctx = s_->context;
    try {
        f.kernel = cl::Kernel(s_->raycastProgram(shared::fv_march_of(&p)), "fv_render");
        std::vector<std::uint8_t> occupancy = skipping.occupancy.empty() ? std::vector<std::uint8_t>(1, 1)
                                                                         : skipping.occupancy;
        std::vector<std::uint32_t> sub_masks = skipping.sub_masks;  // read when fv_sub_bits > 0
        occupancy.resize(occupancy.size() + FV_BYTE_GATHER_PAD, 0);
        sub_masks.resize(sub_masks.size() + FV_SUB_MASK_WORDS, 0);  // no empty buffer; pairs gathered
        f.occupancy = cl::Buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, occupancy.size(), occupancy.data());
        f.sub_masks = cl::Buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR,
                                 sub_masks.size() * sizeof(std::uint32_t), sub_masks.data());
        f.params_buf = cl::Buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof f.params, &f.params);
        std::vector<std::uint32_t> lut_words = packLut(lut);
        f.lut = cl::Buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, lut_words.size() * sizeof(std::uint32_t),
                           lut_words.data());
        std::vector<float4> pal = palette.empty() ? std::vector<float4>(1) : palette;  // a valid buffer
        f.palette = cl::Buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, pal.size() * sizeof(float4), pal.data());
        f.rgba = cl::Buffer(ctx, CL_MEM_WRITE_ONLY, pixels * sizeof(float4));
        f.depth = cl::Buffer(ctx, CL_MEM_WRITE_ONLY, pixels * sizeof(float));
        f.counts = cl::Buffer(ctx, CL_MEM_WRITE_ONLY, 3 * pixels * sizeof(cl_uint));
        f.status = cl::Buffer(ctx, CL_MEM_READ_WRITE, sizeof(cl_uint));
        const cl_uint zero = 0;
        s_->queue.enqueueFillBuffer(f.status, zero, 0, sizeof zero);
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "setting up the frame's buffers");
    }
    f.active = true;
}

void OpenClBackend::enqueueTile(const Tile& tile, int pool_id, const std::vector<int>& page_table,
                                bool record_touched) {
    DeviceFrame& f = s_->frame;
    if (!f.active) throw RuntimeError("enqueueTile: no frame has begun");
    DevicePool& src = s_->pool(pool_id);
    const int count = src.layout.count();
    if (static_cast<int>(page_table.size()) != count)
        throw RuntimeError("enqueueTile: a page table of " + std::to_string(page_table.size()) + " entries for " +
                           std::to_string(count) + " bricks");
    auto t = std::make_unique<DeviceFrame::PendingTile>();
    t->tile = tile;
    t->record = record_touched;
    t->counts.resize(3 * std::size_t(tile.width) * tile.height);
    auto& q = s_->queue;
    const cl_uchar zero_byte = 0;
    try {
        if (f.table_bricks != count) {
            if (f.table_bricks >= 0) throw RuntimeError("enqueueTile: pools of different layouts in one frame");
            f.page_table = cl::Buffer(s_->context, CL_MEM_READ_ONLY, std::size_t(count) * sizeof(cl_int));
            f.frame_touched = cl::Buffer(s_->context, CL_MEM_READ_WRITE, std::size_t(count));
            f.tile_touched = cl::Buffer(s_->context, CL_MEM_READ_WRITE, std::size_t(count));
            q.enqueueFillBuffer(f.frame_touched, zero_byte, 0, std::size_t(count));
            f.touched_union.assign(std::size_t(count), 0);
            f.table_bricks = count;
            f.uploaded_table.clear();
        }
        if (f.uploaded_table != page_table) {
            // from the tile's own copy, kept until it is taken, so that the host does not wait for
            // the tiles before it (the queue writes the table after they have read theirs)
            t->page_table = page_table;
            q.enqueueWriteBuffer(f.page_table, CL_FALSE, 0, std::size_t(count) * sizeof(cl_int), t->page_table.data());
            f.uploaded_table = page_table;
        }
        if (record_touched) q.enqueueFillBuffer(f.tile_touched, zero_byte, 0, std::size_t(count));
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "uploading a tile's page table");
    }
    // one work-item per block of pixels (a packet of rays)
    try {
        cl_util::setKernelArgs(f.kernel, f.params_buf, f.lut, f.palette, src.values, src.gradients, src.periods,
                               src.slot_periodic, f.page_table, src.layout.shift,
                               record_touched ? f.tile_touched : f.frame_touched, f.status, f.occupancy, f.sub_masks,
                               f.rgba, f.depth, f.counts, tile.x, tile.y, tile.width, tile.height);
        q.enqueueNDRangeKernel(f.kernel, cl::NullRange,
                               cl::NDRange((tile.width + FV_PACKET_W - 1) / FV_PACKET_W,
                                           (tile.height + FV_PACKET_H - 1) / FV_PACKET_H),
                               cl::NDRange(1, 1), nullptr, &t->kernel);
        const std::size_t pixel_bytes = 3 * sizeof(cl_uint);
        q.enqueueReadBufferRect(f.counts, CL_FALSE, {tile.x * pixel_bytes, std::size_t(tile.y), 0}, {0, 0, 0},
                                {tile.width * pixel_bytes, std::size_t(tile.height), 1},
                                std::size_t(f.params.width) * pixel_bytes, 0, tile.width * pixel_bytes, 0,
                                t->counts.data(), nullptr, &t->read);
        if (record_touched) {
            t->touched.resize(std::size_t(count));
            q.enqueueReadBuffer(f.tile_touched, CL_TRUE, 0, t->touched.size(), t->touched.data());
        }
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "kernel fv_render");
    }
    f.pending.push_back(std::move(t));
}

bool OpenClBackend::tileReady() {
    DeviceFrame& f = s_->frame;
    if (f.pending.empty()) return true;
    try {
        s_->queue.flush();  // submitted, so that it completes without a wait
        return f.pending.front()->read.getInfo<CL_EVENT_COMMAND_EXECUTION_STATUS>() <= CL_COMPLETE;
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "kernel fv_render (its status)");
    }
}

TileCounts OpenClBackend::takeTile() {
    DeviceFrame& f = s_->frame;
    if (f.pending.empty()) throw RuntimeError("takeTile: no tile is pending");
    std::unique_ptr<DeviceFrame::PendingTile> t = std::move(f.pending.front());
    f.pending.pop_front();
    TileCounts out;
    try {
        t->read.wait();
        out.seconds = double(t->kernel.getProfilingInfo<CL_PROFILING_COMMAND_END>() -
                             t->kernel.getProfilingInfo<CL_PROFILING_COMMAND_START>()) * 1e-9;
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "kernel fv_render");
    }
    for (std::size_t i = 0; i < t->counts.size(); i += 3) {
        out.samples += t->counts[i + 0];
        out.skipped += t->counts[i + 1];
        out.cells += t->counts[i + 2];
    }
    if (t->record)
        for (int b = 0; b < static_cast<int>(t->touched.size()); ++b)
            if (t->touched[b]) {
                out.touched.push_back(b);
                f.touched_union[b] = 1;
            }
    return out;
}

std::uint64_t OpenClBackend::finishFrame(Image& out, std::vector<std::uint8_t>* touched_flags) {
    DeviceFrame& f = s_->frame;
    if (!f.active) throw RuntimeError("finishFrame: no frame has begun");
    if (!f.pending.empty()) throw RuntimeError("finishFrame: tiles are pending (takeTile)");
    const std::size_t pixels = std::size_t(f.params.width) * f.params.height;
    std::vector<float4> rgba(pixels);
    std::vector<float> depth(pixels);
    std::vector<std::uint8_t> touched(f.touched_union.size());
    cl_uint status = 0;
    try {
        s_->queue.enqueueReadBuffer(f.rgba, CL_FALSE, 0, pixels * sizeof(float4), rgba.data());
        s_->queue.enqueueReadBuffer(f.depth, CL_FALSE, 0, pixels * sizeof(float), depth.data());
        if (!touched.empty()) s_->queue.enqueueReadBuffer(f.frame_touched, CL_FALSE, 0, touched.size(), touched.data());
        s_->queue.enqueueReadBuffer(f.status, CL_TRUE, 0, sizeof status, &status);
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "reading the frame back");
    }
    if (status & FV_STATUS_BRICK_MISSING)
        throw RuntimeError("render: the ray caster met a brick that is not resident (page table -1)");
    if (status & FV_STATUS_WRONG_MARCH)
        throw RuntimeError("render: the ray caster was built for another march than the frame's (FV_MARCH)");
    std::uint64_t bricks_touched = 0;
    for (std::size_t b = 0; b < touched.size(); ++b) {
        touched[b] = (touched[b] | f.touched_union[b]) ? 1 : 0;
        bricks_touched += touched[b];
    }
    if (touched_flags) *touched_flags = std::move(touched);
    out.width = f.params.width;
    out.height = f.params.height;
    out.rgba.resize(pixels * 4);
    for (std::size_t i = 0; i < pixels; ++i) {
        out.rgba[4 * i + 0] = rgba[i].x;
        out.rgba[4 * i + 1] = rgba[i].y;
        out.rgba[4 * i + 2] = rgba[i].z;
        out.rgba[4 * i + 3] = rgba[i].w;
    }
    out.depth = std::move(depth);
    f = DeviceFrame{};
    return bricks_touched;
}

}  // namespace fracvol
