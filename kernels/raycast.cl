// Ray casting: one work-item per pixel.
#include "shared/raycast.h"

__kernel void fv_render(__constant FvRenderParams* P, __global const FvLutEntry* lut,
                        __global const float4* palette, __global const float* pool_values,
                        __global const uint* pool_gradients, __global const uchar* pool_periods,
                        __global const int* page_table, int brick_shift, __global uchar* touched,
                        __global uint* status, __global const uchar* occupancy, __global float4* out_rgba, __global float* out_depth,
                        __global uint* out_counts,
                        int tile_x, int tile_y, int tile_w, int tile_h) {
    const int lx = get_global_id(0), ly = get_global_id(1);
    if (lx >= tile_w || ly >= tile_h) return;
    const int px = tile_x + lx, py = tile_y + ly;
    if (px >= P->width || py >= P->height) return;

    FvVolumeView V;
    V.values = pool_values;
    V.gradients = pool_gradients;
    V.periods = pool_periods;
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
    FvPixel pix = fv_render_pixel(P, lut, palette, &V, px, py);

    const int i = px + P->width * py;
    out_rgba[i] = pix.rgba;
    out_depth[i] = pix.depth;
    // taken, skipped, macro cells looked up
    out_counts[3 * i + 0] = pix.samples;
    out_counts[3 * i + 1] = pix.skipped;
    out_counts[3 * i + 2] = pix.cells;
}
