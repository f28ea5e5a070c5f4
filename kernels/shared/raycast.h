// One ray per pixel: camera ray, box clipping, sampling on a grid anchored to
// the ray origin, classification, shading and compositing.
//
// The sample grid: sample k sits at t_k = (k + jitter) * step from the ray
// origin (voxel units along the ray) and stands for the segment
// [t_k - step/2, t_k + step/2] clipped to the box. The grid does not depend on
// where the ray enters, so skipping empty space later cannot move a sample,
// and the clipped segment lengths sum to the exact chord length, so a
// constant-density slab composites to exactly 1 - exp(-sigma L).
#ifndef FV_SHARED_RAYCAST_H
#define FV_SHARED_RAYCAST_H

#include "types.h"
#include "lut.h"
#include "macro_grid.h"
#include "volume.h"

FV_NAMESPACE_BEGIN

typedef struct {
    float4 origin;      // voxel space
    float4 dir;         // voxel space, unit length
    float4 world_dir;   // world space, unit length
    float4 inv_dir;     // 1 / dir per axis, 0 where dir is 0 (for cell exits)
    float world_per_t;  // world distance per voxel-space unit of t
    float t_in;         // entry into the box, voxel-space t; t_in > t_out: missed
    float t_out;
    float jitter;       // in [0, 1): offset of the sample grid, in steps
    float u_in;         // t_in / step - jitter: entry in units of the sample grid
    float u_out;
} FvRay;

typedef struct {
    float4 rgba;   // premultiplied
    float depth;   // world distance to where opacity first reached 0.5; inf if never
    uint samples;  // samples classified
    uint skipped;  // samples passed over in empty macro cells
    uint cells;    // macro cells looked up
} FvPixel;

// A ray that has composited nothing yet: transparent, no depth, no samples.
FV_INLINE FvPixel fv_empty_pixel(void) {
    FvPixel px;
    px.rgba = make_float4(0.0f, 0.0f, 0.0f, 0.0f);
    px.depth = FV_INFINITY;
    px.samples = 0;
    px.skipped = 0;
    px.cells = 0;
    return px;
}

FV_INLINE float fv_pixel_jitter(int px, int py) {
    uint h = (uint)px * 0x8da6b343u ^ (uint)py * 0xd8163841u;
    h ^= h >> 15;
    h *= 0x2c1b3c6du;
    h ^= h >> 12;
    h *= 0x297a2d39u;
    h ^= h >> 15;
    return (float)(h >> 8) * (1.0f / 16777216.0f);
}

FV_INLINE FvRay fv_camera_ray(FV_CONSTANT const FvRenderParams* P, int px, int py) {
    float sx = ((float)px + 0.5f) / (float)P->width * 2.0f - 1.0f;
    float sy = 1.0f - ((float)py + 0.5f) / (float)P->height * 2.0f;
    float4 origin, dir;
    if (P->projection == FV_PROJECTION_PERSPECTIVE) {
        origin = P->eye;
        dir = normalize(P->forward + P->right * sx + P->up * sy);
    } else {
        origin = P->eye + P->right * sx + P->up * sy;
        dir = P->forward;
    }
    FvRay r;
    r.world_dir = dir;
    r.origin = (origin - P->world_min) * P->voxel_per_world;
    r.origin.w = 0.0f;
    // t counts the smallest voxel spacing along the ray in world space, so samples are evenly
    // spaced in the world whatever the direction on an anisotropic lattice
    float4 dv = dir * P->voxel_per_world;
    dv.w = 0.0f;
    r.dir = dv * P->world_per_step;
    r.world_per_t = P->world_per_step;
    r.inv_dir = make_float4(r.dir.x != 0.0f ? 1.0f / r.dir.x : 0.0f, r.dir.y != 0.0f ? 1.0f / r.dir.y : 0.0f,
                            r.dir.z != 0.0f ? 1.0f / r.dir.z : 0.0f, 0.0f);

    // slab clipping against the lattice [0, n-1]^3 in voxel space
    float4 hi = make_float4((float)(P->dims_x - 1), (float)(P->dims_y - 1), (float)(P->dims_z - 1), 0.0f);
    float t0 = 0.0f, t1 = FV_INFINITY;
    float o[3] = {r.origin.x, r.origin.y, r.origin.z};
    float d[3] = {r.dir.x, r.dir.y, r.dir.z};
    float h[3] = {hi.x, hi.y, hi.z};
    for (int a = 0; a < 3; ++a) {
        if (d[a] == 0.0f) {
            if (o[a] < 0.0f || o[a] > h[a]) t1 = -1.0f;
            continue;
        }
        float inv = 1.0f / d[a];
        float ta = (0.0f - o[a]) * inv, tb = (h[a] - o[a]) * inv;
        t0 = fmax(t0, fmin(ta, tb));
        t1 = fmin(t1, fmax(ta, tb));
    }
    r.t_in = t0;
    r.t_out = t1;
    r.jitter = P->jitter ? fv_pixel_jitter(px, py) : 0.0f;
    r.u_in = r.t_in / P->step - r.jitter;
    r.u_out = r.t_out / P->step - r.jitter;
    return r;
}

// The sample range [k0, k1] of a ray on the anchored grid.
FV_INLINE int fv_first_sample(const FvRay* r) { return (int)floor(r->u_in + 0.5f); }
FV_INLINE int fv_last_sample(const FvRay* r) { return (int)floor(r->u_out + 0.5f); }
// Length (voxel units) of sample k's segment inside the box; t of its position.
FV_INLINE float fv_segment_length(const FvRay* r, float step, int k) {
    float lo = fmax((float)k - 0.5f, r->u_in), hi = fmin((float)k + 0.5f, r->u_out);
    return fmax(hi - lo, 0.0f) * step;
}
FV_INLINE float fv_sample_t(const FvRay* r, float step, int k) {
    return clamp(((float)k + r->jitter) * step, r->t_in, r->t_out);
}
// The same two for the composite loops' hot path: samples strictly between
// the first and the last are whole steps inside the box (k + 1/2 <= u_out and
// k - 1/2 >= u_in follow from k0 < k < k1), so they need no clipping.
FV_INLINE float fv_segment_length_in(const FvRay* r, float step, int k, int k0, int k1) {
    return (k > k0 && k < k1) ? step : fv_segment_length(r, step, k);
}
FV_INLINE float fv_sample_t_in(const FvRay* r, float step, int k, int k0, int k1) {
    return (k > k0 && k < k1) ? ((float)k + r->jitter) * step : fv_sample_t(r, step, k);
}
FV_INLINE float4 fv_ray_at(const FvRay* r, float t) { return r->origin + r->dir * t; }

// Distance (voxels) kept from the cell's faces when predicting the last
// sample inside it; the prediction is then verified exactly, so this only
// needs to exceed float rounding of positions, not be tight.
#define FV_MACRO_MARGIN 1e-3f

// The sample index k_end, furthest from k in direction `dir` (+1: growing t,
// -1: shrinking t) and within [k_lo, k_hi], such that every sample between k
// and k_end (inclusive) lies in cell c of the level of 1 << shift voxels;
// sample k must lie in c.
//
// Why verifying one sample suffices: the sample's t (fv_sample_t_in, which
// the marches use: the grid's, clamped into [t_in, t_out] for the first and
// last sample), the position o + d t and fv_macro_axis are all monotone in k
// (float rounding is monotone), so if samples k and k_end both map to c on
// every axis, every sample between them does too. (Across the first and the
// last sample it needs the inner samples' t inside [t_in, t_out]: they lie
// half a step inside, which float rounding keeps within the 2^20 samples
// from the eye that validateScene allows.) k_lo and k_hi are the ray's first
// and last sample.
FV_INLINE int fv_macro_run(const FvVolumeView* V, const FvRay* r, float step, int k, int k_lo, int k_hi, int dir,
                           FvMacroCell c, int shift, int cells_x, int cells_y) {
    const int m = 1 << shift;
    float o[3] = {r->origin.x, r->origin.y, r->origin.z};
    float inv[3] = {r->inv_dir.x, r->inv_dir.y, r->inv_dir.z};
    int ci[3] = {c.x, c.y, c.z};
    // t where the ray leaves (dir > 0) or enters (dir < 0) the cell shrunk by the margin
    float t_lim = dir > 0 ? FV_INFINITY : -FV_INFINITY;
    for (int a = 0; a < 3; ++a) {
        if (inv[a] == 0.0f) continue;  // parallel to this axis' faces
        const float lo = (float)(ci[a] * m) + FV_MACRO_MARGIN, hi = (float)((ci[a] + 1) * m) - FV_MACRO_MARGIN;
        const float t_lo = (lo - o[a]) * inv[a], t_hi = (hi - o[a]) * inv[a];
        if (dir > 0)
            t_lim = fmin(t_lim, fmax(t_lo, t_hi));
        else
            t_lim = fmax(t_lim, fmin(t_lo, t_hi));
    }
    // clamp in float before converting: t_lim may be infinite
    int k_end;
    if (dir > 0) {
        float u = clamp(t_lim / step - r->jitter, (float)k, (float)k_hi);
        k_end = (int)floor(u);
    } else {
        float u = clamp(t_lim / step - r->jitter, (float)k_lo, (float)k);
        k_end = (int)ceil(u);
    }
    if (k_end == k) return k;
    // the position the march samples at, exactly
    FvMacroCell e =
        fv_macro_cell_at(V, fv_ray_at(r, fv_sample_t_in(r, step, k_end, k_lo, k_hi)), shift, cells_x, cells_y);
    return e.index == c.index ? k_end : k;
}

// Skipping state of one ray: samples from the current one up to known_*
// (in the march direction) lie in a non-empty cell of that level.
typedef struct {
    int known_fine;
    int known_coarse;
} FvSkip;

FV_INLINE FvSkip fv_skip_start(int k_start, int dir) {
    FvSkip s;
    s.known_fine = k_start - dir;
    s.known_coarse = k_start - dir;
    return s;
}

// skip: for sample k at p, the last sample (in direction dir) of a run of
// samples in one empty cell, coarse level first; k - dir when sample k must
// be taken. A hierarchical DDA driven by the sample grid: cells are found
// from sample positions, so no sample can be attributed to the wrong cell.
FV_INLINE int fv_skip_empty(const FvVolumeView* V, const FvRay* r, float step, int k, int k0, int k1, int dir,
                            float4 p, FvSkip* s, uint* cells) {
    const int coarse_shift = V->macro_shift + FV_MACRO_COARSE_SHIFT;
    if (dir > 0 ? k > s->known_coarse : k < s->known_coarse) {
        FvMacroCell c = fv_macro_cell_at(V, p, coarse_shift, V->coarse_cells_x, V->coarse_cells_y);
        (*cells)++;
        int e = fv_macro_run(V, r, step, k, k0, k1, dir, c, coarse_shift, V->coarse_cells_x, V->coarse_cells_y);
        const uchar occupied = V->occupancy[V->coarse_offset + c.index];
        if (!occupied) return e;
        s->known_coarse = e;
        // every fine cell of this coarse cell is non-empty: the whole run is
        if (occupied == 2) s->known_fine = e;
    }
    if (dir > 0 ? k > s->known_fine : k < s->known_fine) {
        FvMacroCell c = fv_macro_cell(V, p);
        (*cells)++;
        int e = fv_macro_run(V, r, step, k, k0, k1, dir, c, V->macro_shift, V->cells_x, V->cells_y);
        if (!V->occupancy[c.index]) return e;
        s->known_fine = e;
    }
    return k - dir;
}

// classify: the transfer-function table, linearly interpolated
FV_INLINE FvLutEntry fv_classify(FV_CONSTANT const FvRenderParams* P, FV_GLOBAL const uint* lut,
                                 float value) {
    float f = clamp((value - P->lut_min) * P->lut_scale, 0.0f, (float)(P->lut_size - 1));
    int i = min((int)f, P->lut_size - 2);
    return fv_lerp4(fv_lut_entry(lut, i), fv_lut_entry(lut, i + 1), f - (float)i);
}

FV_INLINE float4 fv_base_colour(FV_CONSTANT const FvRenderParams* P, FV_GLOBAL const float4* palette,
                                const FvVolumeView* V, const FvCell* c, FvLutEntry e) {
    float4 rgb = e;
    if (P->palette_size > 0) {
        float inside;
        int period = fv_cell_period(V, c, &inside);
        if (period > 0) rgb = fv_lerp4(rgb, palette[(period - 1) % P->palette_size], inside);
    }
    rgb.w = 0.0f;
    return rgb;
}

// shade: Phong or Blinn-Phong, two-sided (the normal is turned towards the
// viewer), blended with the unshaded colour by gradient magnitude so that
// flat regions, whose normals are noise, stay unshaded.
FV_INLINE float4 fv_shade(FV_CONSTANT const FvRenderParams* P, float4 rgb, float4 g_voxel,
                          float4 to_eye, float weight_override) {
    float g_len = fv_length(g_voxel);
    float weight = weight_override >= 0.0f ? weight_override : clamp(g_len / P->gradient_reference, 0.0f, 1.0f);
    if (P->shading == FV_SHADING_NONE || weight <= 0.0f || g_len <= 0.0f) return rgb;
    float4 gw = g_voxel * P->voxel_per_world;
    gw.w = 0.0f;
    float4 n = -fv_normalize(gw);
    if (dot(n, to_eye) < 0.0f) n = -n;
    float4 lit = rgb * P->ambient;
    int count = P->num_lights + (P->headlight ? 1 : 0);
    for (int i = 0; i < count; ++i) {
        float4 l = i < P->num_lights ? P->light_dir[i] : -P->forward;
        float4 lc = i < P->num_lights ? P->light_color[i] : make_float4(1.0f, 1.0f, 1.0f, 0.0f);
        float ndl = fmax(dot(n, l), 0.0f);
        float s;
        if (P->shading == FV_SHADING_BLINN_PHONG) {
            float4 hv = fv_normalize(l + to_eye);
            s = ndl > 0.0f ? fv_powr(fmax(dot(n, hv), 0.0f), P->shininess) : 0.0f;
        } else {
            float4 refl = n * (2.0f * dot(n, l)) - l;
            s = ndl > 0.0f ? fv_powr(fmax(dot(refl, to_eye), 0.0f), P->shininess) : 0.0f;
        }
        lit += (rgb * (P->diffuse * ndl) + make_float4(P->specular * s, P->specular * s, P->specular * s, 0.0f)) * lc;
    }
    // clamped: a sample never emits more than white, so the light an early
    // terminated ray leaves out is bounded by its remaining transparency
    lit = fmin(fmax(lit, make_float4(0.0f, 0.0f, 0.0f, 0.0f)), make_float4(1.0f, 1.0f, 1.0f, 0.0f));
    return fv_lerp4(rgb, lit, weight);
}

// Colour and opacity of one sample; opacity for a segment of `length` voxels.
FV_INLINE float4 fv_sample_rgba(FV_CONSTANT const FvRenderParams* P, FV_GLOBAL const uint* lut,
                                FV_GLOBAL const float4* palette, const FvVolumeView* V, const FvRay* r,
                                float4 p, const FvCell* c, FvLutEntry e, float seg_len) {
    float4 rgb = fv_base_colour(P, palette, V, c, e);
    if (P->shading != FV_SHADING_NONE) rgb = fv_shade(P, rgb, fv_cell_gradient(V, c), -r->world_dir, -1.0f);
    rgb.w = 1.0f - fv_exp(-e.w * seg_len);
    return rgb;
}

// Back-to-front compositing of one ray (front to back runs in packets,
// kernels/shared/raycast_lanes.h).
FV_INLINE FvPixel fv_march_back_to_front(FV_CONSTANT const FvRenderParams* P, FV_GLOBAL const uint* lut,
                                         FV_GLOBAL const float4* palette, const FvVolumeView* V, const FvRay* r) {
    FvPixel px = fv_empty_pixel();
    if (!(r->t_in <= r->t_out)) return px;
    const float step = P->step;
    const int k0 = fv_first_sample(r), k1 = fv_last_sample(r);
    const int skip = P->skip_empty && V->occupancy != 0;
    // the depth pass samples a subset of what the main pass does
    int last_brick = -1;
    // depth needs opacity from the front: one classification-only pass
    float a_front = 0.0f;
    FvSkip sk_front = fv_skip_start(k0, 1);
    uint cells_front = 0;
    for (int k = k0; k <= k1 && px.depth == FV_INFINITY; ++k) {
        float len = fv_segment_length_in(r, step, k, k0, k1);
        if (len <= 0.0f) continue;
        float t = fv_sample_t_in(r, step, k, k0, k1);
        float4 p = fv_ray_at(r, t);
        if (skip) {
            int k_end = fv_skip_empty(V, r, step, k, k0, k1, 1, p, &sk_front, &cells_front);
            if (k_end >= k) {
                k = k_end;
                continue;
            }
        }
        FvLutEntry e = fv_classify(P, lut, fv_sample_value(V, p));
        a_front += (1.0f - a_front) * (1.0f - fv_exp(-e.w * len));
        if (a_front >= 0.5f) px.depth = t * r->world_per_t;
    }
    float4 acc = make_float4(0.0f, 0.0f, 0.0f, 0.0f);
    FvSkip sk = fv_skip_start(k1, -1);
    for (int k = k1; k >= k0; --k) {
        float len = fv_segment_length_in(r, step, k, k0, k1);
        if (len <= 0.0f) continue;
        float t = fv_sample_t_in(r, step, k, k0, k1);
        float4 p = fv_ray_at(r, t);
        if (skip) {
            int k_end = fv_skip_empty(V, r, step, k, k0, k1, -1, p, &sk, &px.cells);
            if (k_end <= k) {
                px.skipped += (uint)(k - k_end + 1);
                k = k_end;
                continue;
            }
        }
        px.samples++;
        FvCell c = fv_locate(V, p);
        fv_touch(V, &c, &last_brick);
        FvLutEntry e = fv_classify(P, lut, fv_cell_value(V, &c));
        if (e.w <= 0.0f) continue;
        float4 s = fv_sample_rgba(P, lut, palette, V, r, p, &c, e, len);
        // composite, back to front ("over")
        float keep = 1.0f - s.w;
        acc.x = s.w * s.x + keep * acc.x;
        acc.y = s.w * s.y + keep * acc.y;
        acc.z = s.w * s.z + keep * acc.z;
        acc.w = s.w + keep * acc.w;
    }
    px.rgba = acc;
    return px;
}

FV_INLINE FvPixel fv_march_mip(FV_CONSTANT const FvRenderParams* P, FV_GLOBAL const uint* lut,
                               const FvVolumeView* V, const FvRay* r) {
    FvPixel px = fv_empty_pixel();
    if (!(r->t_in <= r->t_out)) return px;
    const float step = P->step;
    const int k0 = fv_first_sample(r), k1 = fv_last_sample(r);
    float vmax = -FV_INFINITY, tmax = 0.0f;
    int last_brick = -1;
    for (int k = k0; k <= k1; ++k) {
        if (fv_segment_length(r, step, k) <= 0.0f) continue;
        float t = fv_sample_t(r, step, k);
        FvCell c = fv_locate(V, fv_ray_at(r, t));
        fv_touch(V, &c, &last_brick);
        float v = fv_cell_value(V, &c);
        px.samples++;
        if (v > vmax) {
            vmax = v;
            tmax = t;
        }
    }
    if (px.samples == 0) return px;
    // the maximum, classified; opacity as the transfer function gives it for one voxel
    FvLutEntry e = fv_classify(P, lut, vmax);
    float a = 1.0f - exp(-e.w);
    px.rgba = make_float4(e.x * a, e.y * a, e.z * a, a);
    if (a >= 0.5f) px.depth = tmax * r->world_per_t;
    return px;
}

// isosurface: the first sign change of (value - iso) between two samples,
// refined by bisection on the trilinear field.
typedef struct {
    float t;  // voxel-space t of the hit; < 0 when there is none
    float4 position;
} FvIsoHit;

// With skipping, a run of samples in a cell that cannot hold the iso value
// (the occupancy of isosurface mode, host/render/macro_grid.h) lies on one
// side of it: every value the cell can reconstruct does. That holds for a
// coarse cell too: neighbouring fine cells share their boundary voxels, so
// fine cells that all miss the iso value are all on the same side. A run's
// first and last sample are taken, the ones between are not; the first sign
// change is then between the same two samples as without skipping.
FV_INLINE FvIsoHit fv_find_iso(FV_CONSTANT const FvRenderParams* P, const FvVolumeView* V, const FvRay* r,
                               FvPixel* px) {
    FvIsoHit hit;
    hit.t = -1.0f;
    hit.position = make_float4(0.0f, 0.0f, 0.0f, 0.0f);
    if (!(r->t_in <= r->t_out)) return hit;
    const float step = P->step, iso = P->iso_value;
    const int k0 = fv_first_sample(r), k1 = fv_last_sample(r);
    const int skip = P->skip_empty && V->occupancy != 0;
    FvSkip sk = fv_skip_start(k0, 1);
    int run_end = k0 - 1;  // last sample of the run whose first sample was just taken
    float t_prev = 0.0f, d_prev = 0.0f;
    int have_prev = 0;
    int last_brick = -1;
    for (int k = k0; k <= k1; ++k) {
        if (fv_segment_length(r, step, k) <= 0.0f) continue;
        float t = fv_sample_t_in(r, step, k, k0, k1);  // as fv_macro_run verifies
        float4 p = fv_ray_at(r, t);
        if (skip && k > run_end) {
            const int k_end = fv_skip_empty(V, r, step, k, k0, k1, 1, p, &sk, &px->cells);
            if (k_end > k) run_end = k_end;
        }
        FvCell c = fv_locate(V, p);
        fv_touch(V, &c, &last_brick);
        float d = fv_cell_value(V, &c) - iso;
        px->samples++;
        if (!have_prev) {
            if (d == 0.0f) {
                hit.t = t;
                break;
            }
        } else if ((d_prev < 0.0f) != (d < 0.0f)) {
            float lo = t_prev, hi = t;
            for (int i = 0; i < 12; ++i) {
                float mid = 0.5f * (lo + hi);
                FvCell cm = fv_locate(V, fv_ray_at(r, mid));
                fv_touch(V, &cm, &last_brick);
                float dm = fv_cell_value(V, &cm) - iso;
                if ((dm < 0.0f) == (d_prev < 0.0f)) lo = mid; else hi = mid;
            }
            hit.t = 0.5f * (lo + hi);
            break;
        }
        t_prev = t;
        d_prev = d;
        have_prev = 1;
        // past the first sample of a run: on to its last (counted here, not at
        // the lookup: a hit at the first sample ends the march before them)
        if (k < run_end - 1) {
            px->skipped += (uint)(run_end - 1 - k);
            k = run_end - 1;
        }
    }
    if (hit.t >= 0.0f) hit.position = fv_ray_at(r, hit.t);
    return hit;
}

FV_INLINE FvPixel fv_march_iso(FV_CONSTANT const FvRenderParams* P, FV_GLOBAL const uint* lut,
                               FV_GLOBAL const float4* palette, const FvVolumeView* V, const FvRay* r) {
    FvPixel px = fv_empty_pixel();
    FvIsoHit hit = fv_find_iso(P, V, r, &px);
    if (hit.t < 0.0f) return px;
    FvCell hit_cell = fv_locate(V, hit.position);
    float4 rgb = fv_base_colour(P, palette, V, &hit_cell, fv_classify(P, lut, P->iso_value));
    rgb = fv_shade(P, rgb, fv_sample_gradient(V, hit.position), -r->world_dir, 1.0f);
    px.rgba = make_float4(rgb.x, rgb.y, rgb.z, 1.0f);
    px.depth = hit.t * r->world_per_t;
    return px;
}

// One pixel in MIP, isosurface or back-to-front composite mode; front-to-back
// compositing runs in packets (fv_uses_packets, kernels/shared/raycast_lanes.h).
FV_INLINE FvPixel fv_render_pixel(FV_CONSTANT const FvRenderParams* P, FV_GLOBAL const uint* lut,
                                  FV_GLOBAL const float4* palette, const FvVolumeView* V, int px, int py) {
    FvRay r = fv_camera_ray(P, px, py);
#if !defined(FV_MARCH) || FV_MARCH == FV_MARCH_MIP
    if (P->mode == FV_MODE_MIP) return fv_march_mip(P, lut, V, &r);
#endif
#if !defined(FV_MARCH) || FV_MARCH == FV_MARCH_ISOSURFACE
    if (P->mode == FV_MODE_ISOSURFACE) return fv_march_iso(P, lut, palette, V, &r);
#endif
#if !defined(FV_MARCH) || FV_MARCH == FV_MARCH_BACK_TO_FRONT
    if (P->order == FV_ORDER_BACK_TO_FRONT) return fv_march_back_to_front(P, lut, palette, V, &r);
#endif
    return fv_empty_pixel();  // front to back: fv_march_front_to_back_lanes
}

FV_NAMESPACE_END

#endif  // FV_SHARED_RAYCAST_H
