#pragma once
// Scene -> the plain structs and tables the kernels (and the twin) read.
#include <cstdint>
#include <vector>

#include "host/scene/scene.h"
#include "kernels/shared/types.h"

namespace fracvol {

using shared::FvFractalParams;
using shared::FvLutEntry;
using shared::FvRenderParams;
using shared::float4;

// The 4D slice frame: rows are origin, u, v, w.
struct SliceFrame {
    Vec4 origin, u, v, w;
};
SliceFrame sliceFrame(const SliceSettings& slice);

FvFractalParams makeFractalParams(const FractalSettings& fractal, const LatticeSettings& lattice);

// A scene direction or position in the lattice's own frame (the transpose of its orthonormal
// axes applied), where the ray casters work, so that a volume's orientation costs them nothing.
Vec3 latticeFromScene(const LatticeSettings& lattice, const Vec3& v);

// Camera, lights, shading and sampling for a lattice of `lattice` placement.
FvRenderParams makeRenderParams(const Scene& scene);

// The transfer function baked into `lut_size` entries of (rgb, extinction),
// each component rounded to the nearest binary16 value, so that the packed
// table the kernels read (packLut) holds exactly these numbers.
std::vector<FvLutEntry> bakeTransferFunction(const TransferSettings& transfer);

// The table as the kernels read it (kernels/shared/lut.h): binary16 r, g, b,
// sigma in two 32-bit words per entry. Exact for a baked table; other
// values are rounded to nearest.
std::vector<std::uint32_t> packLut(const std::vector<FvLutEntry>& lut);

// Palette colours for periods 1, 2, ...; empty when colouring by period is off.
std::vector<float4> periodPalette(const TransferSettings& transfer);

}  // namespace fracvol
