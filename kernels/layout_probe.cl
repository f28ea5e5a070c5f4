// Writes sizeof and field offsets of the shared structs, so a test can prove
// that the host and the device agree on their layout.
#include "shared/types.h"

#define FV_OFF(T, f) ((uint)__builtin_offsetof(T, f))

__kernel void fv_layout_probe(__global uint* out) {
    int i = 0;
    out[i++] = (uint)sizeof(FvFractalParams);
    out[i++] = FV_OFF(FvFractalParams, c);
    out[i++] = FV_OFF(FvFractalParams, dims_x);
    out[i++] = FV_OFF(FvFractalParams, max_iterations);
    out[i++] = FV_OFF(FvFractalParams, bailout);
    out[i++] = FV_OFF(FvFractalParams, field);
    out[i++] = (uint)sizeof(FvRenderParams);
    out[i++] = FV_OFF(FvRenderParams, light_dir);
    out[i++] = FV_OFF(FvRenderParams, light_color);
    out[i++] = FV_OFF(FvRenderParams, width);
    out[i++] = FV_OFF(FvRenderParams, palette_size);
    out[i++] = FV_OFF(FvRenderParams, step);
    out[i++] = FV_OFF(FvRenderParams, gradient_reference);
    out[i++] = FV_OFF(FvRenderParams, skip_empty);
    out[i++] = FV_OFF(FvRenderParams, macro_shift);
    out[i++] = FV_OFF(FvRenderParams, world_per_step);
    out[i++] = (uint)sizeof(FvLodParams);
    out[i++] = FV_OFF(FvLodParams, inv_spacing);
    out[i++] = FV_OFF(FvLodParams, h0);
    out[i++] = FV_OFF(FvLodParams, levels);
    out[i++] = FV_OFF(FvLodParams, tile_h);
    out[i++] = (uint)sizeof(FvLodLevel);
    out[i++] = FV_OFF(FvLodLevel, win_x);
    out[i++] = FV_OFF(FvLodLevel, offset);
    out[i++] = FV_OFF(FvLodLevel, hi_z);
    out[i++] = FV_OFF(FvLodLevel, inv_scale);
    out[i++] = (uint)sizeof(FvLodResume);
    out[i++] = FV_OFF(FvLodResume, level);
    out[i++] = FV_OFF(FvLodResume, k);
    out[i++] = FV_OFF(FvLodResume, skipped);
}
