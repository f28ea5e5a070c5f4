// Min and max of the field over each macro cell: one work-item per cell.
#include "shared/macro_grid.h"

__kernel void fv_macro_minmax_cells(__global const float* values, __global float* minmax, int nx, int ny, int nz,
                                    int shift) {
    const int cx = get_global_id(0), cy = get_global_id(1), cz = get_global_id(2);
    const int mx = fv_macro_cells(nx, shift), my = fv_macro_cells(ny, shift), mz = fv_macro_cells(nz, shift);
    if (cx >= mx || cy >= my || cz >= mz) return;
    float lo, hi;
    fv_macro_minmax(values, nx, ny, nz, shift, cx, cy, cz, &lo, &hi);
    const int i = cx + mx * (cy + my * cz);
    minmax[2 * i + 0] = lo;
    minmax[2 * i + 1] = hi;
}
