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

namespace {

// How far the trilinear blend of values within [lo, hi] may stray past them
// by float rounding (a + (b - a) t can pass b by an ulp), widened with
// whatever else is compared against them: the emptiness tests below widen
// [lo, hi] by it, so rounding cannot make a skipped cell matter.
double blendMargin(double lo, double hi, double other = 0.0) {
    return 1e-5 * std::max({std::fabs(lo), std::fabs(hi), std::fabs(other), 1.0});
}

}  // namespace

LutRangeTable::LutRangeTable(const std::vector<shared::FvLutEntry>& lut, const shared::FvRenderParams& p)
    : lut_min_(p.lut_min), lut_scale_(p.lut_scale), size_(static_cast<int>(lut.size())) {
    prefix_.assign(lut.size() + 1, 0);
    for (std::size_t i = 0; i < lut.size(); ++i) prefix_[i + 1] = prefix_[i] + (lut[i].w > 0.0f ? 1 : 0);
}

bool LutRangeTable::empty(float lo, float hi) const {
    if (size_ < 2) return false;
    // Widened, so that float rounding in the trilinear blend and in
    // fv_classify cannot reach an entry we did not look at; being
    // conservative only costs a few skips.
    const double m = blendMargin(lo, hi);
    const double top = size_ - 1;
    const double f_lo = std::clamp((double(lo) - m - lut_min_) * lut_scale_ - 0.01, 0.0, top);
    const double f_hi = std::clamp((double(hi) + m - lut_min_) * lut_scale_ + 0.01, 0.0, top);
    // fv_classify blends entries i and i + 1, i = min(floor(f), size - 2)
    const int i_lo = std::min(static_cast<int>(f_lo), size_ - 2);
    const int i_hi = std::min(static_cast<int>(f_hi), size_ - 2) + 1;
    return prefix_[i_hi + 1] - prefix_[i_lo] == 0;
}

bool anyEmptyCell(const std::vector<std::uint8_t>& occupancy, const MacroGrid& grid) {
    const auto fine_end = occupancy.begin() + std::ptrdiff_t(std::min(grid.size(), occupancy.size()));
    return std::find(occupancy.begin(), fine_end, std::uint8_t(0)) != fine_end;
}

bool isoOutside(float iso, float lo, float hi) {
    const double m = blendMargin(lo, hi, iso);
    return double(iso) < double(lo) - m || double(iso) > double(hi) + m;
}

std::vector<std::uint8_t> macroOccupancy(const MacroGrid& grid, const std::vector<shared::FvLutEntry>& lut,
                                         const shared::FvRenderParams& params) {
    const LutRangeTable table(lut, params);
    const bool iso = params.mode == FV_MODE_ISOSURFACE;
    auto empty = [&](float lo, float hi) {
        return iso ? isoOutside(params.iso_value, lo, hi) : table.empty(lo, hi);
    };
    const auto& f = grid.cells;
    const auto c = coarseCells(grid);
    const std::size_t fine = grid.size();
    std::vector<std::uint8_t> occ(fine + std::size_t(c[0]) * c[1] * c[2], 0);
    // per coarse cell: fine cells that exist and fine cells that are non-empty
    std::vector<std::uint16_t> present(occ.size() - fine, 0), occupied(occ.size() - fine, 0);
    const int s = FV_MACRO_COARSE_SHIFT;
    for (int z = 0; z < f[2]; ++z)
        for (int y = 0; y < f[1]; ++y)
            for (int x = 0; x < f[0]; ++x) {
                const std::size_t i = x + std::size_t(f[0]) * (y + std::size_t(f[1]) * z);
                const std::size_t ci = (x >> s) + std::size_t(c[0]) * ((y >> s) + std::size_t(c[1]) * (z >> s));
                ++present[ci];
                if (empty(grid.minmax[2 * i], grid.minmax[2 * i + 1])) continue;
                occ[i] = 1;
                ++occupied[ci];
            }
    // coarse: 0 all empty, 1 some fine cell non-empty, 2 every fine cell non-empty
    // (then the ray caster needs no fine look-ups inside it: dense data stays cheap)
    for (std::size_t ci = 0; ci < present.size(); ++ci)
        occ[fine + ci] = occupied[ci] == 0 ? 0 : occupied[ci] == present[ci] ? 2 : 1;
    return occ;
}

std::vector<std::uint8_t> frameOccupancy(const MacroGrid& grid, const std::vector<shared::FvLutEntry>& lut,
                                         const shared::FvRenderParams& params) {
    if (!params.skip_empty) return {};
    std::vector<std::uint8_t> occupancy = macroOccupancy(grid, lut, params);
    if (!anyEmptyCell(occupancy, grid)) return {};
    return occupancy;
}

std::array<int, 3> coarseCells(const MacroGrid& grid) {
    // fv_macro_cells(n, shift + 2) == ((fine cells - 1) >> 2) + 1
    const int s = FV_MACRO_COARSE_SHIFT;
    return {((grid.cells[0] - 1) >> s) + 1, ((grid.cells[1] - 1) >> s) + 1, ((grid.cells[2] - 1) >> s) + 1};
}

shared::FvVolumeView skippingView(shared::FvVolumeView v, const MacroGrid& grid, const std::uint8_t* occupancy) {
    const auto c = coarseCells(grid);
    v.occupancy = occupancy;
    v.macro_shift = grid.shift;
    v.cells_x = grid.cells[0];
    v.cells_y = grid.cells[1];
    v.coarse_cells_x = c[0];
    v.coarse_cells_y = c[1];
    v.coarse_offset = static_cast<int>(grid.size());
    return v;
}

}  // namespace fracvol
