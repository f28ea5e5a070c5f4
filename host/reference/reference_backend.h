#pragma once
// The twin: the shared kernel math compiled as C++, looping over voxels and
// pixels on host threads. Same results as the OpenCL backend within rounding;
// it also runs under ASan/UBSan and gdb, which cannot see into PoCL's JIT code.
#include <deque>

#include "host/render/backend.h"
#include "host/render/brick_pool.h"
#include "host/render/macro_grid.h"

namespace fracvol {

class ReferenceBackend : public RenderBackend {
public:
    // threads = 0: one per hardware thread.
    explicit ReferenceBackend(int threads = 0);
    std::string name() const override { return "reference"; }
    std::string deviceName() const override;
    std::string kernelPath() override { return "reference"; }
    void checkLatticeFits(const std::array<int, 3>& dims) const override;
    void configureBricks(int brick_size, int pool_slots = 0) override;
    LatticeStats generateFractal(const FvFractalParams& params, const ProgressFn& progress = {}) override;
    void setLattice(const HostLattice& lattice) override;
    PointResults evaluateFractal(const FvFractalParams& params, const std::vector<float4>& points) override;
    HostLattice readLattice() override { return lattice_; }
    int brickSize() const override { return brick_size_; }
    Memory memory() const override;
    int createPool(const BrickLayout& layout, int slots) override;
    void releasePool(int pool) override;
    ProducedBricks produceFractalBricks(const FvFractalParams& params, int pool,
                                        const std::vector<BrickPlacement>& placements, int cell_shift) override;
    void copyBrick(int from_pool, int from_slot, int to_pool, int to_slot) override;
    void readBrickInto(int pool, int slot, std::uint8_t* out) override;
    void writeBrick(int pool, int slot, std::vector<std::uint8_t> bytes, std::size_t offset = 0) override;
    MacroGrid& latticeMacroGrid(int shift) override;
    void beginFrame(const FvRenderParams& params, const std::vector<FvLutEntry>& lut,
                    const std::vector<float4>& palette, const FrameSkipping& skipping) override;
    void enqueueTile(const Tile& tile, int pool, const std::vector<int>& page_table, bool record_touched) override;
    TileCounts takeTile() override;
    std::uint64_t finishFrame(Image& out, std::vector<std::uint8_t>* touched = nullptr) override;
    // A pool's slots as they are (pool 0: the lattice's), for tests.
    const HostBrickPool& brickPool(int pool) const;

private:
    void computeGradients();
    double buildBricks();
    int threads_;
    HostLattice lattice_;  // flat staging lattice, from which pool_ is built
    int brick_size_ = kDefaultBrickSize, pool_request_ = 0;
    HostBrickPool& pool(int id);
    // pools_[0]: built from lattice_ (every brick resident); the others made by createPool
    std::vector<HostBrickPool> pools_ = std::vector<HostBrickPool>(1);
    MacroGrid grid_;  // min/max of lattice_; shift -1 after a lattice change
    // the frame being rendered
    struct Frame {
        bool active = false;
        FvRenderParams params{};
        std::vector<std::uint32_t> lut_words;
        std::vector<float4> palette;
        FrameSkipping skipping;
        MacroGrid cells;  // shift and cell counts only, for skippingView
        Image image;
        unsigned status = 0;                 // FV_STATUS_* of every tile
        std::vector<std::uint8_t> touched;   // per brick, of every tile
        std::deque<TileCounts> pending;      // rendered at once, taken in order
    } frame_;
};

}  // namespace fracvol
