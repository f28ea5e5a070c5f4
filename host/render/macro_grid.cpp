#include "host/render/macro_grid.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "host/common/error.h"
#include "kernels/shared/macro_grid.h"

namespace fracvol {

int macroShift(int macro_cell) {
    for (int s = 1; s <= 6; ++s)
        if (macro_cell == 1 << s) return s;
    throw InputError("render.macro_cell " + std::to_string(macro_cell) + ": expected a power of two in [2, 64]");
}

std::array<int, 3> macroCells(const std::array<int, 3>& dims, int shift) {
    return {shared::fv_macro_cells(dims[0], shift), shared::fv_macro_cells(dims[1], shift),
            shared::fv_macro_cells(dims[2], shift)};
}

MacroGrid buildMacroGrid(const std::vector<float>& values, const std::array<int, 3>& dims, int shift) {
    MacroGrid g;
    g.shift = shift;
    g.cells = macroCells(dims, shift);
    g.minmax.resize(2 * g.size());
    for (int cz = 0; cz < g.cells[2]; ++cz)
        for (int cy = 0; cy < g.cells[1]; ++cy)
            for (int cx = 0; cx < g.cells[0]; ++cx) {
                const std::size_t i = cx + std::size_t(g.cells[0]) * (cy + std::size_t(g.cells[1]) * cz);
                shared::fv_macro_minmax(values.data(), dims[0], dims[1], dims[2], shift, cx, cy, cz,
                                        &g.minmax[2 * i], &g.minmax[2 * i + 1]);
            }
    return g;
}

LutRangeTable::LutRangeTable(const std::vector<shared::FvLutEntry>& lut, const shared::FvRenderParams& p)
    : lut_min_(p.lut_min), lut_scale_(p.lut_scale), size_(static_cast<int>(lut.size())) {
    prefix_.assign(lut.size() + 1, 0);
    for (std::size_t i = 0; i < lut.size(); ++i) prefix_[i + 1] = prefix_[i] + (lut[i].w > 0.0f ? 1 : 0);
}

bool LutRangeTable::empty(float lo, float hi) const {
    if (size_ < 2) return false;
    // Widened, so that float rounding in the trilinear blend (a + (b - a) t
    // can pass b by an ulp) and in fv_classify cannot reach an entry we did
    // not look at; being conservative only costs a few skips.
    const double m = 1e-5 * std::max({std::fabs(double(lo)), std::fabs(double(hi)), 1.0});
    const double top = size_ - 1;
    const double f_lo = std::clamp((double(lo) - m - lut_min_) * lut_scale_ - 0.01, 0.0, top);
    const double f_hi = std::clamp((double(hi) + m - lut_min_) * lut_scale_ + 0.01, 0.0, top);
    // fv_classify blends entries i and i + 1, i = min(floor(f), size - 2)
    const int i_lo = std::min(static_cast<int>(f_lo), size_ - 2);
    const int i_hi = std::min(static_cast<int>(f_hi), size_ - 2) + 1;
    return prefix_[i_hi + 1] - prefix_[i_lo] == 0;
}

std::vector<std::uint8_t> macroOccupancy(const MacroGrid& grid, const std::vector<shared::FvLutEntry>& lut,
                                         const shared::FvRenderParams& params) {
    const LutRangeTable table(lut, params);
    std::vector<std::uint8_t> occ(grid.size());
    for (std::size_t i = 0; i < occ.size(); ++i)
        occ[i] = table.empty(grid.minmax[2 * i], grid.minmax[2 * i + 1]) ? 0 : 1;
    return occ;
}

}  // namespace fracvol
