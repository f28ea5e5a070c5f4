// Ray casting: one work-item per block of FV_PACKET_W x FV_PACKET_H pixels.
// Front-to-back compositing marches the block as one packet of FV_LANES rays
// (kernels/shared/raycast_lanes.h); the other modes march its pixels one by
// one (kernels/shared/raycast.h).
#if defined(FV_LANES) && FV_LANES != 16
#error "the packet ray caster is written for 16 lanes (a 4x4 block); FV_LANES 8 serves the lattice kernels only"
#endif
#include "shared/raycast_lanes.h"

#if FV_PACKET_W * FV_PACKET_H != FV_LANES
#error "a ray-casting packet is one block of pixels"
#endif

FV_INLINE void fv_store_pixel(__global float4* out_rgba, __global float* out_depth, __global uint* out_counts, int i,
                           FvPixel pix) {
    out_rgba[i] = pix.rgba;
    out_depth[i] = pix.depth;
    // taken, skipped, macro cells looked up
    out_counts[3 * i + 0] = pix.samples;
    out_counts[3 * i + 1] = pix.skipped;
    out_counts[3 * i + 2] = pix.cells;
}

__kernel void fv_render(__constant FvRenderParams* P, __global const uint* lut,
                        __global const float4* palette, __global const float* pool_values,
                        __global const uint* pool_gradients, __global const uchar* pool_periods,
                        __global const uchar* slot_periodic,
                        __global const int* page_table, int brick_shift, __global uchar* touched,
                        __global uint* status, __global const uchar* occupancy,
                        __global const uint* sub_masks, __global float4* out_rgba, __global float* out_depth,
                        __global uint* out_counts,
                        int tile_x, int tile_y, int tile_w, int tile_h) {
    const int bx = get_global_id(0) * FV_PACKET_W, by = get_global_id(1) * FV_PACKET_H;
    if (bx >= tile_w || by >= tile_h) return;
#ifdef FV_MARCH
    if (fv_march_of(P) != FV_MARCH) {  // the host built this program for another march
        fv_status_or(status, FV_STATUS_WRONG_MARCH);
        return;
    }
#endif

    FvVolumeView V;
    V.values = pool_values;
    V.gradients = pool_gradients;
    V.periods = pool_periods;
    V.slot_periodic = slot_periodic;
    V.page_table = page_table;
    V.touched = touched;
    V.status = status;
    V.dims_x = P->dims_x;
    V.dims_y = P->dims_y;
    V.dims_z = P->dims_z;
    V.brick_shift = brick_shift;
    V.bricks_x = fv_bricks_along(P->dims_x, brick_shift);
    V.bricks_y = fv_bricks_along(P->dims_y, brick_shift);
    V.occupancy = P->skip_empty ? occupancy : 0;
    V.macro_shift = P->macro_shift;
    V.cells_x = fv_macro_cells(P->dims_x, P->macro_shift);
    V.cells_y = fv_macro_cells(P->dims_y, P->macro_shift);
    V.coarse_cells_x = fv_macro_cells(P->dims_x, P->macro_shift + FV_MACRO_COARSE_SHIFT);
    V.coarse_cells_y = fv_macro_cells(P->dims_y, P->macro_shift + FV_MACRO_COARSE_SHIFT);
    V.coarse_offset = V.cells_x * V.cells_y * fv_macro_cells(P->dims_z, P->macro_shift);
    V.distance_offset = V.coarse_offset + V.coarse_cells_x * V.coarse_cells_y *
                                              fv_macro_cells(P->dims_z, P->macro_shift + FV_MACRO_COARSE_SHIFT);
#ifdef FV_NO_SUB_CELLS
    V.sub_masks = 0;  // A/B runs: no sub-cell tests
#else
    V.sub_masks = P->skip_empty && fv_sub_bits(P->macro_shift) > 0 ? sub_masks : 0;
#endif
    const int w = min(FV_PACKET_W, min(tile_w - bx, P->width - tile_x - bx));
    const int h = min(FV_PACKET_H, min(tile_h - by, P->height - tile_y - by));
#if !defined(FV_MARCH) || FV_MARCH == FV_MARCH_PACKETS
    if (fv_uses_packets(P)) {
        const fv_lanei lane = convert_int16(FV_LANE_INDEX);
        const fv_lanei lx = lane % FV_PACKET_W, ly = lane / FV_PACKET_W;
        const fv_lanei valid = (lx < w) & (ly < h);
        FvPixelLanes L = fv_march_front_to_back_lanes(P, lut, palette, &V, tile_x + bx + lx, tile_y + by + ly, valid);
        float r[FV_LANES], g[FV_LANES], b[FV_LANES], a[FV_LANES], d[FV_LANES];
        int n[FV_LANES], s[FV_LANES], c[FV_LANES];
        FV_LANE_STORE(L.r, r);
        FV_LANE_STORE(L.g, g);
        FV_LANE_STORE(L.b, b);
        FV_LANE_STORE(L.a, a);
        FV_LANE_STORE(L.depth, d);
        FV_LANE_STORE(L.samples, n);
        FV_LANE_STORE(L.skipped, s);
        FV_LANE_STORE(L.cells, c);
        for (int j = 0; j < FV_LANES; ++j) {
            if (j % FV_PACKET_W >= w || j / FV_PACKET_W >= h) continue;
            const FvPixel pix = fv_pixel_of_lane(r[j], g[j], b[j], a[j], d[j], n[j], s[j], c[j]);
            const int i = tile_x + bx + j % FV_PACKET_W + P->width * (tile_y + by + j / FV_PACKET_W);
            fv_store_pixel(out_rgba, out_depth, out_counts, i, pix);
        }
        return;
    }
#endif
#if !defined(FV_MARCH) || FV_MARCH != FV_MARCH_PACKETS
    for (int j = 0; j < FV_PACKET_W * FV_PACKET_H; ++j) {
        const int ox = j % FV_PACKET_W, oy = j / FV_PACKET_W;
        if (ox >= w || oy >= h) continue;
        const int px = tile_x + bx + ox, py = tile_y + by + oy;
        fv_store_pixel(out_rgba, out_depth, out_counts, px + P->width * py,
                       fv_render_pixel(P, lut, palette, &V, px, py));
    }
#endif
}
