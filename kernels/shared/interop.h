// The one dialect switch between OpenCL C and C++.
//
// Everything under kernels/shared/ is compiled twice: by PoCL as OpenCL C 1.2
// for the device, and by g++ as C++20 for the host twin (host/reference). This
// header is the only place that asks which one it is; the rest of the shared
// code is written once against the names defined here.
#ifndef FV_SHARED_INTEROP_H
#define FV_SHARED_INTEROP_H

#if defined(__OPENCL_C_VERSION__) || defined(__OPENCL_VERSION__)
#define FV_DEVICE 1
#pragma OPENCL FP_CONTRACT OFF
#define FV_GLOBAL __global
#define FV_CONSTANT __constant
// Every shared function is inlined, whatever the compiler's own judgement:
// none survives as a call that passes lanes (float16, int16) by value, so the
// calling convention for vectors wider than the target's registers never
// matters. The build-time kernel check proves it (cmake/check_kernel.cmake:
// no function but the kernels is left in the object, even at -O0). The ray
// caster's per-step helpers were measured faster so, too (bench/README.md).
#define FV_INLINE inline __attribute__((always_inline))
// Clang's -Wpsabi reports every call with a 512-bit vector argument on targets
// without AVX-512, before inlining, calls to always-inlined functions and
// OpenCL builtins included. Neither is a call at run time: the helpers are
// inlined (above) and the builtins come from PoCL's kernel library for the
// same target, linked into the same module. So the warning says nothing here.
#pragma clang diagnostic ignored "-Wpsabi"
#define FV_STATIC_ASSERT(cond, msg)
#define FV_NAMESPACE_BEGIN
#define FV_NAMESPACE_END

// Fractal lanes: each work-item iterates FV_LANES voxels at once in explicit
// vector types, because PoCL cannot vectorise the data-dependent escape loop
// across work-items by itself.
#ifndef FV_LANES
#define FV_LANES 16
#endif
#if FV_LANES == 16
typedef float16 fv_lanef;
typedef int16 fv_lanei;
#define FV_LANE_INDEX ((float16)(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15))
#elif FV_LANES == 8
typedef float8 fv_lanef;
typedef int8 fv_lanei;
#define FV_LANE_INDEX ((float8)(0, 1, 2, 3, 4, 5, 6, 7))
#else
#error "FV_LANES must be 8 or 16"
#endif
// Vector comparisons yield -1 (all bits) for true; select() tests the MSB.
#define FV_MASK_TRUE ((fv_lanei)(-1))

// Which ISA-specific branches this build takes (the kernel path): the
// compiler defines the target's feature macros (PoCL compiles for the CPU it
// runs on, or for POCL_LLVM_CPU_NAME). Every other device, and any device
// with -DFV_PORTABLE, compiles the portable code. fv_kernel_path() reports it
// (kernels/kernel_path.cl), so a user and a benchmark know what ran.
#define FV_KERNEL_PATH_PORTABLE 0
#define FV_KERNEL_PATH_AVX2 1
#define FV_KERNEL_PATH_AVX512 2
#if defined(__AVX512F__) && defined(__AVX512DQ__) && !defined(FV_PORTABLE)
#define FV_KERNEL_PATH FV_KERNEL_PATH_AVX512
#elif defined(__AVX2__) && !defined(FV_PORTABLE)
#define FV_KERNEL_PATH FV_KERNEL_PATH_AVX2
#else
#define FV_KERNEL_PATH FV_KERNEL_PATH_PORTABLE
#endif

// any() of PoCL 3.1 tests the lanes one by one with a branch each (up to 16
// data-dependent branches per call in the escape loop); an or-tree of halves
// is branch-free, but LLVM keeps it as seven dependent extracts, ors and
// shuffles. On AVX-512 the sign bits go to a mask register in one
// instruction (vpmovd2m) and a test: the ray caster, which asks at least
// three times per step, took 0.95x as long (bench/README.md). On AVX2 the
// halves are or-ed and their sign bits moved to a general register
// (vmovmskps). The portable path keeps the or-tree.
#if FV_KERNEL_PATH == FV_KERNEL_PATH_AVX512 && FV_LANES == 16
FV_INLINE int fv_any(int16 m) { return __builtin_ia32_cvtd2mask512(m) != 0; }
#elif FV_KERNEL_PATH == FV_KERNEL_PATH_AVX2 && FV_LANES == 16
FV_INLINE int fv_any(int16 m) { return __builtin_ia32_movmskps256(as_float8(m.lo | m.hi)) != 0; }
#elif FV_KERNEL_PATH == FV_KERNEL_PATH_AVX2
FV_INLINE int fv_any(int8 m) { return __builtin_ia32_movmskps256(as_float8(m)) != 0; }
#elif FV_LANES == 16
FV_INLINE int fv_any(int16 m) {
    int8 h8 = m.lo | m.hi;
    int4 h4 = h8.lo | h8.hi;
    int2 h2 = h4.lo | h4.hi;
    return (h2.x | h2.y) < 0;
}
#else
FV_INLINE int fv_any(int8 m) {
    int4 h4 = m.lo | m.hi;
    int2 h2 = h4.lo | h4.hi;
    return (h2.x | h2.y) < 0;
}
#endif
#define FV_ANY(m) fv_any(m)
#define FV_LANEF(x) ((fv_lanef)(x))
#define FV_LANEI(x) ((fv_lanei)(x))
#if FV_LANES == 16
#define FV_CONVERT_LANEF(x) convert_float16(x)
#else
#define FV_CONVERT_LANEF(x) convert_float8(x)
#endif
#define FV_INFINITY INFINITY
#if FV_LANES == 16
#define FV_AS_LANEI(x) as_int16(x)
#define FV_AS_LANEF(x) as_float16(x)
#else
#define FV_AS_LANEI(x) as_int8(x)
#define FV_AS_LANEF(x) as_float8(x)
#endif

// Lanes for the packet ray caster (kernels/shared/raycast_lanes.h): unsigned
// lanes, conversions, horizontal reductions, one element per lane gathered
// from global memory, and lanes spilled to a private array.
// AVX-512 and AVX2 targets: the gather instructions, through clang's target
// builtins: one instruction per 16 (AVX-512) or 8 (AVX2) lanes instead of 16
// index extracts, loads and inserts.
#if FV_KERNEL_PATH == FV_KERNEL_PATH_AVX512
#define FV_HW_GATHER_I(p, i) __builtin_ia32_gathersiv16si((int16)(0), (const void*)(size_t)(p), (i), (ushort)0xffff, 4)
// The 4-byte words at byte offsets i (scale 1), for gathers of bytes: the
// buffer needs FV_BYTE_GATHER_PAD readable bytes after its last element.
#define FV_HW_GATHER_BYTE_WORDS(p, i) \
    __builtin_ia32_gathersiv16si((int16)(0), (const void*)(size_t)(p), (i), (ushort)0xffff, 1)
// p[i] and p[i + 1] (4-byte elements) of 16 lanes as 16 8-byte elements: two
// gathers of 8 instead of two of 16 (the cost goes with the element count)
#define FV_HW_GATHER_PAIRS(p, i, out_lo, out_hi)                                                               \
    do {                                                                                                       \
        const float16 a_ = as_float16(                                                                         \
            __builtin_ia32_gathersiv8di((long8)(0), (const void*)(size_t)(p), (i).lo, (uchar)0xff, 4));        \
        const float16 b_ = as_float16(                                                                         \
            __builtin_ia32_gathersiv8di((long8)(0), (const void*)(size_t)(p), (i).hi, (uchar)0xff, 4));        \
        *(out_lo) = (float16)(a_.even, b_.even);                                                               \
        *(out_hi) = (float16)(a_.odd, b_.odd);                                                                 \
    } while (0)
#elif FV_KERNEL_PATH == FV_KERNEL_PATH_AVX2 && FV_LANES == 16
// vpgatherdd of 8 lanes, twice (all lanes enabled: the mask is all ones)
#define FV_AVX2_GATHER8(p, i8, scale) \
    __builtin_ia32_gatherd_d256((int8)(0), (const int*)(size_t)(p), (i8), (int8)(-1), (scale))
#define FV_HW_GATHER_I(p, i) ((int16)(FV_AVX2_GATHER8(p, (i).lo, 4), FV_AVX2_GATHER8(p, (i).hi, 4)))
#define FV_HW_GATHER_BYTE_WORDS(p, i) ((int16)(FV_AVX2_GATHER8(p, (i).lo, 1), FV_AVX2_GATHER8(p, (i).hi, 1)))
// pairs as 8-byte elements: four vpgatherdq of 4 (16 elements instead of 32)
#define FV_AVX2_GATHER4Q(p, i4) \
    as_float8(__builtin_ia32_gatherd_q256((long4)(0), (const long*)(size_t)(p), (i4), (long4)(-1), 4))
#define FV_HW_GATHER_PAIRS(p, i, out_lo, out_hi)                                                               \
    do {                                                                                                       \
        const float8 a_ = FV_AVX2_GATHER4Q(p, (i).lo.lo), b_ = FV_AVX2_GATHER4Q(p, (i).lo.hi);                 \
        const float8 c_ = FV_AVX2_GATHER4Q(p, (i).hi.lo), d_ = FV_AVX2_GATHER4Q(p, (i).hi.hi);                 \
        *(out_lo) = (float16)(a_.even, b_.even, c_.even, d_.even);                                             \
        *(out_hi) = (float16)(a_.odd, b_.odd, c_.odd, d_.odd);                                                 \
    } while (0)
#endif
// Horizontal min and max of 8 lanes (the 16-lane forms fold their halves first).
FV_INLINE int fv_hmin8(int8 v) {
    int4 b = min(v.lo, v.hi);
    int2 c = min(b.lo, b.hi);
    return min(c.x, c.y);
}
FV_INLINE int fv_hmax8(int8 v) {
    int4 b = max(v.lo, v.hi);
    int2 c = max(b.lo, b.hi);
    return max(c.x, c.y);
}
#if FV_LANES == 16
typedef uint16 fv_laneu;
#define FV_CONVERT_LANEI(x) convert_int16(x)
#define FV_AS_LANEU(x) as_uint16(x)
#define FV_LANE_STORE(v, arr) vstore16((v), 0, (arr))
#define FV_GATHER_LANES(T, p, i)                                                                              \
    ((T)((p)[(i).s0], (p)[(i).s1], (p)[(i).s2], (p)[(i).s3], (p)[(i).s4], (p)[(i).s5], (p)[(i).s6], (p)[(i).s7], \
         (p)[(i).s8], (p)[(i).s9], (p)[(i).sa], (p)[(i).sb], (p)[(i).sc], (p)[(i).sd], (p)[(i).se], (p)[(i).sf]))
#define FV_GATHER_MEMBER(T, p, i, m)                                                                          \
    ((T)((p)[(i).s0].m, (p)[(i).s1].m, (p)[(i).s2].m, (p)[(i).s3].m, (p)[(i).s4].m, (p)[(i).s5].m,             \
         (p)[(i).s6].m, (p)[(i).s7].m, (p)[(i).s8].m, (p)[(i).s9].m, (p)[(i).sa].m, (p)[(i).sb].m,             \
         (p)[(i).sc].m, (p)[(i).sd].m, (p)[(i).se].m, (p)[(i).sf].m))
FV_INLINE int fv_hmin_lanes(int16 v) { return fv_hmin8(min(v.lo, v.hi)); }
FV_INLINE int fv_hmax_lanes(int16 v) { return fv_hmax8(max(v.lo, v.hi)); }
// Portable pair gathers: q0..q15 = p[i.sN], p[i.sN + 1] as T2 (vload2), and
// one component of all sixteen as a vector literal's elements.
#define FV_LOAD_PAIRS_16(T2, p, i)                                                                         \
    const T2 q0 = vload2(0, (p) + (i).s0), q1 = vload2(0, (p) + (i).s1), q2 = vload2(0, (p) + (i).s2),      \
             q3 = vload2(0, (p) + (i).s3), q4 = vload2(0, (p) + (i).s4), q5 = vload2(0, (p) + (i).s5),      \
             q6 = vload2(0, (p) + (i).s6), q7 = vload2(0, (p) + (i).s7), q8 = vload2(0, (p) + (i).s8),      \
             q9 = vload2(0, (p) + (i).s9), q10 = vload2(0, (p) + (i).sa), q11 = vload2(0, (p) + (i).sb),    \
             q12 = vload2(0, (p) + (i).sc), q13 = vload2(0, (p) + (i).sd), q14 = vload2(0, (p) + (i).se),   \
             q15 = vload2(0, (p) + (i).sf)
#define FV_PAIR_COMPONENT_16(c)                                                                         \
    (q0.c, q1.c, q2.c, q3.c, q4.c, q5.c, q6.c, q7.c, q8.c, q9.c, q10.c, q11.c, q12.c, q13.c, q14.c, q15.c)
// Gathers of the two neighbours p[i] and p[i + 1] of each lane with one
// 8-byte load per lane (the x-neighbours of a trilinear cell are adjacent).
FV_INLINE void fv_gather_pair_f(__global const float* p, int16 i, float16* lo, float16* hi) {
#ifdef FV_HW_GATHER_PAIRS
    FV_HW_GATHER_PAIRS(p, i, lo, hi);
#else
    FV_LOAD_PAIRS_16(float2, p, i);
    *lo = (float16)FV_PAIR_COMPONENT_16(x);
    *hi = (float16)FV_PAIR_COMPONENT_16(y);
#endif
}
// The same for 32-bit words: moved as floats, never computed with, so their bits are kept.
FV_INLINE void fv_gather_pair_u(__global const uint* p, int16 i, uint16* lo, uint16* hi) {
    float16 lo_f, hi_f;
    fv_gather_pair_f((__global const float*)p, i, &lo_f, &hi_f);
    *lo = as_uint16(lo_f);
    *hi = as_uint16(hi_f);
}
FV_INLINE void fv_gather_pair_uc(__global const uchar* p, int16 i, int16* lo, int16* hi) {
#if defined(FV_HW_GATHER_I)
    const int16 w = FV_HW_GATHER_BYTE_WORDS(p, i);
    *lo = w & 0xff;
    *hi = (w >> 8) & 0xff;
#else
    FV_LOAD_PAIRS_16(uchar2, p, i);
    *lo = convert_int16((uchar16)FV_PAIR_COMPONENT_16(x));
    *hi = convert_int16((uchar16)FV_PAIR_COMPONENT_16(y));
#endif
}
#else
typedef uint8 fv_laneu;
#define FV_CONVERT_LANEI(x) convert_int8(x)
#define FV_AS_LANEU(x) as_uint8(x)
#define FV_LANE_STORE(v, arr) vstore8((v), 0, (arr))
#define FV_GATHER_LANES(T, p, i) \
    ((T)((p)[(i).s0], (p)[(i).s1], (p)[(i).s2], (p)[(i).s3], (p)[(i).s4], (p)[(i).s5], (p)[(i).s6], (p)[(i).s7]))
#define FV_GATHER_MEMBER(T, p, i, m)                                                                   \
    ((T)((p)[(i).s0].m, (p)[(i).s1].m, (p)[(i).s2].m, (p)[(i).s3].m, (p)[(i).s4].m, (p)[(i).s5].m,      \
         (p)[(i).s6].m, (p)[(i).s7].m))
FV_INLINE int fv_hmin_lanes(int8 v) { return fv_hmin8(v); }
FV_INLINE int fv_hmax_lanes(int8 v) { return fv_hmax8(v); }
#endif
#if defined(FV_HW_GATHER_I) && FV_LANES == 16
#define FV_GATHERI(p, i) FV_HW_GATHER_I(p, i)
// bytes as the low byte of a 4-byte word (FV_BYTE_GATHER_PAD)
#define FV_GATHER_BYTES(p, i) (FV_HW_GATHER_BYTE_WORDS(p, i) & 0xff)
// member m of float4 elements: one 4-byte gather from the member's address
#define FV_GATHER4(p, i, m) as_float16(FV_HW_GATHER_I((__global const int*)(p) + FV_FLOAT4_INDEX_##m, (i) * 4))
#define FV_FLOAT4_INDEX_x 0
#define FV_FLOAT4_INDEX_y 1
#define FV_FLOAT4_INDEX_z 2
#define FV_FLOAT4_INDEX_w 3
#else
#define FV_GATHERI(p, i) FV_GATHER_LANES(fv_lanei, p, i)
#define FV_GATHER_BYTES(p, i) FV_GATHER_LANES(fv_lanei, p, i)
#define FV_GATHER4(p, i, m) FV_GATHER_MEMBER(fv_lanef, p, i, m)
#endif
#define fv_lanes_rsqrt(x) native_rsqrt(x)
#define fv_as_float(x) as_float(x)
#define fv_as_int(x) as_int(x)
#define FV_INT_MAX INT_MAX
#define make_float4(x, y, z, w) ((float4)((x), (y), (z), (w)))
// Per-sample transcendental functions of the ray caster: the native_ forms,
// whose few-ulp error is far below the twin tolerance (1e-4) and which PoCL
// inlines instead of calling its correctly rounded library routines.
#define fv_exp(x) native_exp(x)
#define fv_powr(x, y) native_exp2((y) * native_log2(x))
// normalize()/length() guard against overflow with rescaling; shading vectors
// are of moderate size, so the plain forms do.
#define fv_normalize(v) ((v) * native_rsqrt(dot((v), (v))))
#define fv_length(v) sqrt(dot((v), (v)))
// Per-brick flags and status bits written by many work-items: a byte store
// only when the flag is still clear (keeps cache lines shared), an atomic or.
#define fv_flag_byte(p) \
    do {                \
        if (!*(p)) *(p) = 1; \
    } while (0)
#define fv_status_or(p, bit) atomic_or((p), (bit))
#define fv_atomic_xchg_u(p, v) atomic_xchg((p), (v))
#define fv_atomic_inc_u(p) atomic_inc(p)
// A hint to load p's cache line; no effect on results (clang's builtin, which
// PoCL's compiler lowers to prefetcht0).
#define FV_PREFETCH(p) __builtin_prefetch(p)

#else  // C++ host twin

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

#define FV_DEVICE 0
#define FV_GLOBAL
#define FV_CONSTANT
#define FV_INLINE inline
#define FV_STATIC_ASSERT(cond, msg) static_assert(cond, msg)
#define FV_NAMESPACE_BEGIN namespace fracvol::shared {
#define FV_NAMESPACE_END }

namespace fracvol::shared {

using uint = std::uint32_t;
using uchar = std::uint8_t;

// OpenCL's float4: 16 bytes, 16-byte aligned, component-wise arithmetic.
struct alignas(16) float4 {
    float x = 0, y = 0, z = 0, w = 0;
};
inline float4 make_float4(float x, float y, float z, float w) { return float4{x, y, z, w}; }
inline float4 operator+(float4 a, float4 b) { return {a.x + b.x, a.y + b.y, a.z + b.z, a.w + b.w}; }
inline float4 operator-(float4 a, float4 b) { return {a.x - b.x, a.y - b.y, a.z - b.z, a.w - b.w}; }
inline float4 operator-(float4 a) { return {-a.x, -a.y, -a.z, -a.w}; }
inline float4 operator*(float4 a, float4 b) { return {a.x * b.x, a.y * b.y, a.z * b.z, a.w * b.w}; }
inline float4 operator*(float4 a, float s) { return {a.x * s, a.y * s, a.z * s, a.w * s}; }
inline float4 operator*(float s, float4 a) { return a * s; }
inline float4 operator/(float4 a, float s) { return {a.x / s, a.y / s, a.z / s, a.w / s}; }
inline float4& operator+=(float4& a, float4 b) { return a = a + b; }
inline float4& operator-=(float4& a, float4 b) { return a = a - b; }
inline float4& operator*=(float4& a, float s) { return a = a * s; }
// OpenCL's geometric functions on float4 use all four components.
inline float dot(float4 a, float4 b) { return a.x * b.x + a.y * b.y + a.z * b.z + a.w * b.w; }
inline float length(float4 a) { return std::sqrt(dot(a, a)); }
inline float4 normalize(float4 a) { return a / length(a); }
inline float4 cross(float4 a, float4 b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x, 0.0f};
}
inline float4 mix(float4 a, float4 b, float t) { return a + (b - a) * t; }
inline float mix(float a, float b, float t) { return a + (b - a) * t; }
inline float clamp(float x, float lo, float hi) { return std::min(std::max(x, lo), hi); }
inline int clamp(int x, int lo, int hi) { return std::min(std::max(x, lo), hi); }
// OpenCL's fmin/fmax (a NaN operand yields the other), inline: the libm calls
// were 7% of the twin's instructions.
inline float fmin(float a, float b) { return (b < a || a != a) ? b : a; }
inline float fmax(float a, float b) { return (b > a || a != a) ? b : a; }
inline double fmin(double a, double b) { return (b < a || a != a) ? b : a; }
inline double fmax(double a, double b) { return (b > a || a != a) ? b : a; }
inline float4 fmin(float4 a, float4 b) {
    return {fmin(a.x, b.x), fmin(a.y, b.y), fmin(a.z, b.z), fmin(a.w, b.w)};
}
inline float4 fmax(float4 a, float4 b) {
    return {fmax(a.x, b.x), fmax(a.y, b.y), fmax(a.z, b.z), fmax(a.w, b.w)};
}
inline int min(int a, int b) { return std::min(a, b); }
inline int max(int a, int b) { return std::max(a, b); }
using std::ceil;
using std::exp;
using std::fabs;
using std::ilogb;
using std::isinf;
using std::ldexp;
using std::rint;
using std::floor;
using std::fma;
using std::isnan;
using std::log;
using std::log2;
using std::pow;
using std::sqrt;

// Fractal lanes on the host are single voxels.
using fv_lanef = float;
using fv_lanei = int;
#define FV_LANES 1
#define FV_LANE_INDEX 0.0f
#define FV_MASK_TRUE 1
#define FV_ANY(m) ((m) != 0)
#define FV_LANEF(x) (static_cast<float>(x))
#define FV_LANEI(x) (static_cast<int>(x))
#define FV_CONVERT_LANEF(x) (static_cast<float>(x))
inline int FV_AS_LANEI(float x) { return std::bit_cast<int>(x); }
inline float FV_AS_LANEF(int x) { return std::bit_cast<float>(x); }
#define FV_INFINITY (std::numeric_limits<float>::infinity())
inline float select(float a, float b, int c) { return c ? b : a; }
inline float fv_exp(float x) { return std::exp(x); }
inline float fv_powr(float x, float y) { return std::pow(x, y); }
inline float4 fv_normalize(float4 v) { return v * (1.0f / std::sqrt(dot(v, v))); }
inline float fv_length(float4 v) { return std::sqrt(dot(v, v)); }
inline int select(int a, int b, int c) { return c ? b : a; }
inline uint select(uint a, uint b, int c) { return c ? b : a; }
// Packet lanes of the ray caster on the host: one ray.
using fv_laneu = uint;
#define FV_CONVERT_LANEI(x) (static_cast<int>(x))
inline uint FV_AS_LANEU(int x) { return static_cast<uint>(x); }
inline int FV_AS_LANEI(uint x) { return static_cast<int>(x); }
#define FV_LANE_STORE(v, arr) ((arr)[0] = (v))
#define FV_GATHERI(p, i) (static_cast<int>((p)[i]))
#define FV_GATHER_BYTES(p, i) (static_cast<int>((p)[i]))
#define FV_GATHER4(p, i, m) ((p)[i].m)
inline void fv_gather_pair_f(const float* p, int i, float* lo, float* hi) {
    *lo = p[i];
    *hi = p[i + 1];
}
inline void fv_gather_pair_u(const uint* p, int i, uint* lo, uint* hi) {
    *lo = p[i];
    *hi = p[i + 1];
}
inline void fv_gather_pair_uc(const uchar* p, int i, int* lo, int* hi) {
    *lo = p[i];
    *hi = p[i + 1];
}
inline int fv_hmin_lanes(int v) { return v; }
inline int fv_hmax_lanes(int v) { return v; }
inline float fv_lanes_rsqrt(float x) { return 1.0f / std::sqrt(x); }
inline float fv_as_float(int x) { return std::bit_cast<float>(x); }
inline int fv_as_int(float x) { return std::bit_cast<int>(x); }
#define FV_INT_MAX (std::numeric_limits<int>::max())
// The same flags from the twin's host threads: relaxed atomics, so the
// concurrent stores are defined behaviour.
inline void fv_flag_byte(uchar* p) {
    if (!__atomic_load_n(p, __ATOMIC_RELAXED)) __atomic_store_n(p, uchar{1}, __ATOMIC_RELAXED);
}
inline void fv_status_or(uint* p, uint bit) { __atomic_fetch_or(p, bit, __ATOMIC_RELAXED); }
inline uint fv_atomic_xchg_u(uint* p, uint v) { return __atomic_exchange_n(p, v, __ATOMIC_RELAXED); }
inline uint fv_atomic_inc_u(uint* p) { return __atomic_fetch_add(p, 1u, __ATOMIC_RELAXED); }
#define FV_PREFETCH(p) __builtin_prefetch(p)

}  // namespace fracvol::shared

#endif  // dialect

#endif  // FV_SHARED_INTEROP_H
