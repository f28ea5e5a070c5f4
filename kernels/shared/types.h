// Plain structs shared by the OpenCL kernels and the C++ twin.
//
// Rules (checked by static_asserts here and by the layout probe kernel in
// tests/layout_test.cpp): fixed-width fields only, float4 first, explicit
// padding, sizes a multiple of 16 bytes.
#ifndef FV_SHARED_TYPES_H
#define FV_SHARED_TYPES_H

#include "interop.h"

FV_NAMESPACE_BEGIN

#define FV_FORMULA_JULIA 0
#define FV_FORMULA_MANDELBROT 1

#define FV_FIELD_ESCAPE 0
#define FV_FIELD_DISTANCE 1

// Parameters of the fractal lattice: lattice point p (slice coordinates,
// p = box_min + i * spacing) maps to the 4D point x = origin + p.x*u + p.y*v + p.z*w.
typedef struct {
    float4 origin;
    float4 axis_u;
    float4 axis_v;
    float4 axis_w;
    float4 c;         // Julia constant (unused for Mandelbrot)
    float4 box_min;   // xyz: slice coordinates of voxel (0, 0, 0)
    float4 spacing;   // xyz: slice units between neighbouring voxels
    int dims_x;
    int dims_y;
    int dims_z;
    int max_iterations;
    float bailout;           // escape when |q| > bailout
    float period_tolerance;  // |q_{n+k} - q_n| below this closes a cycle of period k
    int max_period;          // longest cycle looked for; 0 disables period detection
    int formula;             // FV_FORMULA_*
    int field;               // FV_FIELD_*
    int pad0;
    int pad1;
    int pad2;
} FvFractalParams;
FV_STATIC_ASSERT(sizeof(FvFractalParams) == 160, "FvFractalParams layout");

#define FV_MAX_LIGHTS 4

#define FV_MODE_COMPOSITE 0
#define FV_MODE_MIP 1
#define FV_MODE_ISOSURFACE 2

#define FV_ORDER_FRONT_TO_BACK 0
#define FV_ORDER_BACK_TO_FRONT 1

#define FV_PROJECTION_PERSPECTIVE 0
#define FV_PROJECTION_ORTHOGRAPHIC 1

#define FV_SHADING_NONE 0
#define FV_SHADING_PHONG 1
#define FV_SHADING_BLINN_PHONG 2

// The ray caster's work-item covers a block of FV_PACKET_W x FV_PACKET_H
// pixels (one packet of rays, kernels/shared/raycast_lanes.h).
#define FV_PACKET_W 4
#define FV_PACKET_H 4

// Everything a ray needs, in one constant buffer.
//
// World space is the lattice's slice space. Voxel space has voxel (i, j, k) at
// integer coordinates: voxel = (world - world_min) * voxel_per_world.
typedef struct {
    float4 eye;              // perspective: ray origin; orthographic: image centre on the eye plane
    float4 forward;          // unit view direction
    float4 right;            // perspective: tan(fov/2)*aspect * unit right; orthographic: half width
    float4 up;               // perspective: tan(fov/2) * unit up; orthographic: half height
    float4 world_min;        // world position of voxel (0, 0, 0)
    float4 voxel_per_world;  // xyz: 1 / spacing
    float4 light_dir[FV_MAX_LIGHTS];    // unit, pointing towards the light
    float4 light_color[FV_MAX_LIGHTS];  // rgb * intensity
    int width;
    int height;
    int dims_x;
    int dims_y;
    int dims_z;
    int mode;         // FV_MODE_*
    int order;        // FV_ORDER_*
    int projection;   // FV_PROJECTION_*
    int num_lights;   // 0..FV_MAX_LIGHTS; 0 with headlight on means the headlight alone
    int headlight;    // 1: add a white light along -forward
    int shading;      // FV_SHADING_*
    int jitter;       // 1: deterministic per-pixel offset of the sample grid
    int lut_size;     // entries in the transfer-function table
    int palette_size; // 0 disables colouring interior voxels by period
    int skip_empty;   // 1: skip empty macro cells (composite mode; needs the occupancy table)
    int macro_shift;  // macro cells of 1 << macro_shift voxels per axis
    float step;               // sample spacing, in units of the smallest voxel spacing
    float ert_threshold;      // stop when accumulated opacity reaches this; >= 1 never stops
    float iso_value;          // isosurface mode: the field value of the surface
    float lut_min;            // field value of LUT entry 0
    float lut_scale;          // (lut_size - 1) / (lut_max - lut_min)
    float ambient;
    float diffuse;
    float specular;
    float shininess;
    float gradient_reference; // |gradient| (field units per voxel) that gets full shading
    float world_per_step;     // the smallest voxel spacing, world units: t counts it along every ray
    float pad3;
} FvRenderParams;
FV_STATIC_ASSERT(sizeof(FvRenderParams) == 96 + 128 + 64 + 48, "FvRenderParams layout");

// Bytes a device buffer that the kernels gather bytes from (pool periods,
// macro-cell occupancy) has after its last element: the packets gather a
// byte as the low byte of a 4-byte word (kernels/shared/interop.h).
#define FV_BYTE_GATHER_PAD 3

// The ray caster's marches: which one a frame takes follows from its mode and
// order. A build with -DFV_MARCH=<one of them> holds only that march, so that
// a render compiles only the code it runs (about half the ray caster each for
// the packets and the per-pixel marches); without FV_MARCH it holds them all.
#define FV_MARCH_PACKETS 1        // composite, front to back: packets of rays
#define FV_MARCH_BACK_TO_FRONT 2  // composite, back to front: per pixel
#define FV_MARCH_MIP 3
#define FV_MARCH_ISOSURFACE 4
FV_INLINE int fv_march_of(FV_CONSTANT const FvRenderParams* P) {
    if (P->mode == FV_MODE_MIP) return FV_MARCH_MIP;
    if (P->mode == FV_MODE_ISOSURFACE) return FV_MARCH_ISOSURFACE;
    return P->order == FV_ORDER_BACK_TO_FRONT ? FV_MARCH_BACK_TO_FRONT : FV_MARCH_PACKETS;
}

// One transfer-function table entry: rgb colour and extinction per voxel unit
// length (sigma = -ln(1 - opacity)), so any segment length L gets
// alpha = 1 - exp(-sigma * L): the step-size correction is exact.
typedef float4 FvLutEntry;


// --- multi-resolution volumes (kernels/shared/lod.h, docs/lod.md) ---

// A frame of the multi-resolution ray caster. Frame space is world space moved so that the eye
// is at its origin: the host holds positions in double and hands the kernels only these small
// offsets, so a view 1e-9 wide keeps float's relative precision.
typedef struct {
    float4 box_min;        // xyz: frame position of the lattice's voxel (0, 0, 0)
    float4 box_max;        // xyz: frame position of its last voxel
    float4 inv_spacing;    // xyz: level-0 voxels per frame unit
    float h0;              // the smallest level-0 spacing, frame units (t counts it at level 0)
    float lod_scale;       // level(t) = floor(log2(t * lod_scale)): 2^bias * pixel angle / h0
    int levels;            // levels of the pyramid, 0 finest; the last holds one brick per axis
    int brick_shift;       // bricks of 1 << brick_shift cells per axis, every level
    int cell_shift;        // occupancy cells of 1 << cell_shift voxels: 4^3 of them per brick
    int probe_misses;      // misses a ray records before it stops (1: stop at the first)
    int miss_capacity;     // entries of the miss list
    int skip_empty;        // 1: skip cells whose occupancy bit is clear
    int tile_x;            // the tile's first pixel in the image
    int tile_y;
    int tile_w;
    int tile_h;
} FvLodParams;
FV_STATIC_ASSERT(sizeof(FvLodParams) == 96, "FvLodParams layout");

// One level's window of the frame's page table: the bricks the frame's frustum can sample at
// this level (host/lod/lod_frame.h), `win_*` per axis from the window's first brick.
typedef struct {
    float4 origin;  // xyz: frame position of the window's first voxel (its first brick's origin)
    int win_x;      // bricks per axis; 0: the frame samples nothing at this level
    int win_y;
    int win_z;
    int offset;     // the window's first entry in the page table
    int lo_x;       // first and last voxel of the level, relative to the window's first voxel,
    int lo_y;       // clamped to a few voxels past the window (samples clamp to them)
    int lo_z;
    int hi_x;
    int hi_y;
    int hi_z;
    float scale;      // level-0 voxels per voxel of this level: 2^level
    float inv_scale;
} FvLodLevel;
FV_STATIC_ASSERT(sizeof(FvLodLevel) == 64, "FvLodLevel layout");

// A ray's state where it met its first missing brick, so that the next pass goes on from that
// sample instead of from the eye (kernels/shared/lod.h): the same operations on the same values,
// so the pixel's bits are those of one uninterrupted cast.
typedef struct {
    float4 rgba;   // accumulated before the missing sample, premultiplied
    int level;     // the sample's level; -1: cast from the eye
    int k;         // the sample's segment in that level's shell
    uint samples;  // the counts so far
    uint skipped;
} FvLodResume;
FV_STATIC_ASSERT(sizeof(FvLodResume) == 32, "FvLodResume layout");

FV_NAMESPACE_END

#endif  // FV_SHARED_TYPES_H
