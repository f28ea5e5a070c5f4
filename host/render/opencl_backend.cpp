#include "host/render/opencl_state.h"

namespace fracvol {

using namespace opencl_detail;

OpenClBackend::OpenClBackend(const std::string& device_selector, const std::string& extra_build_options)
    : s_(std::make_unique<State>()) {
    s_->info = cl_util::selectDevice(device_selector);
    cl_util::requireDeviceCanRunKernels(s_->info);
    try {
        s_->context = cl::Context(s_->info.device);
        // profiling: a tile's kernel time without waiting for it (tiles are enqueued back to back)
        s_->queue = cl::CommandQueue(s_->context, s_->info.device, CL_QUEUE_PROFILING_ENABLE);
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "creating a context and queue on " + s_->info.name);
    }
    s_->programs.emplace(s_->context, s_->info.device, extra_build_options);
}

OpenClBackend::~OpenClBackend() {
    // writeBrick's bytes and the pools' host memory must outlive the commands still on the queues
    try {
        if (s_->queue()) s_->queue.finish();
        if (s_->transfer_queue) s_->transfer_queue->finish();
    } catch (const cl::Error&) {
    }
}

void OpenClBackend::checkLatticeFits(const std::array<int, 3>& dims) const {
    checkLatticeFitsMemory(dims, s_->info.global_mem_bytes, s_->info.max_alloc_bytes, "device " + s_->info.name,
                           s_->brick_size);
}

void OpenClBackend::configureBricks(int brick_size, int pool_slots) {
    brickShift(brick_size);  // validates
    if (pool_slots < 0) throw InputError("brick pool slots " + std::to_string(pool_slots) + ": expected >= 0");
    if (s_->dims[0] != 0) {
        // refused before anything changes
        checkLatticeFitsMemory(s_->dims, s_->info.global_mem_bytes, s_->info.max_alloc_bytes,
                               "device " + s_->info.name, brick_size);
        poolSlots(brickLayout(s_->dims, brick_size), pool_slots);
    }
    s_->brick_size = brick_size;
    s_->pool_request = pool_slots;
    if (s_->dims[0] != 0) s_->buildBricks();
}

std::string OpenClBackend::kernelPath() { return cl_util::kernelPathName(s_->kernelPath()); }
double OpenClBackend::kernelBuildSeconds() const { return s_->programs->buildSeconds(); }

std::string OpenClBackend::deviceName() const { return s_->info.platform + " / " + s_->info.name; }
const cl_util::DeviceInfo& OpenClBackend::device() const { return s_->info; }

LatticeStats OpenClBackend::generateFractal(const FvFractalParams& p, const ProgressFn& progress) {
    s_->allocate({p.dims_x, p.dims_y, p.dims_z});
    cl::Program& program = s_->volumeProgram();
    const int packets = (p.dims_x + kFractalVoxelsPerItem - 1) / kFractalVoxelsPerItem;  // work-items along x
    const std::size_t items = std::size_t(packets) * p.dims_y * p.dims_z;
    LatticeStats stats;
    stats.voxels = std::uint64_t(p.dims_x) * p.dims_y * p.dims_z;
    try {
        cl::Kernel k(program, "fv_fractal_lattice");
        cl::Buffer params(s_->context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof p,
                          const_cast<FvFractalParams*>(&p));
        cl::Buffer iterations(s_->context, CL_MEM_WRITE_ONLY, items * sizeof(cl_uint));
        s_->queue.finish();
        const auto t0 = Clock::now();
        // in z slabs, so that a long generation shows progress
        const int slab = std::max(1, p.dims_z / 16);
        for (int z0 = 0; z0 < p.dims_z; z0 += slab) {
            const int nz = std::min(slab, p.dims_z - z0);
            cl_util::launch(s_->queue, k,
                            cl::NDRange(roundUp(packets, kFractalGroup[0]), roundUp(p.dims_y, kFractalGroup[1]), nz),
                            cl::NDRange(kFractalGroup[0], kFractalGroup[1], 1), params, s_->values, s_->periods,
                            iterations, z0);
            if (progress) {
                s_->queue.finish();
                progress(double(z0 + nz) / p.dims_z);
            }
        }
        s_->queue.finish();
        stats.seconds = secondsSince(t0);
        std::vector<cl_uint> its(items);
        s_->queue.enqueueReadBuffer(iterations, CL_TRUE, 0, items * sizeof(cl_uint), its.data());
        for (auto v : its) stats.iterations += v;
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "kernel fv_fractal_lattice");
    }
    stats.gradient_seconds = s_->computeGradients();
    stats.brick_seconds = s_->buildBricks();
    return stats;
}

RenderBackend::PointResults OpenClBackend::evaluateFractal(const FvFractalParams& p,
                                                          const std::vector<float4>& points) {
    PointResults r;
    const int count = static_cast<int>(points.size());
    if (count == 0) return r;
    r.values.resize(count);
    r.periods.resize(count);
    r.iterations.resize(count);
    try {
        cl::Kernel k(s_->volumeProgram(), "fv_fractal_points");
        auto& ctx = s_->context;
        cl::Buffer params(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof p, const_cast<FvFractalParams*>(&p));
        cl::Buffer pts(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, points.size() * sizeof(float4),
                       const_cast<float4*>(points.data()));
        cl::Buffer vals(ctx, CL_MEM_WRITE_ONLY, count * sizeof(float));
        cl::Buffer pers(ctx, CL_MEM_WRITE_ONLY, count * sizeof(int));
        cl::Buffer its(ctx, CL_MEM_WRITE_ONLY, count * sizeof(int));
        cl_util::launch(s_->queue, k, cl::NDRange((count + kFractalLanes - 1) / kFractalLanes), cl::NullRange, params,
                        pts, count, vals, pers, its);
        s_->queue.enqueueReadBuffer(vals, CL_FALSE, 0, count * sizeof(float), r.values.data());
        s_->queue.enqueueReadBuffer(pers, CL_FALSE, 0, count * sizeof(int), r.periods.data());
        s_->queue.enqueueReadBuffer(its, CL_TRUE, 0, count * sizeof(int), r.iterations.data());
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "kernel fv_fractal_points");
    }
    return r;
}

void OpenClBackend::setLattice(const HostLattice& lattice) {
    const std::size_t voxels = std::size_t(lattice.dims[0]) * lattice.dims[1] * lattice.dims[2];
    if (lattice.values.size() != voxels || lattice.periods.size() != voxels)
        throw RuntimeError("setLattice: value/period arrays do not match the lattice dimensions");
    s_->allocate(lattice.dims);
    try {
        s_->queue.enqueueWriteBuffer(s_->values, CL_TRUE, 0, voxels * sizeof(float), lattice.values.data());
        s_->queue.enqueueWriteBuffer(s_->periods, CL_TRUE, 0, voxels, lattice.periods.data());
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "uploading the lattice");
    }
    s_->computeGradients();
    s_->buildBricks();
}

HostLattice OpenClBackend::readLattice() {
    HostLattice l;
    l.dims = s_->dims;
    const std::size_t voxels = std::size_t(l.dims[0]) * l.dims[1] * l.dims[2];
    l.values.resize(voxels);
    l.periods.resize(voxels);
    l.gradients.resize(voxels);
    try {
        s_->queue.enqueueReadBuffer(s_->values, CL_TRUE, 0, voxels * sizeof(float), l.values.data());
        s_->queue.enqueueReadBuffer(s_->periods, CL_TRUE, 0, voxels, l.periods.data());
        s_->queue.enqueueReadBuffer(s_->gradients, CL_TRUE, 0, voxels * sizeof(float4), l.gradients.data());
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "reading the lattice back");
    }
    return l;
}

MacroGrid& OpenClBackend::latticeMacroGrid(int shift) {
    if (s_->dims[0] == 0) throw RuntimeError("render: no lattice has been generated or set");
    s_->buildMacroGrid(shift);
    return s_->grid;
}

int OpenClBackend::brickSize() const { return s_->brick_size; }
RenderBackend::Memory OpenClBackend::memory() const {
    return {s_->info.global_mem_bytes, s_->info.max_alloc_bytes, "device " + s_->info.name};
}

void OpenClBackend::prepareKernels(const FvRenderParams& p) {
    s_->volumeProgram();
    s_->raycastProgram(shared::fv_march_of(&p));
}

std::vector<unsigned> OpenClBackend::probeLayout() {
    std::vector<cl_uint> out(64, 0);
    try {
        cl::Kernel k(s_->programs->get(kernels::klayout_probeSource, "layout_probe.cl"), "fv_layout_probe");
        cl::Buffer buf(s_->context, CL_MEM_WRITE_ONLY, out.size() * sizeof(cl_uint));
        cl_util::launch(s_->queue, k, cl::NDRange(1), cl::NullRange, buf);
        s_->queue.enqueueReadBuffer(buf, CL_TRUE, 0, out.size() * sizeof(cl_uint), out.data());
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "kernel fv_layout_probe");
    }
    return {out.begin(), out.end()};
}

HostBrickPool OpenClBackend::readBrickPool(int pool_id) {
    if (pool_id == 0 && s_->dims[0] == 0) throw RuntimeError("readBrickPool: no lattice has been generated or set");
    const DevicePool& pool = s_->pool(pool_id);
    HostBrickPool p;
    p.layout = pool.layout;
    p.slots = pool.slots;
    residentAll(p.layout, p.slots, p.page_table, p.slot_brick);  // as buildBricks uploaded them (pool 0)
    const std::size_t n = std::size_t(p.slots) * p.layout.slotVoxels();
    p.values.resize(n);
    p.gradients.resize(n);
    p.periods.resize(n);
    p.slot_periodic.resize(std::size_t(p.slots) + FV_BYTE_GATHER_PAD);
    try {
        s_->queue.enqueueReadBuffer(pool.values, CL_FALSE, 0, n * sizeof(float), p.values.data());
        s_->queue.enqueueReadBuffer(pool.gradients, CL_FALSE, 0, n * sizeof(std::uint32_t), p.gradients.data());
        s_->queue.enqueueReadBuffer(pool.periods, CL_FALSE, 0, n, p.periods.data());
        s_->queue.enqueueReadBuffer(pool.slot_periodic, CL_TRUE, 0, p.slot_periodic.size(), p.slot_periodic.data());
    } catch (const cl::Error& e) {
        cl_util::rethrow(e, "reading the brick pool back");
    }
    return p;
}

std::vector<float> OpenClBackend::macroMinMax(int shift) {
    if (s_->dims[0] == 0) throw RuntimeError("macroMinMax: no lattice has been generated or set");
    return s_->minmaxAt(shift);
}

}  // namespace fracvol
