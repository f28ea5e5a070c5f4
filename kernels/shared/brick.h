// Bricks: the lattice as bricks of B^3 trilinear cells (B = 1 << shift), each
// stored with an apron so that a sample inside a brick never reads another.
//
// Brick b (per axis) owns the trilinear cells whose corner index i (as
// fv_locate computes it, i in [0, n-2]) has i >> shift == b, i.e. the same
// partition as the macro cells at shift (kernels/shared/macro_grid.h). A
// sample in cell i reads voxels i and i+1, so brick b reads voxels
// [b*B, b*B + B]: B + 1 per axis, an apron of one voxel on the high side.
// The gradients are copied from the lattice-wide precomputed per-voxel
// central differences, so they need no apron of their own (the differences
// were taken before bricking, across brick borders); the pool stores them
// packed (kernels/shared/gradient_pack.h). Voxels past the
// lattice's last one (edge bricks of sizes not divisible by B) repeat it:
// they are stored but never read.
//
// Ids: (level, x, y, z). Level 0 is the full lattice; level L (not built yet)
// would be the lattice subsampled by 2^L, with n_L = ((n - 1) >> L) + 1 voxels
// per axis and bricks of the same B, so one level-L brick covers 2^L times
// the extent. The linear index lists the bricks of level 0, x fastest, then
// those of level 1, and so on: a pure function of (dims, shift), no table.
#ifndef FV_SHARED_BRICK_H
#define FV_SHARED_BRICK_H

#include "gradient_pack.h"
#include "types.h"

FV_NAMESPACE_BEGIN

// status bits the kernels set (never validate): brick not resident
#define FV_STATUS_BRICK_MISSING 1u
// the frame's march is not the one the ray caster was built for (FV_MARCH)
#define FV_STATUS_WRONG_MARCH 2u

// Bricks along an axis of n >= 2 voxels (as fv_macro_cells).
FV_INLINE int fv_bricks_along(int n, int shift) { return ((n - 2) >> shift) + 1; }
// Voxels along an axis of level `level` (level 0: n).
FV_INLINE int fv_level_voxels(int n, int level) { return ((n - 1) >> level) + 1; }
// Voxels per slot edge (B + 1) and per slot.
FV_INLINE int fv_slot_edge(int shift) { return (1 << shift) + 1; }
FV_INLINE int fv_slot_voxels(int shift) {
    const int e = fv_slot_edge(shift);
    return e * e * e;
}

typedef struct {
    int level;
    int x;
    int y;
    int z;
} FvBrickId;

// Bricks of one level; a level with fewer than 2 voxels on an axis has none.
FV_INLINE int fv_level_bricks(int nx, int ny, int nz, int shift, int level) {
    const int lx = fv_level_voxels(nx, level), ly = fv_level_voxels(ny, level), lz = fv_level_voxels(nz, level);
    if (lx < 2 || ly < 2 || lz < 2) return 0;
    return fv_bricks_along(lx, shift) * fv_bricks_along(ly, shift) * fv_bricks_along(lz, shift);
}

// Linear index of a brick id: the bricks of lower levels first, then x fastest.
FV_INLINE int fv_brick_index(FvBrickId id, int nx, int ny, int nz, int shift) {
    int offset = 0;
    for (int l = 0; l < id.level; ++l) offset += fv_level_bricks(nx, ny, nz, shift, l);
    const int bx = fv_bricks_along(fv_level_voxels(nx, id.level), shift);
    const int by = fv_bricks_along(fv_level_voxels(ny, id.level), shift);
    return offset + id.x + bx * (id.y + by * id.z);
}

// The inverse of fv_brick_index.
FV_INLINE FvBrickId fv_brick_id(int index, int nx, int ny, int nz, int shift) {
    FvBrickId id;
    id.level = 0;
    for (int count = fv_level_bricks(nx, ny, nz, shift, 0); index >= count && count > 0;
         count = fv_level_bricks(nx, ny, nz, shift, id.level)) {
        index -= count;
        id.level++;
    }
    const int bx = fv_bricks_along(fv_level_voxels(nx, id.level), shift);
    const int by = fv_bricks_along(fv_level_voxels(ny, id.level), shift);
    id.x = index % bx;
    id.y = (index / bx) % by;
    id.z = index / (bx * by);
    return id;
}

// Level-0 voxel of a brick's local voxel (0, 0, 0) along one axis.
FV_INLINE int fv_brick_origin(int b, int shift, int level) { return b << (shift + level); }

// Copies row (ly, lz) (B + 1 voxels along x) of level-0 brick `brick` from
// the flat lattice into slot `slot` of the pool, clamping at the lattice's
// last voxel, and sets the slot's byte in slot_periodic when a voxel of the
// row has a period. The byte is never cleared here: the caller zeroes it
// before filling a slot (a stale 1 would only cost speed: the ray caster
// would fetch the periods, all 0, and colour nothing). The OpenCL kernel
// fv_build_bricks and the twin's host loop both call this, so the two pools
// are bit-identical.
FV_INLINE void fv_brick_fill_row(FV_GLOBAL const float* values, FV_GLOBAL const float4* gradients,
                                 FV_GLOBAL const uchar* periods, int nx, int ny, int nz, int shift, int brick, int slot,
                                 int ly, int lz, FV_GLOBAL float* pool_values, FV_GLOBAL uint* pool_gradients,
                                 FV_GLOBAL uchar* pool_periods, FV_GLOBAL uchar* slot_periodic) {
    const int e = fv_slot_edge(shift);
    const FvBrickId id = fv_brick_id(brick, nx, ny, nz, shift);
    const int x0 = fv_brick_origin(id.x, shift, 0);
    const int y = min(fv_brick_origin(id.y, shift, 0) + ly, ny - 1);
    const int z = min(fv_brick_origin(id.z, shift, 0) + lz, nz - 1);
    const int row = nx * (y + ny * z);
    const int dst = slot * e * e * e + e * (ly + e * lz);
    int any_period = 0;
    for (int lx = 0; lx < e; ++lx) {
        const int src = row + min(x0 + lx, nx - 1);
        pool_values[dst + lx] = values[src];
        pool_gradients[dst + lx] = fv_pack_gradient(gradients[src]);
        pool_periods[dst + lx] = periods[src];
        any_period |= periods[src];
    }
    if (any_period) fv_flag_byte(slot_periodic + slot);
}

FV_NAMESPACE_END

#endif  // FV_SHARED_BRICK_H
