// Front-to-back compositing in packets: FV_LANES rays at once (a 4x4 pixel
// block per work-item on the device, one ray per call in the twin).
//
// Why: PoCL vectorises across work-items only in loops without
// data-dependent exits, and ray marching has them (entry, exit, early
// termination, skipping), so one ray per work-item ran scalar. Here every
// step is written in lane types (float16 on the device), each lane's
// memory reads are gathers, and masks say which lanes take the sample. The
// math is that of kernels/shared/raycast.h step for step: the same anchored
// sample grid, segment clipping, trilinear reconstruction, classification,
// period colouring, shading and compositing, and sample-exact skipping of
// empty space: runs of empty fine cells found through the distance bytes
// (skipped runs verified like fv_macro_run), and single samples in empty
// sub-cells (kernels/shared/macro_grid.h). The packet's sample index k is shared: each lane takes
// k only within its own [k0, k1], outside its own skipped interval, and while
// it is not yet opaque; when no lane wants k the packet leaps to the next k
// some lane does. Cells are classified a few voxels ahead of k
// (FvSkipLanes), for several lanes at once.
#ifndef FV_SHARED_RAYCAST_LANES_H
#define FV_SHARED_RAYCAST_LANES_H

#include "fast_math.h"
#include "raycast.h"

FV_NAMESPACE_BEGIN

typedef struct {
    fv_lanef ox, oy, oz;  // origin, voxel space
    fv_lanef dx, dy, dz;  // unit direction, voxel space
    fv_lanef ex, ey, ez;  // towards the eye (minus the world-space direction)
    fv_lanef ix, iy, iz;  // 1 / d per axis, 0 where d is 0
    fv_lanef world_per_t;
    fv_lanef t_in, t_out;  // 0 for lanes that miss the box
    fv_lanef jitter;
    fv_lanef u_in, u_out;  // entry and exit in units of the sample grid
    fv_lanei hit;          // mask: a valid pixel whose ray meets the box
    fv_lanei k0, k1;       // sample range; k0 > k1 for lanes that miss
} FvRayLanes;

typedef struct {
    fv_lanef r, g, b, a;  // premultiplied
    fv_lanef depth;
    fv_lanei samples, skipped, cells;
} FvPixelLanes;

FV_INLINE fv_lanef fv_lerp_lanes(fv_lanef a, fv_lanef b, fv_lanef t) { return a + (b - a) * t; }

// fv_pixel_jitter, lane-wise
FV_INLINE fv_lanef fv_pixel_jitter_lanes(fv_lanei px, fv_lanei py) {
    fv_laneu h = FV_AS_LANEU(px) * 0x8da6b343u ^ FV_AS_LANEU(py) * 0xd8163841u;
    h ^= h >> 15;
    h *= 0x2c1b3c6du;
    h ^= h >> 12;
    h *= 0x297a2d39u;
    h ^= h >> 15;
    return FV_CONVERT_LANEF(h >> 8) * (1.0f / 16777216.0f);
}

// Slab clipping of one axis against [0, h] (fv_camera_ray's loop body).
FV_INLINE void fv_clip_axis_lanes(fv_lanef o, fv_lanef d, float h, fv_lanef* t0, fv_lanef* t1, fv_lanei* miss) {
    const fv_lanei parallel = d == 0.0f;
    *miss = *miss | (parallel & ((o < 0.0f) | (o > h)));
    const fv_lanef inv = 1.0f / select(d, FV_LANEF(1.0f), parallel);
    const fv_lanef ta = (0.0f - o) * inv, tb = (h - o) * inv;
    *t0 = select(fmax(*t0, fmin(ta, tb)), *t0, parallel);
    *t1 = select(fmin(*t1, fmax(ta, tb)), *t1, parallel);
}

// fv_camera_ray, lane-wise; lanes outside `valid` miss.
FV_INLINE FvRayLanes fv_camera_ray_lanes(FV_CONSTANT const FvRenderParams* P, fv_lanei px, fv_lanei py,
                                         fv_lanei valid) {
    FvRayLanes r;
    const fv_lanef sx = (FV_CONVERT_LANEF(px) + 0.5f) / (float)P->width * 2.0f - 1.0f;
    const fv_lanef sy = 1.0f - (FV_CONVERT_LANEF(py) + 0.5f) / (float)P->height * 2.0f;
    fv_lanef wx, wy, wz, ox, oy, oz;
    if (P->projection == FV_PROJECTION_PERSPECTIVE) {
        wx = P->forward.x + P->right.x * sx + P->up.x * sy;
        wy = P->forward.y + P->right.y * sx + P->up.y * sy;
        wz = P->forward.z + P->right.z * sx + P->up.z * sy;
        const fv_lanef len = sqrt(wx * wx + wy * wy + wz * wz);
        wx = wx / len;
        wy = wy / len;
        wz = wz / len;
        ox = FV_LANEF(P->eye.x);
        oy = FV_LANEF(P->eye.y);
        oz = FV_LANEF(P->eye.z);
    } else {
        ox = P->eye.x + P->right.x * sx + P->up.x * sy;
        oy = P->eye.y + P->right.y * sx + P->up.y * sy;
        oz = P->eye.z + P->right.z * sx + P->up.z * sy;
        wx = FV_LANEF(P->forward.x);
        wy = FV_LANEF(P->forward.y);
        wz = FV_LANEF(P->forward.z);
    }
    r.ex = -wx;
    r.ey = -wy;
    r.ez = -wz;
    r.ox = (ox - P->world_min.x) * P->voxel_per_world.x;
    r.oy = (oy - P->world_min.y) * P->voxel_per_world.y;
    r.oz = (oz - P->world_min.z) * P->voxel_per_world.z;
    const fv_lanef vx = wx * P->voxel_per_world.x, vy = wy * P->voxel_per_world.y, vz = wz * P->voxel_per_world.z;
    // t counts the smallest voxel spacing in world space (fv_camera_ray)
    r.dx = vx * P->world_per_step;
    r.dy = vy * P->world_per_step;
    r.dz = vz * P->world_per_step;
    r.world_per_t = FV_LANEF(P->world_per_step);
    r.ix = select(FV_LANEF(0.0f), 1.0f / r.dx, r.dx != 0.0f);
    r.iy = select(FV_LANEF(0.0f), 1.0f / r.dy, r.dy != 0.0f);
    r.iz = select(FV_LANEF(0.0f), 1.0f / r.dz, r.dz != 0.0f);

    fv_lanef t0 = FV_LANEF(0.0f), t1 = FV_LANEF(FV_INFINITY);
    fv_lanei miss = FV_LANEI(0);
    fv_clip_axis_lanes(r.ox, r.dx, (float)(P->dims_x - 1), &t0, &t1, &miss);
    fv_clip_axis_lanes(r.oy, r.dy, (float)(P->dims_y - 1), &t0, &t1, &miss);
    fv_clip_axis_lanes(r.oz, r.dz, (float)(P->dims_z - 1), &t0, &t1, &miss);
    r.hit = valid & !miss & (t0 <= t1);
    r.t_in = select(FV_LANEF(0.0f), t0, r.hit);
    r.t_out = select(FV_LANEF(0.0f), t1, r.hit);
    r.jitter = P->jitter ? fv_pixel_jitter_lanes(px, py) : FV_LANEF(0.0f);
    r.u_in = r.t_in / P->step - r.jitter;
    r.u_out = r.t_out / P->step - r.jitter;
    r.k0 = select(FV_LANEI(1), FV_CONVERT_LANEI(floor(r.u_in + 0.5f)), r.hit);
    r.k1 = select(FV_LANEI(0), FV_CONVERT_LANEI(floor(r.u_out + 0.5f)), r.hit);
    return r;
}

// The trilinear cell of each lane's position along one axis of n voxels
// (fv_cell_axis's clamping); its macro cell at any level is this >> shift
// (fv_macro_axis).
FV_INLINE fv_lanei fv_voxel_axis_lanes(fv_lanef p, int n) {
    return min(FV_CONVERT_LANEI(clamp(p, 0.0f, (float)(n - 1))), n - 2);
}

// Each lane's trilinear cell per axis: what a lookup, the sub-cell test and
// the locate all derive their cells from.
typedef struct {
    fv_lanei x, y, z;
} FvVoxelLanes;

FV_INLINE FvVoxelLanes fv_voxel_cell_lanes(const FvVolumeView* V, fv_lanef x, fv_lanef y, fv_lanef z) {
    FvVoxelLanes v;
    v.x = fv_voxel_axis_lanes(x, V->dims_x);
    v.y = fv_voxel_axis_lanes(y, V->dims_y);
    v.z = fv_voxel_axis_lanes(z, V->dims_z);
    return v;
}

// The index of the cell of level `shift` holding trilinear cell (cx, cy, cz)
// >> shift (fv_macro_cell_at's index).
FV_INLINE fv_lanei fv_macro_cell_index_lanes(fv_lanei cx, fv_lanei cy, fv_lanei cz, int cells_x, int cells_y) {
    return cx + cells_x * (cy + cells_y * cz);
}

// The position parameter t of each lane's sample k (fv_sample_t_in): the
// grid's, clamped into the box for the first and last sample.
FV_INLINE fv_lanef fv_sample_t_lanes(const FvRayLanes* r, fv_lanei k, float step) {
    const fv_lanef t_grid = (FV_CONVERT_LANEF(k) + r->jitter) * step;
    return select(clamp(t_grid, r->t_in, r->t_out), t_grid, (k > r->k0) & (k < r->k1));
}

// The exit, as a bound on t along one axis, of the cube of fine cells c - rad
// .. c + rad (cells of m voxels) shrunk by FV_MACRO_MARGIN: its far plane in
// the ray's direction, one product per axis.
FV_INLINE fv_lanef fv_cube_exit_lanes(fv_lanef t_lim, fv_lanei c, fv_lanei rad, int m, fv_lanef o, fv_lanef inv) {
    const fv_lanef plane = select(FV_CONVERT_LANEF((c - rad) * m) + FV_MACRO_MARGIN,
                                  FV_CONVERT_LANEF((c + rad + 1) * m) - FV_MACRO_MARGIN, inv > 0.0f);
    return select(fmin(t_lim, (plane - o) * inv), t_lim, inv == 0.0f);
}

FV_INLINE fv_lanei fv_abs_lanes(fv_lanei a) { return max(a, -a); }

// How far ahead of the packet's sample a lane's cells are classified when some
// lane needs a lookup, and in how many lookups at most (see the march). One:
// since a lookup's run spans a cube of cells, a second round classified
// little (0.987x frame time with one, bench/README.md).
#ifndef FV_CLASSIFY_AHEAD_VOXELS
#define FV_CLASSIFY_AHEAD_VOXELS 4.0f
#endif
#ifndef FV_CLASSIFY_AHEAD_ROUNDS
#define FV_CLASSIFY_AHEAD_ROUNDS 1
#endif
#if FV_CLASSIFY_AHEAD_ROUNDS < 1
#error "the first round serves the lanes that need a lookup now"
#endif

// Skipping state of a packet, per lane. The lane's samples from the packet's
// k up to `horizon` are classified: those in [skip_from, skip_to] lie in
// empty fine cells, the others in non-empty ones (empty runs behind the lane
// are forgotten).
typedef struct {
    fv_lanei horizon, skip_from, skip_to;
} FvSkipLanes;

// For the lanes in `lookup`, classifies the run of samples from their first
// unclassified one, j = horizon + 1, and moves the horizon to its end. The
// run is the ray's part in the cube of fine cells that the distance byte of
// j's cell guarantees to be of that cell's class (kernels/shared/macro_grid.h):
// predicted from the cube's planes, and, where the cube is empty, verified:
// the run's last sample must lie in the cube, else the run is j alone (the
// samples between lie in the cube too, as fv_macro_run explains, since the
// cube is convex). A non-empty run need not be exact: a sample taken past its
// end is taken like any other (if its cell is empty it classifies to alpha 0),
// and the lane's next lookup starts after the predicted end. An empty run extends
// the lane's skipped interval when it follows on from it, else replaces it;
// the caller only asks for that when the old interval is behind the lane.
// Why a distance, not the coarse level that fv_skip_empty looks up first: one
// lookup instead of two where a lane enters a mixed coarse cell, and runs
// longer than a cell both far from the set and inside it (0.97x frame time on
// the default scene, bench/README.md).
FV_INLINE void fv_classify_next_run_lanes(const FvVolumeView* V, const FvRayLanes* r, float step, fv_lanei lookup,
                                              FvSkipLanes* s, FvPixelLanes* out) {
    const fv_lanei j = s->horizon + 1;
    const fv_lanef t = fv_sample_t_lanes(r, j, step);
    const FvVoxelLanes voxel = fv_voxel_cell_lanes(V, r->ox + r->dx * t, r->oy + r->dy * t, r->oz + r->dz * t);
    const int shift = V->macro_shift, m = 1 << shift;
    const fv_lanei cx = voxel.x >> shift, cy = voxel.y >> shift, cz = voxel.z >> shift;
    const fv_lanei cell = select(FV_LANEI(0), fv_macro_cell_index_lanes(cx, cy, cz, V->cells_x, V->cells_y), lookup);
    out->cells += select(FV_LANEI(0), FV_LANEI(1), lookup);
    const fv_lanei distance = FV_GATHER_BYTES(V->occupancy + V->distance_offset, cell);
    const fv_lanei rad = (distance & FV_DISTANCE_MAX) - 1;
    fv_lanef t_lim = FV_LANEF(FV_INFINITY);
    t_lim = fv_cube_exit_lanes(t_lim, cx, rad, m, r->ox, r->ix);
    t_lim = fv_cube_exit_lanes(t_lim, cy, rad, m, r->oy, r->iy);
    t_lim = fv_cube_exit_lanes(t_lim, cz, rad, m, r->oz, r->iz);
    // a product, not a quotient: the prediction need not be exact (above)
    const fv_lanef u = clamp(t_lim * (1.0f / step) - r->jitter, FV_CONVERT_LANEF(j), FV_CONVERT_LANEF(r->k1));
    fv_lanei end = FV_CONVERT_LANEI(floor(u));
    const fv_lanei empty = lookup & (distance < FV_DISTANCE_NON_EMPTY);
    if (FV_ANY(empty)) {
        const fv_lanef t_end = fv_sample_t_lanes(r, end, step);  // the position the march samples at
        const FvVoxelLanes e =
            fv_voxel_cell_lanes(V, r->ox + r->dx * t_end, r->oy + r->dy * t_end, r->oz + r->dz * t_end);
        const fv_lanei inside = (fv_abs_lanes((e.x >> shift) - cx) <= rad) & (fv_abs_lanes((e.y >> shift) - cy) <= rad) &
                                (fv_abs_lanes((e.z >> shift) - cz) <= rad);
        end = select(end, j, empty & !inside);
        s->skip_from = select(s->skip_from, j, empty & (s->skip_to != s->horizon));
        s->skip_to = select(s->skip_to, end, empty);
        out->skipped += select(FV_LANEI(0), end - j + 1, empty);
    }
    s->horizon = select(s->horizon, end, lookup);
}

// The sub-cell masks (kernels/shared/macro_grid.h) of each lane's current
// fine cell: a lane stays in one for several samples, and a gather costs as
// much as a dozen vector operations.
typedef struct {
    fv_lanei cell;  // fine cell index; -1: none yet
    fv_laneu lo, hi;
} FvSubMaskLanes;

// The lanes in `take` whose sample, in trilinear cell `voxel`, lies in an
// empty sub-cell: it would classify to alpha 0, so it is not taken. Why: on
// the default scene 30 % of the samples in non-empty fine cells lie in
// empty sub-cells, and the test costs a few vector operations (and a gather
// when a lane enters a fine cell) where a sample costs a dozen gathers.
FV_INLINE fv_lanei fv_empty_sub_cell_lanes(const FvVolumeView* V, const FvVoxelLanes* voxel, fv_lanei take,
                                               FvSubMaskLanes* cache) {
    const int ms = V->macro_shift, ss = fv_sub_shift(ms), bits = ms - ss, low = (1 << bits) - 1;
    const FvVoxelLanes v = *voxel;
    const fv_lanei cell = fv_macro_cell_index_lanes(v.x >> ms, v.y >> ms, v.z >> ms, V->cells_x, V->cells_y);
    const fv_lanei refill = take & (cell != cache->cell);
    if (FV_ANY(refill)) {
        fv_laneu lo, hi;
        fv_gather_pair_u(V->sub_masks, select(FV_LANEI(0), cell, refill) * FV_SUB_MASK_WORDS, &lo, &hi);
        cache->lo = select(cache->lo, lo, refill);
        cache->hi = select(cache->hi, hi, refill);
        cache->cell = select(cache->cell, cell, refill);
    }
    const fv_lanei bit = ((v.x >> ss) & low) | (((v.y >> ss) & low) << bits) | (((v.z >> ss) & low) << (2 * bits));
    const fv_laneu word = select(cache->lo, cache->hi, bit >= 32);
    return take & (((word >> FV_AS_LANEU(bit & 31)) & 1u) == 0u);
}

// Lanes whose classification may be extended now, at the packet's sample K:
// alive, not classified to the end of their range, within `ahead` samples of
// their horizon, and with no skipped interval still ahead of them that a new
// one could not follow on from.
FV_INLINE fv_lanei fv_may_classify_lanes(const FvRayLanes* r, const FvSkipLanes* s, fv_lanei alive, fv_lanei K,
                                         int ahead) {
    return alive & (s->horizon < r->k1) & (s->horizon - K < ahead) & ((s->skip_to < K) | (s->skip_to == s->horizon));
}

// fv_cell_axis, lane-wise
// The fractional offset of position p in its trilinear cell i (fv_voxel_axis_lanes).
FV_INLINE fv_lanef fv_cell_offset_lanes(fv_lanef p, int n, fv_lanei i) {
    return clamp(p, 0.0f, (float)(n - 1)) - FV_CONVERT_LANEF(i);
}

FV_INLINE fv_lanei fv_cell_axis_lanes(fv_lanef p, int n, fv_lanef* t) {
    const fv_lanei i = fv_voxel_axis_lanes(p, n);
    *t = fv_cell_offset_lanes(p, n, i);
    return i;
}

// The level-0 brick of each lane's cell (ix, iy, iz), and the pool index of
// the cell's low corner in that brick's slot: the address math of
// fv_locate_lanes and fv_prefetch_ahead_lanes.
FV_INLINE fv_lanei fv_brick_of_cell_lanes(const FvVolumeView* V, fv_lanei ix, fv_lanei iy, fv_lanei iz) {
    const int s = V->brick_shift;
    return (ix >> s) + V->bricks_x * ((iy >> s) + V->bricks_y * (iz >> s));
}
FV_INLINE fv_lanei fv_slot_corner_lanes(const FvVolumeView* V, fv_lanei slot, fv_lanei ix, fv_lanei iy, fv_lanei iz) {
    const int m = (1 << V->brick_shift) - 1, e = fv_slot_edge(V->brick_shift);
    return slot * (e * e * e) + (ix & m) + e * ((iy & m) + e * (iz & m));
}

// Each lane's trilinear cell: pool index of its low corner (the others are
// +1, +e, +e*e with e = fv_slot_edge), its brick and the fractional offsets.
typedef struct {
    fv_lanei base;
    fv_lanei brick;
    fv_lanef tx, ty, tz;
} FvCellLanes;

// The page-table entries of the packet's current bricks: rays of a packet
// stay in one brick for many steps, and a gather costs as much as a dozen
// vector operations.
typedef struct {
    fv_lanei brick;  // -1: none yet
    fv_lanei slot;
    fv_lanei periodic;  // the slot's slot_periodic byte (0 for a brick not resident)
} FvSlotCacheLanes;

// fv_locate, lane-wise, for positions whose trilinear cells are `voxel`
// (fv_voxel_cell_lanes); lanes outside `take` keep the cached brick and read
// a cell of its slot (or of slot 0 before any).
FV_INLINE FvCellLanes fv_locate_lanes(const FvVolumeView* V, fv_lanef x, fv_lanef y, fv_lanef z,
                                          const FvVoxelLanes* voxel, fv_lanei take, FvSlotCacheLanes* cache) {
    FvCellLanes c;
    const fv_lanei ix = voxel->x, iy = voxel->y, iz = voxel->z;
    c.tx = fv_cell_offset_lanes(x, V->dims_x, ix);
    c.ty = fv_cell_offset_lanes(y, V->dims_y, iy);
    c.tz = fv_cell_offset_lanes(z, V->dims_z, iz);
    c.brick = select(cache->brick, fv_brick_of_cell_lanes(V, ix, iy, iz), take);
    if (FV_ANY(c.brick != cache->brick)) {
        cache->slot = FV_GATHERI(V->page_table, max(c.brick, 0));
        cache->brick = c.brick;
        cache->periodic = select(FV_LANEI(0), FV_GATHER_BYTES(V->slot_periodic, max(cache->slot, 0)), cache->slot >= 0);
#ifdef FV_NO_SLOT_PERIODIC
        cache->periodic = FV_LANEI(1);  // every slot treated as holding a period (A/B runs)
#endif
    }
    const fv_lanei missing = take & (cache->slot < 0);
    if (FV_ANY(missing) && V->status) fv_status_or(V->status, FV_STATUS_BRICK_MISSING);
    const fv_lanei slot = select(cache->slot, FV_LANEI(0), cache->slot < 0);
    c.base = select(FV_LANEI(0), fv_slot_corner_lanes(V, slot, ix, iy, iz), take);
    return c;
}

// How far ahead along the rays fv_prefetch_ahead_lanes fetches, in voxels
// (0: off). -D overrides it for benchmarks.
#ifndef FV_PREFETCH_VOXELS
#define FV_PREFETCH_VOXELS 2.0f
#endif

// Software prefetch of the cells FV_PREFETCH_VOXELS ahead on the rays of the
// lanes on the block's diagonal (0, 5, 10, 15: its rays lie within a few
// voxels of each other, so these cover most of the packet's cache lines).
// Why: a 256^3 lattice is far larger than the caches, and a gather waits for
// its slowest lane, so the first gather of every sample stalled on memory
// (a quarter of the frame). Only lanes whose cell ahead is in their current
// brick are fetched (its slot is known); periods only when they are coloured
// and some lane's slot holds a period, gradients only when shaded. Called
// once per voxel travelled: every sample cost the default scene (which mostly
// fits the cache) 8 %, and once per voxel keeps the gain on the 256^3 lattice
// (-12 %).
FV_INLINE void fv_prefetch_ahead_lanes(const FvVolumeView* V, const FvRayLanes* r, fv_lanef t, fv_lanei take,
                                           const FvSlotCacheLanes* cache, int gradients, int periods) {
    if (!(FV_PREFETCH_VOXELS > 0.0f)) return;
    const fv_lanef ta = t + FV_PREFETCH_VOXELS;
    fv_lanef fx, fy, fz;
    const fv_lanei ix = fv_cell_axis_lanes(r->ox + r->dx * ta, V->dims_x, &fx);
    const fv_lanei iy = fv_cell_axis_lanes(r->oy + r->dy * ta, V->dims_y, &fy);
    const fv_lanei iz = fv_cell_axis_lanes(r->oz + r->dz * ta, V->dims_z, &fz);
    const fv_lanei ok = take & (fv_brick_of_cell_lanes(V, ix, iy, iz) == cache->brick) & (cache->slot >= 0);
    if (!FV_ANY(ok)) return;
    const int e = fv_slot_edge(V->brick_shift);
    int base[FV_LANES];
    FV_LANE_STORE(select(FV_LANEI(-1), fv_slot_corner_lanes(V, cache->slot, ix, iy, iz), ok), base);
    for (int j = 0; j < FV_LANES; j += FV_PACKET_W + 1) {
        if (base[j] < 0) continue;
        const int row[4] = {base[j], base[j] + e, base[j] + e * e, base[j] + e * e + e};
        for (int i = 0; i < 4; ++i) {
            FV_PREFETCH(V->values + row[i]);
            if (gradients) FV_PREFETCH(V->gradients + row[i]);
            if (periods) FV_PREFETCH(V->periods + row[i]);
        }
    }
}

// fv_cell_value, lane-wise
FV_INLINE fv_lanef fv_lerp_pair_lanes(FV_GLOBAL const float* v, fv_lanei i, fv_lanef t) {
    fv_lanef a, b;
    fv_gather_pair_f(v, i, &a, &b);
    return fv_lerp_lanes(a, b, t);
}

FV_INLINE fv_lanef fv_cell_value_lanes(const FvVolumeView* V, const FvCellLanes* c) {
    const int e = fv_slot_edge(V->brick_shift);
    FV_GLOBAL const float* v = V->values;
    const fv_lanei b0 = c->base, b1 = c->base + e * e;
    const fv_lanef x00 = fv_lerp_pair_lanes(v, b0, c->tx);
    const fv_lanef x10 = fv_lerp_pair_lanes(v, b0 + e, c->tx);
    const fv_lanef x01 = fv_lerp_pair_lanes(v, b1, c->tx);
    const fv_lanef x11 = fv_lerp_pair_lanes(v, b1 + e, c->tx);
    return fv_lerp_lanes(fv_lerp_lanes(x00, x10, c->ty), fv_lerp_lanes(x01, x11, c->ty), c->tz);
}

// fv_cell_gradient, lane-wise: the trilinear blend of the eight packed
// corners written as a weighted sum, sum_i k_i (q_i + 256) - 256 sum_i k_i
// per component with k_i = w_i 2^(E_i - 32) (gradient_pack.h), so that each
// corner's exponent folds into its weight: one multiply per corner instead of
// one per component, and no integer offset per component. Why: after the
// prefetch the gradient's arithmetic, not its gathers, was the cost (stubbing
// the gathers out gained nothing); this is 70 instructions fewer per step.
// The mantissas are integers and the scales powers of two, so each product is
// exact; the sum differs from fv_cell_gradient's nested lerps by rounding only.
FV_INLINE void fv_gradient_row_lanes(FV_GLOBAL const uint* g, fv_lanei i, fv_lanef w_lo, fv_lanef w_hi, fv_lanef* gx,
                                     fv_lanef* gy, fv_lanef* gz, fv_lanef* wsum) {
    fv_laneu a, b;
    fv_gather_pair_u(g, i, &a, &b);
    const fv_lanef ka = w_lo * fv_gradient_scale_lanes(a), kb = w_hi * fv_gradient_scale_lanes(b);
    *gx += ka * fv_gradient_biased_lanes(a, 0) + kb * fv_gradient_biased_lanes(b, 0);
    *gy += ka * fv_gradient_biased_lanes(a, 1) + kb * fv_gradient_biased_lanes(b, 1);
    *gz += ka * fv_gradient_biased_lanes(a, 2) + kb * fv_gradient_biased_lanes(b, 2);
    *wsum += ka + kb;
}

FV_INLINE void fv_cell_gradient_lanes(const FvVolumeView* V, const FvCellLanes* c, fv_lanef* gx, fv_lanef* gy,
                                          fv_lanef* gz) {
    const int e = fv_slot_edge(V->brick_shift);
    const fv_lanei b0 = c->base, b1 = c->base + e * e;
    const fv_lanef ux = 1.0f - c->tx, uy = 1.0f - c->ty, uz = 1.0f - c->tz;
    const fv_lanef w00 = uy * uz, w10 = c->ty * uz, w01 = uy * c->tz, w11 = c->ty * c->tz;
    fv_lanef x = FV_LANEF(0.0f), y = FV_LANEF(0.0f), z = FV_LANEF(0.0f), wsum = FV_LANEF(0.0f);
    fv_gradient_row_lanes(V->gradients, b0, w00 * ux, w00 * c->tx, &x, &y, &z, &wsum);
    fv_gradient_row_lanes(V->gradients, b0 + e, w10 * ux, w10 * c->tx, &x, &y, &z, &wsum);
    fv_gradient_row_lanes(V->gradients, b1, w01 * ux, w01 * c->tx, &x, &y, &z, &wsum);
    fv_gradient_row_lanes(V->gradients, b1 + e, w11 * ux, w11 * c->tx, &x, &y, &z, &wsum);
    const fv_lanef offset = FV_GRADIENT_BIAS * wsum;
    *gx = x - offset;
    *gy = y - offset;
    *gz = z - offset;
}

// fv_cell_period, lane-wise: 1 where corner i has a period, for the blend.
FV_INLINE fv_lanef fv_has_period_lanes(fv_lanei p) { return select(FV_LANEF(0.0f), FV_LANEF(1.0f), p > 0); }

FV_INLINE fv_lanei fv_cell_period_lanes(const FvVolumeView* V, const FvCellLanes* c, fv_lanef* inside) {
    const int e = fv_slot_edge(V->brick_shift);
    FV_GLOBAL const uchar* q = V->periods;
    const fv_lanei b0 = c->base, b1 = c->base + e * e;
    fv_lanei p000, p100, p010, p110, p001, p101, p011, p111;
    fv_gather_pair_uc(q, b0, &p000, &p100);
    fv_gather_pair_uc(q, b0 + e, &p010, &p110);
    fv_gather_pair_uc(q, b1, &p001, &p101);
    fv_gather_pair_uc(q, b1 + e, &p011, &p111);
    const fv_lanef x00 = fv_lerp_lanes(fv_has_period_lanes(p000), fv_has_period_lanes(p100), c->tx);
    const fv_lanef x10 = fv_lerp_lanes(fv_has_period_lanes(p010), fv_has_period_lanes(p110), c->tx);
    const fv_lanef x01 = fv_lerp_lanes(fv_has_period_lanes(p001), fv_has_period_lanes(p101), c->tx);
    const fv_lanef x11 = fv_lerp_lanes(fv_has_period_lanes(p011), fv_has_period_lanes(p111), c->tx);
    *inside = fv_lerp_lanes(fv_lerp_lanes(x00, x10, c->ty), fv_lerp_lanes(x01, x11, c->ty), c->tz);
    return max(max(max(p000, p100), max(p010, p110)), max(max(p001, p101), max(p011, p111)));
}

// fv_shade, lane-wise, on the lanes in `take`; rgb in and out.
FV_INLINE void fv_shade_lanes(FV_CONSTANT const FvRenderParams* P, const FvRayLanes* r, fv_lanef gx, fv_lanef gy,
                                  fv_lanef gz, fv_lanei take, fv_lanef* cr, fv_lanef* cg, fv_lanef* cb) {
    // |g| from the reciprocal square root and the weight by a reciprocal: a
    // square root and a division per sample were a visible share of shading
    // (g = 0 gives NaN here, which the mask below excludes)
    const fv_lanef g2 = gx * gx + gy * gy + gz * gz;
    const fv_lanef g_len = g2 * fv_lanes_rsqrt(g2);
    const fv_lanef weight = clamp(g_len * (1.0f / P->gradient_reference), 0.0f, 1.0f);
    const fv_lanei lit_lanes = take & (weight > 0.0f) & (g_len > 0.0f);
    if (!FV_ANY(lit_lanes)) return;
    const fv_lanef wx = gx * P->voxel_per_world.x, wy = gy * P->voxel_per_world.y, wz = gz * P->voxel_per_world.z;
    const fv_lanef inv = fv_lanes_rsqrt(wx * wx + wy * wy + wz * wz);
    fv_lanef nx = -(wx * inv), ny = -(wy * inv), nz = -(wz * inv);
    const fv_lanei away = (nx * r->ex + ny * r->ey + nz * r->ez) < 0.0f;
    nx = select(nx, -nx, away);
    ny = select(ny, -ny, away);
    nz = select(nz, -nz, away);
    fv_lanef lr = *cr * P->ambient, lg = *cg * P->ambient, lb = *cb * P->ambient;
    const int count = P->num_lights + (P->headlight ? 1 : 0);
    for (int i = 0; i < count; ++i) {
        const float4 l = i < P->num_lights ? P->light_dir[i] : -P->forward;
        const float4 lc = i < P->num_lights ? P->light_color[i] : make_float4(1.0f, 1.0f, 1.0f, 0.0f);
        const fv_lanef n_l = nx * l.x + ny * l.y + nz * l.z;
        const fv_lanef ndl = fmax(n_l, FV_LANEF(0.0f));
        fv_lanef base;
        if (P->shading == FV_SHADING_BLINN_PHONG) {
            const fv_lanef hx = l.x + r->ex, hy = l.y + r->ey, hz = l.z + r->ez;
            const fv_lanef h_inv = fv_lanes_rsqrt(hx * hx + hy * hy + hz * hz);
            base = (nx * (hx * h_inv) + ny * (hy * h_inv)) + nz * (hz * h_inv);
        } else {
            const fv_lanef two = 2.0f * n_l;
            base = ((nx * two - l.x) * r->ex + (ny * two - l.y) * r->ey) + (nz * two - l.z) * r->ez;
        }
        const fv_lanef s = select(FV_LANEF(0.0f), fv_lanes_pow(fmax(base, FV_LANEF(0.0f)), P->shininess), ndl > 0.0f);
        const fv_lanef spec = P->specular * s;
        lr += (*cr * (P->diffuse * ndl) + spec) * lc.x;
        lg += (*cg * (P->diffuse * ndl) + spec) * lc.y;
        lb += (*cb * (P->diffuse * ndl) + spec) * lc.z;
    }
    lr = fmin(fmax(lr, FV_LANEF(0.0f)), FV_LANEF(1.0f));
    lg = fmin(fmax(lg, FV_LANEF(0.0f)), FV_LANEF(1.0f));
    lb = fmin(fmax(lb, FV_LANEF(0.0f)), FV_LANEF(1.0f));
    *cr = select(*cr, fv_lerp_lanes(*cr, lr, weight), lit_lanes);
    *cg = select(*cg, fv_lerp_lanes(*cg, lg, weight), lit_lanes);
    *cb = select(*cb, fv_lerp_lanes(*cb, lb, weight), lit_lanes);
}

// Bricks touched (fv_touch) by the lanes in `take` whose brick changed.
FV_INLINE void fv_touch_lanes(const FvVolumeView* V, fv_lanei brick, fv_lanei take, fv_lanei* last) {
    if (!V->touched) return;
    const fv_lanei changed = take & (brick != *last);
    if (!FV_ANY(changed)) return;
    *last = select(*last, brick, changed);
    int b[FV_LANES], ch[FV_LANES];
    FV_LANE_STORE(brick, b);
    FV_LANE_STORE(changed, ch);
    for (int i = 0; i < FV_LANES; ++i)
        if (ch[i]) fv_flag_byte(V->touched + b[i]);
}

// One lane's result as the per-pixel FvPixel (the kernel spills the lanes to
// arrays first; the twin's lanes are scalars).
FV_INLINE FvPixel fv_pixel_of_lane(float r, float g, float b, float a, float depth, int samples, int skipped,
                                   int cells) {
    FvPixel pix;
    pix.rgba = make_float4(r, g, b, a);
    pix.depth = depth;
    pix.samples = (uint)samples;
    pix.skipped = (uint)skipped;
    pix.cells = (uint)cells;
    return pix;
}

// Whether a frame's pixels go through the packets (front-to-back composite)
// rather than fv_render_pixel; the kernel and the twin both ask this.
FV_INLINE int fv_uses_packets(FV_CONSTANT const FvRenderParams* P) {
    return fv_march_of(P) == FV_MARCH_PACKETS;
}

FV_INLINE FvPixelLanes fv_march_front_to_back_lanes(FV_CONSTANT const FvRenderParams* P, FV_GLOBAL const uint* lut,
                                                    FV_GLOBAL const float4* palette, const FvVolumeView* V, fv_lanei px,
                                                    fv_lanei py, fv_lanei valid) {
    const FvRayLanes r = fv_camera_ray_lanes(P, px, py, valid);
    FvPixelLanes out;
    out.r = out.g = out.b = out.a = FV_LANEF(0.0f);
    out.depth = FV_LANEF(FV_INFINITY);
    out.samples = out.skipped = out.cells = FV_LANEI(0);
    const float step = P->step;
    const int stop_early = P->ert_threshold < 1.0f;
    const int skip = P->skip_empty && V->occupancy != 0;
    const int lut_last = P->lut_size - 2;
    // once per voxel travelled is enough: a new cache line comes at most that
    // often (a countdown, not k % every: an integer division per step)
    const int prefetch_every = max(1, (int)(1.0f / step));
    fv_lanei alive = r.hit;
    // Skipping: whenever some lane must look up the cell of its sample, every
    // lane within FV_CLASSIFY_AHEAD_VOXELS of the end of what it knows looks
    // up its next cell too. Lanes cross cells at different samples, so one
    // lookup per lane at a time made a lookup at more than half of all steps,
    // each costing the whole packet; classified ahead, a lookup serves
    // several lanes (0.88x frame time on the default scene; bench/README.md).
    const int ahead = (int)(FV_CLASSIFY_AHEAD_VOXELS / step);
    FvSkipLanes sk;
    FvSubMaskLanes subs;
    subs.cell = FV_LANEI(-1);
    subs.lo = subs.hi = (fv_laneu)(0u);
    // no skipped interval yet: an empty one far behind every sample index
    // (|k| < 2^30; far enough that a lane starting after the packet may
    // classify ahead before it starts, near enough that k - skip_to cannot
    // overflow)
    sk.skip_to = FV_LANEI(-(1 << 30));
    sk.skip_from = sk.skip_to + 1;
    // without skipping every sample counts as classified non-empty
    sk.horizon = skip ? r.k0 - 1 : r.k1;
    fv_lanei last_brick = FV_LANEI(-1);
    FvSlotCacheLanes slots;
    slots.brick = FV_LANEI(-1);
    slots.slot = FV_LANEI(0);
    slots.periodic = FV_LANEI(0);
    const int k_max = fv_hmax_lanes(select(FV_LANEI(-FV_INT_MAX), r.k1, r.hit));
    int k = fv_hmin_lanes(select(FV_LANEI(FV_INT_MAX), r.k0, r.hit));
    int next_prefetch = k;
    while (k <= k_max) {
        const fv_lanei K = FV_LANEI(k);
        fv_lanei take = alive & (K >= r.k0) & (K <= r.k1);
        const fv_lanei unclassified = take & (K > sk.horizon);
        if (FV_ANY(unclassified)) {
            // the lanes that need a lookup now, and with them those that soon would
            fv_lanei lookup = unclassified | fv_may_classify_lanes(&r, &sk, alive, K, ahead);
            for (int round = 0; round < FV_CLASSIFY_AHEAD_ROUNDS && FV_ANY(lookup); ++round) {
                fv_classify_next_run_lanes(V, &r, step, lookup, &sk, &out);
                lookup = fv_may_classify_lanes(&r, &sk, alive, K, ahead);
            }
        }
        take = take & !((K >= sk.skip_from) & (K <= sk.skip_to));
        if (!FV_ANY(take)) {
            // leap to the next sample some lane still needs
            fv_lanei next = max(K + 1, r.k0);
            next = select(next, sk.skip_to + 1, (next >= sk.skip_from) & (next <= sk.skip_to));
            k = fv_hmin_lanes(select(FV_LANEI(FV_INT_MAX), next, alive & (next <= r.k1)));
            continue;
        }
        // segment length and position (fv_segment_length_in, fv_sample_t_in)
        const fv_lanei inner = (K > r.k0) & (K < r.k1);
        const float kf = (float)k;
        const fv_lanef lo = fmax(FV_LANEF(kf - 0.5f), r.u_in), hi = fmin(FV_LANEF(kf + 0.5f), r.u_out);
        const fv_lanef len = select(fmax(hi - lo, FV_LANEF(0.0f)) * step, FV_LANEF(step), inner);
        take = take & (len > 0.0f);
        const fv_lanef t = fv_sample_t_lanes(&r, K, step);
        const fv_lanef x = r.ox + r.dx * t, y = r.oy + r.dy * t, z = r.oz + r.dz * t;
        if (!FV_ANY(take)) {
            ++k;
            continue;
        }
        // once, for the sub-cell test and the locate (converting it in the test's
        // branch and again in the locate cost 2 % of the frame, bench/README.md)
        const FvVoxelLanes voxel = fv_voxel_cell_lanes(V, x, y, z);
        if (V->sub_masks) {
            const fv_lanei empty_sub = fv_empty_sub_cell_lanes(V, &voxel, take, &subs);
            if (FV_ANY(empty_sub)) {
                out.skipped += select(FV_LANEI(0), FV_LANEI(1), empty_sub);
                take = take & !empty_sub;
                if (!FV_ANY(take)) {
                    ++k;
                    continue;
                }
            }
        }
        out.samples += select(FV_LANEI(0), FV_LANEI(1), take);
        const FvCellLanes c = fv_locate_lanes(V, x, y, z, &voxel, take, &slots);
        fv_touch_lanes(V, c.brick, take, &last_brick);
        if (k >= next_prefetch) {
            fv_prefetch_ahead_lanes(V, &r, t, take, &slots, P->shading != FV_SHADING_NONE,
                                    P->palette_size > 0 && FV_ANY(take & (slots.periodic != 0)));
            next_prefetch = k + prefetch_every;
        }
        // classify (fv_classify)
        const fv_lanef f =
            clamp((fv_cell_value_lanes(V, &c) - P->lut_min) * P->lut_scale, 0.0f, (float)(P->lut_size - 1));
        const fv_lanei li = select(FV_LANEI(0), max(min(FV_CONVERT_LANEI(f), lut_last), 0), take);
        const fv_lanef lt = f - FV_CONVERT_LANEF(li);
        fv_lanef entry[8];  // entries li and li + 1
        fv_lut_pair_lanes(lut, li, entry);
        const fv_lanef sigma = fv_lerp_lanes(entry[3], entry[7], lt);
        const fv_lanei vis = take & (sigma > 0.0f);
        if (!FV_ANY(vis)) {
            ++k;
            continue;
        }
        fv_lanef cr = fv_lerp_lanes(entry[0], entry[4], lt);
        fv_lanef cg = fv_lerp_lanes(entry[1], entry[5], lt);
        fv_lanef cb = fv_lerp_lanes(entry[2], entry[6], lt);
        // period colouring, where the lane's brick holds a period at all: most
        // visible samples lie in escape shells, whose bricks have none
        const fv_lanei maybe_coloured = vis & (slots.periodic != 0);
        if (P->palette_size > 0 && FV_ANY(maybe_coloured)) {
            fv_lanef inside;
            const fv_lanei period = fv_cell_period_lanes(V, &c, &inside);
            const fv_lanei coloured = maybe_coloured & (period > 0);
            if (FV_ANY(coloured)) {
                const fv_lanei pi = select(FV_LANEI(0), (period - 1) % P->palette_size, coloured);
                cr = select(cr, fv_lerp_lanes(cr, FV_GATHER4(palette, pi, x), inside), coloured);
                cg = select(cg, fv_lerp_lanes(cg, FV_GATHER4(palette, pi, y), inside), coloured);
                cb = select(cb, fv_lerp_lanes(cb, FV_GATHER4(palette, pi, z), inside), coloured);
            }
        }
        if (P->shading != FV_SHADING_NONE) {
            fv_lanef gx, gy, gz;
            fv_cell_gradient_lanes(V, &c, &gx, &gy, &gz);
            fv_shade_lanes(P, &r, gx, gy, gz, vis, &cr, &cg, &cb);
        }
        // composite, front to back
        const fv_lanef alpha = 1.0f - fv_lanes_exp(-sigma * len);
        const fv_lanef w = (1.0f - out.a) * alpha;
        out.r = select(out.r, out.r + w * cr, vis);
        out.g = select(out.g, out.g + w * cg, vis);
        out.b = select(out.b, out.b + w * cb, vis);
        out.a = select(out.a, out.a + w, vis);
        out.depth = select(out.depth, t * r.world_per_t, vis & (out.a >= 0.5f) & (out.depth == FV_INFINITY));
        if (stop_early) {
            const fv_lanei opaque = alive & (out.a >= P->ert_threshold);
            // a skipped interval classified ahead of an opaque lane was never reached
            out.skipped -= select(FV_LANEI(0), max(FV_LANEI(0), sk.skip_to - max(sk.skip_from - 1, K)), opaque);
            alive = alive & !opaque;
            if (!FV_ANY(alive)) break;
        }
        ++k;
    }
    return out;
}

FV_NAMESPACE_END

#endif  // FV_SHARED_RAYCAST_LANES_H
