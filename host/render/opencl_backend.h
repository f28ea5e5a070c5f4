#pragma once
// The product backend: the kernels in kernels/ on one OpenCL device.
#include <memory>

#include "host/cl/device.h"
#include "host/render/backend.h"

namespace fracvol {

struct HostBrickPool;  // host/render/brick_pool.h

class OpenClBackend : public RenderBackend {
public:
    // `device_selector` as for cl_util::selectDevice; `extra_build_options` are appended to every
    // kernel program's build options (tests pass -DFV_PORTABLE to run the portable path).
    explicit OpenClBackend(const std::string& device_selector, const std::string& extra_build_options = {});
    ~OpenClBackend() override;
    std::string name() const override { return "opencl"; }
    std::string deviceName() const override;
    std::string kernelPath() override;
    double kernelBuildSeconds() const override;
    const cl_util::DeviceInfo& device() const;

    void checkLatticeFits(const std::array<int, 3>& dims) const override;
    void configureBricks(int brick_size, int pool_slots = 0) override;
    LatticeStats generateFractal(const FvFractalParams& params, const ProgressFn& progress = {}) override;
    void setLattice(const HostLattice& lattice) override;
    PointResults evaluateFractal(const FvFractalParams& params, const std::vector<float4>& points) override;
    HostLattice readLattice() override;
    int brickSize() const override;
    Memory memory() const override;
    int createPool(const BrickLayout& layout, int slots) override;
    void releasePool(int pool) override;
    ProducedBricks produceFractalBricks(const FvFractalParams& params, int pool,
                                        const std::vector<BrickPlacement>& placements, int cell_shift) override;
    void copyBrick(int from_pool, int from_slot, int to_pool, int to_slot) override;
    void readBrickInto(int pool, int slot, std::uint8_t* out) override;
    void writeBrick(int pool, int slot, std::vector<std::uint8_t> bytes, std::size_t offset = 0) override;
    MacroGrid& latticeMacroGrid(int shift) override;
    void prepareKernels(const FvRenderParams& params) override;
    void beginFrame(const FvRenderParams& params, const std::vector<FvLutEntry>& lut,
                    const std::vector<float4>& palette, const FrameSkipping& skipping) override;
    void enqueueTile(const Tile& tile, int pool, const std::vector<int>& page_table, bool record_touched) override;
    TileCounts takeTile() override;
    bool tileReady() override;
    std::uint64_t finishFrame(Image& out, std::vector<std::uint8_t>* touched = nullptr) override;

    // Sizes and offsets of the shared structs as the device compiler lays them out.
    std::vector<unsigned> probeLayout();

    // Read-backs of what the volume kernels left on the device, for tests that compare each kernel
    // with its host twin (the gradients fv_voxel_gradients computed come back with readLattice):
    // a pool: 0, the one fv_build_bricks filled, with the host's page table and slot list (all
    // resident), or one createPool made (its page table as for pool 0: read it as slot i, brick i);
    HostBrickPool readBrickPool(int pool = 0);
    // the min/max fv_macro_minmax_cells computes for cells of 1 << shift voxels over the lattice held,
    // 2 per cell (min, max), x fastest (the layout of MacroGrid::minmax).
    std::vector<float> macroMinMax(int shift);

private:
    struct State;
    std::unique_ptr<State> s_;
};


}  // namespace fracvol
