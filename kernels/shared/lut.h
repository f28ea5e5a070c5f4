// The transfer-function table as the kernels read it: per entry r, g, b and
// extinction sigma (FvLutEntry) as IEEE binary16, two to a 32-bit word:
// word 2i = r | g << 16, word 2i + 1 = b | sigma << 16.
//
// Why: a sample blends entries i and i + 1. At 8 bytes an entry the two are
// one 16-byte read per lane, half the gathered elements of float4 entries;
// after the volume reads the table gathers were the largest stall of a
// packet step. The host bakes the float4 table already rounded to binary16
// (bakeTransferFunction) and packs it exactly (packLut), so both forms hold
// the same numbers. Every entry is >= 0 and finite (colours in [0, 1],
// sigma <= -ln(1e-6)), so the sign bit is never set and no Inf or NaN occurs.
#ifndef FV_SHARED_LUT_H
#define FV_SHARED_LUT_H

#include "interop.h"
#include "types.h"

FV_NAMESPACE_BEGIN

#define FV_LUT_WORDS_PER_ENTRY 2

// binary16 bits in the low 16 bits of h (sign clear) -> float, exactly.
// Normal halves by moving exponent and mantissa into place; subnormal ones
// (and 0) through an integer conversion, so no float denormal is formed for
// a device that flushes them to zero.
FV_INLINE float fv_half_to_float(uint h) {
    const uint m = h & 0x7fffu;
    return m < 0x0400u ? (float)m * 0x1p-24f : fv_as_float((int)((m << 13) + 0x38000000u));
}

FV_INLINE fv_lanef fv_half_to_float_lanes(fv_laneu h) {
    const fv_laneu m = h & 0x7fffu;
    return select(FV_AS_LANEF(FV_AS_LANEI((m << 13) + 0x38000000u)), FV_CONVERT_LANEF(FV_AS_LANEI(m)) * 0x1p-24f,
                  FV_AS_LANEI(m) < 0x0400);
}

// Entry i as float4 (r, g, b, sigma): the per-pixel modes.
FV_INLINE FvLutEntry fv_lut_entry(FV_GLOBAL const uint* lut, int i) {
    const uint rg = lut[FV_LUT_WORDS_PER_ENTRY * i], bs = lut[FV_LUT_WORDS_PER_ENTRY * i + 1];
    return make_float4(fv_half_to_float(rg), fv_half_to_float(rg >> 16), fv_half_to_float(bs),
                       fv_half_to_float(bs >> 16));
}

// Entries i and i + 1 of each lane, one 16-byte read per lane: out[0..3] =
// r, g, b, sigma of entry i, out[4..7] those of entry i + 1.
FV_INLINE void fv_lut_pair_lanes(FV_GLOBAL const uint* lut, fv_lanei i, fv_lanef* out) {
    const fv_lanei w = i * FV_LUT_WORDS_PER_ENTRY;
    fv_laneu rg0, bs0, rg1, bs1;
    fv_gather_pair_u(lut, w, &rg0, &bs0);
    fv_gather_pair_u(lut, w + FV_LUT_WORDS_PER_ENTRY, &rg1, &bs1);
    out[0] = fv_half_to_float_lanes(rg0);
    out[1] = fv_half_to_float_lanes(rg0 >> 16);
    out[2] = fv_half_to_float_lanes(bs0);
    out[3] = fv_half_to_float_lanes(bs0 >> 16);
    out[4] = fv_half_to_float_lanes(rg1);
    out[5] = fv_half_to_float_lanes(rg1 >> 16);
    out[6] = fv_half_to_float_lanes(bs1);
    out[7] = fv_half_to_float_lanes(bs1 >> 16);
}

FV_NAMESPACE_END

#endif  // FV_SHARED_LUT_H
