// Multi-resolution volumes (docs/lod.md): the ray caster over the levels' bricks with misses
// recorded (kernels/shared/lod.h), and bricks of any level made by id, in float or, for deep
// zoom, in double (kernels/shared/lod_bricks.h, kernels/shared/fractal_fp64.h).
// double bricks only where the device has doubles: the program must build everywhere
#ifdef cl_khr_fp64
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
#endif
#include "shared/fractal.h"
#ifdef cl_khr_fp64
#include "shared/fractal_fp64.h"
#endif
#include "shared/lod.h"
#include "shared/lod_bricks.h"

// One work-item per pixel of the tile Q->tile_*, or of a list of pixels.
__kernel void fv_lod_render(__constant FvRenderParams* P, __constant FvLodParams* Q, __global const uint* lut,
                            __global const float4* palette, __global const FvLodLevel* levels,
                            __global const int* page_table, __global const float* pool_values,
                            __global const uint* pool_gradients, __global const uchar* pool_periods,
                            __global const uint* cell_masks, __global uint* requested, __global int* misses,
                            __global uint* miss_count, __global uchar* touched, __global uint* status,
                            __global const uint* pixels, int pixel_count, __global FvLodResume* resume,
                            int resume_in, __global float4* out_rgba, __global uint* out_counts) {
    // a rectangle (pixel_count 0: work-item (x, y) of the tile), or a list of pixels, x | y << 16
    // (the unfinished pixels of a tile's later passes, id 0 the entry, each with its resume state)
    int px, py, i;
    if (pixel_count > 0) {
        i = get_global_id(0);
        if (i >= pixel_count) return;
        px = (int)(pixels[i] & 0xffffu);
        py = (int)(pixels[i] >> 16);
    } else {
        const int x = get_global_id(0), y = get_global_id(1);
        if (x >= Q->tile_w || y >= Q->tile_h) return;
        px = Q->tile_x + x;
        py = Q->tile_y + y;
        i = x + Q->tile_w * y;
    }
    FvLodView V;
    V.values = pool_values;
    V.gradients = pool_gradients;
    V.periods = pool_periods;
    V.cell_masks = cell_masks;
    V.levels = levels;
    V.page_table = page_table;
    V.requested = requested;
    V.misses = misses;
    V.miss_count = miss_count;
    V.touched = touched;
    V.status = status;
    // resume_in: pixel i goes on from resume[i]; the state at its first miss is written back
    FvLodResume state;
    if (resume_in) {
        state = resume[i];
    } else {
        state.rgba = (float4)(0.0f);
        state.level = -1;
        state.k = 0;
        state.samples = 0u;
        state.skipped = 0u;
    }
    const FvLodPixel pix = fv_lod_march(P, Q, lut, palette, &V, px, py, &state);
    resume[i] = state;
    out_rgba[i] = pix.rgba;
    out_counts[3 * i + 0] = pix.samples;
    out_counts[3 * i + 1] = pix.skipped;
    out_counts[3 * i + 2] = pix.misses;
}

// The apron blocks of a batch in float: one work-item per FV_LANES voxels of a block (id 0), one
// block per id 1; reals[6k..6k+5] are the job's first voxel and spacing.
__kernel void fv_lod_apron_f32(__constant FvFractalParams* P, __global const int* bounds, __global const float* reals,
                               int count, int shift, __global float* apron_values, __global uchar* apron_periods,
                               __global uint* iterations) {
    const int packet = get_global_id(0), k = get_global_id(1);
    const int E = fv_apron_edge(shift), n = fv_apron_voxels(shift);
    const int packets = (n + FV_LANES - 1) / FV_LANES;
    const int first = packet * FV_LANES;
    if (packet >= packets || k >= count) return;
    __global const int* b = bounds + FV_LOD_JOB_INTS * k;
    __global const float* r = reals + FV_LOD_JOB_REALS * k;
    const fv_lanei j = min(FV_LANEI(first) + FV_CONVERT_LANEI(FV_LANE_INDEX), FV_LANEI(n - 1));
    const fv_lanei jx = clamp(j % E, b[0], b[3]), jy = clamp((j / E) % E, b[1], b[4]), jz = clamp(j / (E * E), b[2], b[5]);
    const FvFractalLanes f = fv_fractal_lanes(P, FV_LANEF(r[0]) + FV_CONVERT_LANEF(jx) * FV_LANEF(r[3]),
                                              FV_LANEF(r[1]) + FV_CONVERT_LANEF(jy) * FV_LANEF(r[4]),
                                              FV_LANEF(r[2]) + FV_CONVERT_LANEF(jz) * FV_LANEF(r[5]));
    float vs[FV_LANES];
    int ps[FV_LANES], is[FV_LANES];
    FV_LANE_STORE(f.value, vs);
    FV_LANE_STORE(f.period, ps);
    FV_LANE_STORE(f.iterations, is);
    const int valid = min(FV_LANES, n - first);
    __global float* values = apron_values + (size_t)k * n + first;
    __global uchar* periods = apron_periods + (size_t)k * n + first;
    uint useful = 0;
    for (int i = 0; i < valid; ++i) {
        values[i] = vs[i];
        periods[i] = (uchar)min(ps[i], 255);
        useful += (uint)is[i];
    }
    iterations[k * packets + packet] = useful;
}

#ifdef cl_khr_fp64
// The same in double, one voxel per work-item (id 0), one block per id 1.
__kernel void fv_lod_apron_f64(__constant FvFractalParams* P, __global const double* P64, __global const int* bounds,
                               __global const double* reals, int count, int shift, __global float* apron_values,
                               __global uchar* apron_periods, __global uint* iterations) {
    const int j = get_global_id(0), k = get_global_id(1);
    const int E = fv_apron_edge(shift), n = fv_apron_voxels(shift);
    if (j >= n || k >= count) return;
    __global const int* b = bounds + FV_LOD_JOB_INTS * k;
    __global const double* r = reals + FV_LOD_JOB_REALS * k;
    const int jx = clamp(j % E, b[0], b[3]), jy = clamp((j / E) % E, b[1], b[4]), jz = clamp(j / (E * E), b[2], b[5]);
    const FvFractalPoint f =
        fv_fractal_point_f64(P, P64, r[0] + (double)jx * r[3], r[1] + (double)jy * r[4], r[2] + (double)jz * r[5]);
    apron_values[(size_t)k * n + j] = f.value;
    apron_periods[(size_t)k * n + j] = (uchar)min(f.period, 255);
    iterations[(size_t)k * n + j] = (uint)f.iterations;
}
#endif

// The slots of a batch from their apron blocks: one work-item per slot voxel (ids 0, 1: x, and y + e z; work-groups
// of a row), one per entry (id 2).
__kernel void fv_lod_bricks_from_apron(__global const float* apron_values, __global const uchar* apron_periods,
                                       __global const int* bounds, int shift, __global const int* slots, int count,
                                       __global float* pool_values, __global uint* pool_gradients,
                                       __global uchar* pool_periods) {
    const int lx = get_global_id(0), row = get_global_id(1), k = get_global_id(2);
    const int e = fv_slot_edge(shift);
    if (lx >= e || row >= e * e || k >= count) return;
    const size_t n = (size_t)fv_apron_voxels(shift);
    fv_lod_fill_voxel(apron_values + k * n, apron_periods + k * n, bounds + FV_LOD_JOB_INTS * k, shift, slots[k], lx,
                      row % e, row / e, pool_values, pool_gradients, pool_periods);
}

// The min/max of a batch's occupancy cells (4^3 per brick, id 0), one per entry (id 1): 2 floats
// per cell at (64 k + cell), +inf/-inf for cells past the level's last.
__kernel void fv_lod_cells_minmax(__global const float* pool_values, __global const int* bounds, int shift,
                                  __global const int* slots, int count, int cell_shift, __global float* out) {
    const int c = get_global_id(0), k = get_global_id(1);
    if (c >= 64 || k >= count) return;
    float lo = FV_INFINITY, hi = -FV_INFINITY;
    fv_lod_cell_minmax(pool_values, bounds + FV_LOD_JOB_INTS * k, shift, slots[k], cell_shift, c % 4, (c / 4) % 4,
                       c / 16, &lo, &hi);
    out[2 * ((size_t)k * 64 + c) + 0] = lo;
    out[2 * ((size_t)k * 64 + c) + 1] = hi;
}

// Clears the requests a pass listed, so that the next pass lists them again if still missing.
__kernel void fv_lod_clear_requests(__global const int* misses, int count, __global uint* requested) {
    const int k = get_global_id(0);
    if (k < count) requested[misses[k]] = 0u;
}

// Page-table entries changed by a pass: (entry, slot) pairs.
__kernel void fv_lod_set_entries(__global const int* pairs, int count, __global int* page_table) {
    const int k = get_global_id(0);
    if (k < count) page_table[pairs[2 * k]] = pairs[2 * k + 1];
}
