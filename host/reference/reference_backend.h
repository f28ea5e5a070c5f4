#pragma once
// The twin: the shared kernel math compiled as C++, looping over voxels and
// pixels on host threads. Same results as the OpenCL backend within rounding;
// it also runs under ASan/UBSan and gdb, which cannot see into PoCL's JIT code.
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
    FrameStats render(const FvRenderParams& params, const std::vector<FvLutEntry>& lut,
                      const std::vector<float4>& palette, Image& out, const ProgressFn& progress) override;

private:
    void computeGradients();
    double buildBricks();
    int threads_;
    HostLattice lattice_;  // flat staging lattice, from which pool_ is built
    int brick_size_ = kDefaultBrickSize, pool_request_ = 0;
    HostBrickPool pool_;   // what the ray caster samples
    MacroGrid grid_;  // min/max of lattice_; shift -1 after a lattice change
};

}  // namespace fracvol
