#include "host/render/macro_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "host/common/error.h"
#include "host/render/brick_pool.h"
#include "kernels/shared/brick_source.h"
#include "kernels/shared/macro_grid.h"
#include "kernels/shared/raycast_lanes.h"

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

namespace {

std::vector<float> minmaxAt(const std::vector<float>& values, const std::array<int, 3>& dims, int shift) {
    const auto n = macroCells(dims, shift);
    std::vector<float> minmax(2 * std::size_t(n[0]) * n[1] * n[2]);
    for (int cz = 0; cz < n[2]; ++cz)
        for (int cy = 0; cy < n[1]; ++cy)
            for (int cx = 0; cx < n[0]; ++cx) {
                const std::size_t i = cx + std::size_t(n[0]) * (cy + std::size_t(n[1]) * cz);
                shared::fv_macro_minmax(values.data(), dims[0], dims[1], dims[2], shift, cx, cy, cz, &minmax[2 * i],
                                        &minmax[2 * i + 1]);
            }
    return minmax;
}

}  // namespace

MacroGrid assembleMacroGrid(const std::array<int, 3>& dims, int shift,
                            const std::function<std::vector<float>(int shift)>& minmax_at) {
    MacroGrid g;
    g.shift = shift;
    g.cells = macroCells(dims, shift);
    g.minmax = minmax_at(shift);
    if (shared::fv_sub_bits(shift) > 0) {
        g.sub_cells = macroCells(dims, shared::fv_sub_shift(shift));
        g.sub_minmax = minmax_at(shared::fv_sub_shift(shift));
    }
    return g;
}

MacroGrid buildMacroGrid(const std::vector<float>& values, const std::array<int, 3>& dims, int shift) {
    return assembleMacroGrid(dims, shift, [&](int s) { return minmaxAt(values, dims, s); });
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
    // NaN (an infinite value in the lattice) is never empty, and never an index
    if (!(f_lo == f_lo) || !(f_hi == f_hi)) return false;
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

namespace {

// The emptiness test of a cell's [min, max] for a frame: no opacity under the
// transfer function, or in isosurface mode no iso value.
class CellEmptiness {
public:
    CellEmptiness(const std::vector<shared::FvLutEntry>& lut, const shared::FvRenderParams& params)
        : table_(lut, params), iso_(params.mode == FV_MODE_ISOSURFACE), iso_value_(params.iso_value) {}
    bool operator()(float lo, float hi) const {
        return iso_ ? isoOutside(iso_value_, lo, hi) : table_.empty(lo, hi);
    }

private:
    LutRangeTable table_;
    bool iso_;
    float iso_value_;
};

}  // namespace

std::function<bool(float lo, float hi)> cellEmptinessTest(const std::vector<shared::FvLutEntry>& lut,
                                                         const shared::FvRenderParams& params) {
    return [empty = CellEmptiness(lut, params)](float lo, float hi) { return empty(lo, hi); };
}

std::vector<std::uint32_t> subCellMasks(const MacroGrid& grid, const std::vector<shared::FvLutEntry>& lut,
                                        const shared::FvRenderParams& params) {
    const int bits = shared::fv_sub_bits(grid.shift);
    // only the packets test sub-cells
    if (bits == 0 || grid.sub_minmax.empty() || !shared::fv_uses_packets(&params)) return {};
    const CellEmptiness empty(lut, params);
    // a sub-cell's values lie within its fine cell's: an empty fine cell's
    // mask is 0 without testing its sub-cells (most of them on sparse data)
    std::vector<std::uint8_t> fine_empty(grid.size());
    for (std::size_t i = 0; i < grid.size(); ++i) fine_empty[i] = empty(grid.minmax[2 * i], grid.minmax[2 * i + 1]);
    const int per_axis_mask = (1 << bits) - 1;
    const auto& n = grid.sub_cells;
    std::vector<std::uint32_t> masks(FV_SUB_MASK_WORDS * grid.size(), 0);
    for (int z = 0; z < n[2]; ++z)
        for (int y = 0; y < n[1]; ++y)
            for (int x = 0; x < n[0]; ++x) {
                const std::size_t fine =
                    (x >> bits) + std::size_t(grid.cells[0]) * ((y >> bits) + std::size_t(grid.cells[1]) * (z >> bits));
                if (fine_empty[fine]) continue;
                const std::size_t i = x + std::size_t(n[0]) * (y + std::size_t(n[1]) * z);
                if (empty(grid.sub_minmax[2 * i], grid.sub_minmax[2 * i + 1])) continue;
                const int bit =
                    (x & per_axis_mask) | ((y & per_axis_mask) << bits) | ((z & per_axis_mask) << (2 * bits));
                masks[FV_SUB_MASK_WORDS * fine + bit / 32] |= std::uint32_t(1) << (bit % 32);
            }
    return masks;
}

std::vector<std::uint8_t> skipDistances(const std::vector<std::uint8_t>& fine_occupancy, const std::array<int, 3>& n) {
    const std::size_t size = std::size_t(n[0]) * n[1] * n[2];
    auto index = [&](int x, int y, int z) { return x + std::size_t(n[0]) * (y + std::size_t(n[1]) * z); };
    std::vector<std::uint8_t> out(size);
    std::vector<std::uint8_t> d(size);
    // Per class, the chessboard distance of its cells to the other class's:
    // two raster passes over the 26 neighbours with unit steps (forward: the
    // 13 neighbours before a cell, backward: the 13 after), exact for this
    // metric and O(26) per cell whatever the distances.
    for (const bool non_empty : {false, true}) {
        for (std::size_t i = 0; i < size; ++i)
            d[i] = (fine_occupancy[i] != 0) == non_empty ? FV_DISTANCE_MAX : 0;
        for (const int dir : {1, -1}) {
            const int z0 = dir > 0 ? 0 : n[2] - 1, y0 = dir > 0 ? 0 : n[1] - 1, x0 = dir > 0 ? 0 : n[0] - 1;
            for (int z = z0; z >= 0 && z < n[2]; z += dir)
                for (int y = y0; y >= 0 && y < n[1]; y += dir)
                    for (int x = x0; x >= 0 && x < n[0]; x += dir) {
                        std::uint8_t& here = d[index(x, y, z)];
                        if (here == 0) continue;
                        int best = here;
                        // the 13 neighbours already visited in this pass: the 9 of the previous
                        // plane, the 3 of the previous row, the previous cell of this row
                        for (int dz = 0; dz <= 1; ++dz)
                            for (int dy = -1; dy <= 1; ++dy)
                                for (int dx = -1; dx <= 1; ++dx) {
                                    if (dz == 0 && !(dy == 1 || (dy == 0 && dx == 1))) continue;
                                    const int qx = x - dir * dx, qy = y - dir * dy, qz = z - dir * dz;
                                    if (qx < 0 || qx >= n[0] || qy < 0 || qy >= n[1] || qz < 0 || qz >= n[2]) continue;
                                    best = std::min(best, d[index(qx, qy, qz)] + 1);
                                }
                        here = std::uint8_t(best);
                    }
        }
        for (std::size_t i = 0; i < size; ++i)
            if ((fine_occupancy[i] != 0) == non_empty)
                out[i] = std::uint8_t((non_empty ? FV_DISTANCE_NON_EMPTY : 0) + std::max<int>(1, d[i]));
    }
    return out;
}

namespace {

// macroOccupancy without the distance bytes
std::vector<std::uint8_t> cellOccupancy(const MacroGrid& grid, const std::vector<shared::FvLutEntry>& lut,
                                        const shared::FvRenderParams& params) {
    const CellEmptiness empty(lut, params);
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

void appendDistances(std::vector<std::uint8_t>& occupancy, const MacroGrid& grid) {
    const auto fine_end = occupancy.begin() + std::ptrdiff_t(grid.size());
    const auto distances = skipDistances(std::vector<std::uint8_t>(occupancy.begin(), fine_end), grid.cells);
    occupancy.insert(occupancy.end(), distances.begin(), distances.end());
}

}  // namespace

std::vector<std::uint8_t> macroOccupancy(const MacroGrid& grid, const std::vector<shared::FvLutEntry>& lut,
                                         const shared::FvRenderParams& params) {
    std::vector<std::uint8_t> occupancy = cellOccupancy(grid, lut, params);
    appendDistances(occupancy, grid);
    return occupancy;
}

std::vector<std::uint8_t> frameOccupancy(const MacroGrid& grid, const std::vector<shared::FvLutEntry>& lut,
                                         const shared::FvRenderParams& params) {
    if (!params.skip_empty) return {};
    std::vector<std::uint8_t> occupancy = cellOccupancy(grid, lut, params);
    if (!anyEmptyCell(occupancy, grid)) return {};  // and no distances computed for nothing
    appendDistances(occupancy, grid);
    return occupancy;
}

const FrameSkipping& FrameSkippingCache::get(const MacroGrid& grid, const std::vector<shared::FvLutEntry>& lut,
                                             const shared::FvRenderParams& p) {
    auto same_entry = [](const shared::FvLutEntry& a, const shared::FvLutEntry& b) {
        return a.x == b.x && a.y == b.y && a.z == b.z && a.w == b.w;
    };
    const bool same = valid_ && skip_empty_ == p.skip_empty && mode_ == p.mode && order_ == p.order &&
                      iso_value_ == p.iso_value && lut_min_ == p.lut_min && lut_scale_ == p.lut_scale &&
                      std::equal(lut_.begin(), lut_.end(), lut.begin(), lut.end(), same_entry);
    if (same) return tables_;
    tables_.occupancy = frameOccupancy(grid, lut, p);
    tables_.sub_masks = tables_.occupancy.empty() ? std::vector<std::uint32_t>{} : subCellMasks(grid, lut, p);
    lut_ = lut;
    skip_empty_ = p.skip_empty;
    mode_ = p.mode;
    order_ = p.order;
    iso_value_ = p.iso_value;
    lut_min_ = p.lut_min;
    lut_scale_ = p.lut_scale;
    valid_ = true;
    ++computed_;
    return tables_;
}

std::array<int, 3> coarseCells(const MacroGrid& grid) {
    // fv_macro_cells(n, shift + 2) == ((fine cells - 1) >> 2) + 1
    const int s = FV_MACRO_COARSE_SHIFT;
    return {((grid.cells[0] - 1) >> s) + 1, ((grid.cells[1] - 1) >> s) + 1, ((grid.cells[2] - 1) >> s) + 1};
}

shared::FvVolumeView skippingView(shared::FvVolumeView v, const MacroGrid& grid, const std::uint8_t* occupancy,
                                  const std::uint32_t* sub_masks) {
    const auto c = coarseCells(grid);
    v.occupancy = occupancy;
    v.macro_shift = grid.shift;
    v.cells_x = grid.cells[0];
    v.cells_y = grid.cells[1];
    v.coarse_cells_x = c[0];
    v.coarse_cells_y = c[1];
    v.coarse_offset = static_cast<int>(grid.size());
    v.distance_offset = v.coarse_offset + c[0] * c[1] * c[2];
    v.sub_masks = sub_masks;
    return v;
}

BrickCellMinMax::BrickCellMinMax(const BrickLayout& layout, int cell_shift, const std::vector<int>& keep)
    : dims_(layout.dims), brick_shift_(layout.shift), bricks_(layout.bricks), cell_shift_(cell_shift) {
    const int top = std::max(cell_shift, brick_shift_);
    for (int shift = cell_shift; shift <= top; ++shift) {
        const bool kept = keep.empty() || std::any_of(keep.begin(), keep.end(), [&](int k) {
            return k == shift || (k > top && shift == top);
        });
        if (!kept) {
            levels_.emplace_back();  // computed per brick on the way up, not kept
            continue;
        }
        const auto cells = macroCells(dims_, shift);
        std::vector<float> level(2 * std::size_t(cells[0]) * cells[1] * cells[2]);
        for (std::size_t i = 0; i < level.size(); i += 2) {
            level[i] = std::numeric_limits<float>::infinity();  // a brick not yet added bounds nothing
            level[i + 1] = -std::numeric_limits<float>::infinity();
        }
        levels_.push_back(std::move(level));
    }
}

void BrickCellMinMax::add(int brick, const float* cell_minmax) {
    const int bx = brick % bricks_[0], by = (brick / bricks_[0]) % bricks_[1], bz = brick / (bricks_[0] * bricks_[1]);
    // the brick's own cells, level by level: the finest as given, then each the union of its 2^3
    // children (a child past the lattice holds +inf / -inf and changes nothing)
    std::vector<float> mine;
    int per = shared::fv_brick_cells_along(brick_shift_, cell_shift_);
    mine.assign(cell_minmax, cell_minmax + 2 * std::size_t(per) * per * per);
    for (std::size_t l = 0; l < levels_.size(); ++l) {
        const int shift = cell_shift_ + static_cast<int>(l);
        const auto cells = macroCells(dims_, shift);
        for (int cz = 0; cz < per && !levels_[l].empty(); ++cz)
            for (int cy = 0; cy < per; ++cy)
                for (int cx = 0; cx < per; ++cx) {
                    const int gx = bx * per + cx, gy = by * per + cy, gz = bz * per + cz;
                    if (gx >= cells[0] || gy >= cells[1] || gz >= cells[2]) continue;
                    const std::size_t from = 2 * (cx + std::size_t(per) * (cy + std::size_t(per) * cz));
                    const std::size_t to = 2 * (gx + std::size_t(cells[0]) * (gy + std::size_t(cells[1]) * gz));
                    levels_[l][to] = mine[from];
                    levels_[l][to + 1] = mine[from + 1];
                }
        if (per == 1) break;
        const int half = per / 2;
        std::vector<float> up(2 * std::size_t(half) * half * half);
        for (int z = 0; z < half; ++z)
            for (int y = 0; y < half; ++y)
                for (int x = 0; x < half; ++x) {
                    float lo = std::numeric_limits<float>::infinity(), hi = -std::numeric_limits<float>::infinity();
                    for (int d = 0; d < 8; ++d) {
                        const int fx = 2 * x + (d & 1), fy = 2 * y + ((d >> 1) & 1), fz = 2 * z + (d >> 2);
                        const std::size_t i = 2 * (fx + std::size_t(per) * (fy + std::size_t(per) * fz));
                        lo = std::min(lo, mine[i]);
                        hi = std::max(hi, mine[i + 1]);
                    }
                    const std::size_t o = 2 * (x + std::size_t(half) * (y + std::size_t(half) * z));
                    up[o] = lo;
                    up[o + 1] = hi;
                }
        mine = std::move(up);
        per = half;
    }
}

std::vector<float> BrickCellMinMax::at(int shift) const {
    if (shift < cell_shift_) throw RuntimeError("BrickCellMinMax::at: a level finer than the one gathered");
    const int top = cell_shift_ + static_cast<int>(levels_.size()) - 1;
    if ((shift <= top && levels_[shift - cell_shift_].empty()) || (shift > top && levels_.back().empty()))
        throw RuntimeError("BrickCellMinMax::at: level " + std::to_string(shift) + " was not kept");
    if (shift <= top) return levels_[shift - cell_shift_];
    std::vector<float> level = levels_.back();
    for (int s = top; s < shift; ++s) level = coarsenMinMax(level, dims_, s);
    return level;
}

std::vector<float> BrickCellMinMax::take(int shift) {
    const int top = cell_shift_ + static_cast<int>(levels_.size()) - 1;
    if (shift >= cell_shift_ && shift <= top) return std::move(levels_[shift - cell_shift_]);
    return at(shift);
}

std::vector<float> coarsenMinMax(const std::vector<float>& minmax, const std::array<int, 3>& dims, int shift) {
    const auto fine = macroCells(dims, shift);
    const auto coarse = macroCells(dims, shift + 1);
    std::vector<float> out(2 * std::size_t(coarse[0]) * coarse[1] * coarse[2]);
    for (int z = 0; z < coarse[2]; ++z)
        for (int y = 0; y < coarse[1]; ++y)
            for (int x = 0; x < coarse[0]; ++x) {
                float lo = std::numeric_limits<float>::infinity(), hi = -std::numeric_limits<float>::infinity();
                for (int dz = 0; dz < 2; ++dz)
                    for (int dy = 0; dy < 2; ++dy)
                        for (int dx = 0; dx < 2; ++dx) {
                            const int fx = 2 * x + dx, fy = 2 * y + dy, fz = 2 * z + dz;
                            if (fx >= fine[0] || fy >= fine[1] || fz >= fine[2]) continue;
                            const std::size_t i = 2 * (fx + std::size_t(fine[0]) * (fy + std::size_t(fine[1]) * fz));
                            lo = std::min(lo, minmax[i]);  // infinities of NaN cells carry over
                            hi = std::max(hi, minmax[i + 1]);
                        }
                const std::size_t o = 2 * (x + std::size_t(coarse[0]) * (y + std::size_t(coarse[1]) * z));
                out[o] = lo;
                out[o + 1] = hi;
            }
    return out;
}

}  // namespace fracvol
