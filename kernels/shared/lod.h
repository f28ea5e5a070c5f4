// The multi-resolution ray caster (docs/lod.md): one ray per pixel, front-to-back compositing,
// each sample taken at the level of the pyramid its distance along the ray calls for, from the
// bricks the page table's per-level windows make resident. A sample whose brick is not resident
// is a miss: the brick is requested (a flag per page-table entry and a list of them) and the ray
// is incomplete; the host produces the missing bricks and renders the pixel again, so the final
// image only ever comes from passes without misses and cannot depend on what was resident.
//
// Levels and the sample grid: level(t) = clamp(floor(log2(t * lod_scale)), 0, levels - 1), so
// one voxel of the chosen level spans about one pixel (render.lod_bias shifts it). Level L holds
// the shell [T_L, T_L+1) of t, T_L = 2^L / lod_scale (T_0 = 0, the last shell unbounded), and
// in it the samples stand for segments of step * 2^L * h0 counted from T_L, clipped to the shell
// and the box. A sample's position is therefore a function of (ray, level, index) alone, and
// skipping empty cells can jump to any later sample without moving one.
#ifndef FV_SHARED_LOD_H
#define FV_SHARED_LOD_H

#include "gradient_pack.h"
#include "lut.h"
#include "raycast.h"
#include "types.h"

FV_NAMESPACE_BEGIN

#define FV_STATUS_LOD_OUTSIDE_WINDOW 4u  // a sample fell outside its level's window: a host bug
// A page-table entry for a brick the host proved empty without making it (host/lod/empty_bricks.h):
// no slot, and no sample in it can have opacity.
#define FV_LOD_EMPTY_BRICK (-2)

// The bricks of a frame: the pool, the windows' page table, and where misses go.
typedef struct {
    FV_GLOBAL const float* values;
    FV_GLOBAL const uint* gradients;
    FV_GLOBAL const uchar* periods;
    FV_GLOBAL const uint* cell_masks;  // per slot, 2 words: occupancy of its 4^3 cells (bit x + 4 (y + 4 z))
    FV_GLOBAL const FvLodLevel* levels;
    FV_GLOBAL const int* page_table;   // window entry -> slot, -1 not resident, FV_LOD_EMPTY_BRICK
    FV_GLOBAL uint* requested;         // window entry -> 1 once some ray missed it this pass
    FV_GLOBAL int* misses;             // window entries, in the order first missed
    FV_GLOBAL uint* miss_count;        // entries in misses (may exceed miss_capacity: then truncated)
    FV_GLOBAL uchar* touched;          // per slot, 1 when sampled this pass; null: not recorded
    FV_GLOBAL uint* status;
} FvLodView;

// Where a level-voxel position lies: its trilinear cell's window entry, slot and offsets.
typedef struct {
    int entry;  // window entry of the cell's brick, -1 outside the window
    int slot;   // -1: not resident
    int base;   // pool index of the cell's low corner (slot valid)
    int cell;   // occupancy cell within the brick (0..63)
    float tx, ty, tz;
    int bx, by, bz;  // the brick, in the window
} FvLodCell;

FV_INLINE int fv_lod_level_at(FV_CONSTANT const FvLodParams* Q, float t) {
    const float x = t * Q->lod_scale;
    if (!(x >= 2.0f)) return 0;  // NaN too
    return min((int)floor(log2(x)), Q->levels - 1);
}

// Start of level L's shell of t; +inf past the last level.
FV_INLINE float fv_lod_shell_start(FV_CONSTANT const FvLodParams* Q, int level) {
    if (level <= 0) return 0.0f;
    if (level >= Q->levels) return FV_INFINITY;
    return ldexp(1.0f, level) / Q->lod_scale;
}

FV_INLINE float fv_lod_axis(float v, int lo, int hi, float* t) {
    const float f = clamp(v, (float)lo, (float)hi);
    const float i = fmin(floor(f), (float)(hi - 1));
    *t = f - i;
    return i;
}

// The cell of frame position p at level `level` (in range).
FV_INLINE FvLodCell fv_lod_locate(const FvLodView* V, FV_CONSTANT const FvLodParams* Q, int level, float4 p) {
    FV_GLOBAL const FvLodLevel* L = V->levels + level;
    FvLodCell c;
    const float4 v = (p - L->origin) * Q->inv_spacing * L->inv_scale;
    const int ix = (int)fv_lod_axis(v.x, L->lo_x, L->hi_x, &c.tx);
    const int iy = (int)fv_lod_axis(v.y, L->lo_y, L->hi_y, &c.ty);
    const int iz = (int)fv_lod_axis(v.z, L->lo_z, L->hi_z, &c.tz);
    const int s = Q->brick_shift, m = (1 << s) - 1;
    c.bx = ix >> s;
    c.by = iy >> s;
    c.bz = iz >> s;
    c.slot = -1;
    c.base = 0;
    const int cs = Q->cell_shift;
    c.cell = ((ix & m) >> cs) + 4 * (((iy & m) >> cs) + 4 * ((iz & m) >> cs));
    if (c.bx < 0 || c.by < 0 || c.bz < 0 || c.bx >= L->win_x || c.by >= L->win_y || c.bz >= L->win_z) {
        c.entry = -1;
        return c;
    }
    c.entry = L->offset + c.bx + L->win_x * (c.by + L->win_y * c.bz);
    c.slot = V->page_table[c.entry];
    if (c.slot >= 0) {
        const int e = fv_slot_edge(s);
        c.base = c.slot * (e * e * e) + (ix & m) + e * ((iy & m) + e * (iz & m));
    }
    return c;
}

FV_INLINE float fv_lod_value(const FvLodView* V, int shift, const FvLodCell* c) {
    return fv_slot_trilinear(V->values + c->base, fv_slot_edge(shift), c->tx, c->ty, c->tz);
}

FV_INLINE float4 fv_lod_gradient(const FvLodView* V, int shift, const FvLodCell* c) {
    return fv_slot_trilinear_gradient(V->gradients + c->base, fv_slot_edge(shift), c->tx, c->ty, c->tz);
}

FV_INLINE int fv_lod_period(const FvLodView* V, int shift, const FvLodCell* c, float* inside) {
    return fv_slot_trilinear_period(V->periods + c->base, fv_slot_edge(shift), c->tx, c->ty, c->tz, inside);
}

// A miss: the entry is requested once per pass (the first ray to miss it lists it).
FV_INLINE void fv_lod_request(const FvLodView* V, FV_CONSTANT const FvLodParams* Q, int entry) {
    if (fv_atomic_xchg_u(V->requested + entry, 1u) != 0u) return;
    const uint k = fv_atomic_inc_u(V->miss_count);
    if (k < (uint)Q->miss_capacity) V->misses[k] = entry;
}

// t at which the ray leaves the box [lo, lo + size] of level voxels (window-relative), shrunk
// by a margin so that every sample before it lies inside the box despite rounding.
FV_INLINE float fv_lod_box_exit(FV_GLOBAL const FvLodLevel* L, FV_CONSTANT const FvLodParams* Q, float4 dir,
                                float4 lo, float size) {
    // frame position p = dir * t; level voxel v = (p - origin) * k, k = inv_spacing * inv_scale
    const float4 k = Q->inv_spacing * L->inv_scale;
    const float d[3] = {dir.x * k.x, dir.y * k.y, dir.z * k.z};
    const float o[3] = {-L->origin.x * k.x, -L->origin.y * k.y, -L->origin.z * k.z};
    const float l[3] = {lo.x, lo.y, lo.z};
    float t_exit = FV_INFINITY;
    for (int a = 0; a < 3; ++a) {
        if (d[a] == 0.0f) continue;
        const float face = d[a] > 0.0f ? l[a] + size - 1e-3f : l[a] + 1e-3f;
        t_exit = fmin(t_exit, (face - o[a]) / d[a]);
    }
    return t_exit;
}

// The last sample index k of shell [shell_lo, ...) whose position lies before the ray leaves the
// box of level voxels at lo with edge `size` (fv_lod_box_exit): the run of samples a skip passes.
FV_INLINE int fv_lod_last_sample_in_box(FV_GLOBAL const FvLodLevel* L, FV_CONSTANT const FvLodParams* Q, float4 dir,
                                        int x, int y, int z, int size, float shell_lo, float delta) {
    const float t_exit = fv_lod_box_exit(L, Q, dir, make_float4((float)x, (float)y, (float)z, 0.0f), (float)size);
    return (int)ceil((t_exit - shell_lo) / delta - 0.5f) - 1;
}

// Frame-space ray of pixel (px, py) with the eye at the origin, clipped to the box.
typedef struct {
    float4 dir;
    float t_in;
    float t_out;
} FvLodRay;

FV_INLINE FvLodRay fv_lod_ray(FV_CONSTANT const FvRenderParams* P, FV_CONSTANT const FvLodParams* Q, int px,
                              int py) {
    const float sx = ((float)px + 0.5f) / (float)P->width * 2.0f - 1.0f;
    const float sy = 1.0f - ((float)py + 0.5f) / (float)P->height * 2.0f;
    FvLodRay r;
    r.dir = normalize(P->forward + P->right * sx + P->up * sy);
    r.dir.w = 0.0f;
    float t0 = 0.0f, t1 = FV_INFINITY;
    const float d[3] = {r.dir.x, r.dir.y, r.dir.z};
    const float lo[3] = {Q->box_min.x, Q->box_min.y, Q->box_min.z};
    const float hi[3] = {Q->box_max.x, Q->box_max.y, Q->box_max.z};
    for (int a = 0; a < 3; ++a) {
        if (d[a] == 0.0f) {
            if (lo[a] > 0.0f || hi[a] < 0.0f) t1 = -1.0f;
            continue;
        }
        const float inv = 1.0f / d[a];
        const float ta = lo[a] * inv, tb = hi[a] * inv;
        t0 = fmax(t0, fmin(ta, tb));
        t1 = fmin(t1, fmax(ta, tb));
    }
    r.t_in = t0;
    r.t_out = t1;
    return r;
}

typedef struct {
    float4 rgba;      // premultiplied
    uint samples;     // samples classified
    uint skipped;     // samples passed over in empty cells
    uint misses;      // bricks this ray found missing (0: the pixel is final)
    uint pad;
} FvLodPixel;

// One ray, front to back, from the eye (state->level -1) or from where an earlier pass left it
// (*state). Returns misses == 0 when every sample it took was resident; otherwise *state is the
// ray's state at its first miss.
FV_INLINE FvLodPixel fv_lod_march(FV_CONSTANT const FvRenderParams* P, FV_CONSTANT const FvLodParams* Q,
                                  FV_GLOBAL const uint* lut, FV_GLOBAL const float4* palette, const FvLodView* V,
                                  int px, int py, FvLodResume* state) {
    const int resume_level = state->level;
    FvLodPixel out;
    out.rgba = make_float4(0.0f, 0.0f, 0.0f, 0.0f);
    out.samples = resume_level >= 0 ? state->samples : 0u;
    out.skipped = resume_level >= 0 ? state->skipped : 0u;
    out.misses = 0;
    out.pad = 0;
    const FvLodRay r = fv_lod_ray(P, Q, px, py);
    if (!(r.t_in < r.t_out)) return out;
    const int s = Q->brick_shift;
    const int cells_per_brick = 1 << (s - Q->cell_shift);
    float4 acc = resume_level >= 0 ? state->rgba : make_float4(0.0f, 0.0f, 0.0f, 0.0f);
    int last_slot = -1;
    int done = 0;
    const float inv_h0 = 1.0f / Q->h0;
    for (int level = resume_level >= 0 ? resume_level : fv_lod_level_at(Q, r.t_in); level < Q->levels && !done;
         ++level) {
        const float shell_lo = fv_lod_shell_start(Q, level), shell_hi = fv_lod_shell_start(Q, level + 1);
        const float a = fmax(r.t_in, shell_lo), b = fmin(r.t_out, shell_hi);
        if (!(a < b)) {
            if (shell_lo >= r.t_out) break;
            continue;
        }
        FV_GLOBAL const FvLodLevel* L = V->levels + level;
        const float delta = P->step * Q->h0 * L->scale;  // frame units per sample
        // one segment early: rounding must not leave [a, first segment) uncovered
        for (int k = level == resume_level ? state->k : (int)floor((a - shell_lo) / delta) - 1;; ++k) {
            const float s0 = shell_lo + (float)k * delta, s1 = s0 + delta;
            if (s0 >= b) break;
            const float lo = fmax(s0, a), hi = fmin(s1, b);
            if (!(hi > lo)) continue;
            const float t = clamp(s0 + 0.5f * delta, lo, hi);
            const FvLodCell c = fv_lod_locate(V, Q, level, r.dir * t);
            if (c.entry < 0) {
                if (V->status) fv_status_or(V->status, FV_STATUS_LOD_OUTSIDE_WINDOW);
                done = 1;
                out.misses++;
                break;
            }
            if (c.slot == FV_LOD_EMPTY_BRICK) {
                // every sample before the brick's exit is in it and has no opacity
                const int k_exit = fv_lod_last_sample_in_box(L, Q, r.dir, c.bx << s, c.by << s, c.bz << s, 1 << s,
                                                             shell_lo, delta);
                out.skipped++;
                if (k_exit > k) {
                    out.skipped += (uint)(k_exit - k);
                    k = k_exit;
                }
                continue;
            }
            if (c.slot < 0) {
                if (out.misses == 0) {
                    // where the next pass goes on: this sample, with what was gathered before it
                    state->rgba = acc;
                    state->level = level;
                    state->k = k;
                    state->samples = out.samples;
                    state->skipped = out.skipped;
                }
                fv_lod_request(V, Q, c.entry);
                if (++out.misses >= (uint)Q->probe_misses) {
                    done = 1;
                    break;
                }
                // probing on: the missing brick counts as empty, so that the pass requests the
                // bricks behind it too (fewer passes); this pixel is rendered again anyway
                const int k_exit = fv_lod_last_sample_in_box(L, Q, r.dir, c.bx << s, c.by << s, c.bz << s, 1 << s,
                                                             shell_lo, delta);
                if (k_exit > k) k = k_exit;
                continue;
            }
            if (V->touched && c.slot != last_slot) {
                last_slot = c.slot;
                fv_flag_byte(V->touched + c.slot);
            }
            if (Q->skip_empty) {
                const uint word = V->cell_masks[2 * c.slot + (c.cell >> 5)];
                if (((word >> (c.cell & 31)) & 1u) == 0u) {
                    // an empty cell: every sample before its exit is in it and has no opacity
                    const int cx = c.cell % cells_per_brick, cy = (c.cell / cells_per_brick) % cells_per_brick,
                              cz = c.cell / (cells_per_brick * cells_per_brick);
                    const int m = 1 << Q->cell_shift;
                    const int k_exit = fv_lod_last_sample_in_box(L, Q, r.dir, (c.bx << s) + cx * m, (c.by << s) + cy * m,
                                                                 (c.bz << s) + cz * m, m, shell_lo, delta);
                    out.skipped++;
                    if (k_exit > k) {
                        out.skipped += (uint)(k_exit - k);
                        k = k_exit;
                    }
                    continue;
                }
            }
            out.samples++;
            const FvLutEntry e = fv_classify(P, lut, fv_lod_value(V, s, &c));
            if (e.w <= 0.0f) continue;
            float4 rgb = e;
            if (P->palette_size > 0) {
                float inside;
                const int period = fv_lod_period(V, s, &c, &inside);
                if (period > 0) rgb = fv_lerp4(rgb, palette[(period - 1) % P->palette_size], inside);
            }
            rgb.w = 0.0f;
            // the gradient per voxel of the sampled level: render.gradient_reference then means the
            // same on screen at every zoom (one voxel about one pixel), which per level-0 voxel it
            // would not (deep levels would all but lose their shading)
            if (P->shading != FV_SHADING_NONE) rgb = fv_shade(P, rgb, fv_lod_gradient(V, s, &c), -r.dir, -1.0f);
            // opacity per level-0 voxel of path, as the flat renderer's: the optical depth of a
            // stretch of the volume does not depend on the level that samples it
            const float alpha = 1.0f - fv_exp(-e.w * ((hi - lo) * inv_h0));
            const float w = (1.0f - acc.w) * alpha;
            acc.x += w * rgb.x;
            acc.y += w * rgb.y;
            acc.z += w * rgb.z;
            acc.w += w;
            if (acc.w >= P->ert_threshold) {
                done = 1;
                break;
            }
        }
    }
    out.rgba = acc;
    return out;
}

FV_NAMESPACE_END

#endif  // FV_SHARED_LOD_H
