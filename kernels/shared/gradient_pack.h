// The brick pool's gradient format (kernels/shared/brick.h fills it,
// kernels/shared/volume.h and the packet ray caster read it).
#ifndef FV_SHARED_GRADIENT_PACK_H
#define FV_SHARED_GRADIENT_PACK_H

#include "interop.h"

FV_NAMESPACE_BEGIN

// Gradients in the pool: 32 bits per voxel, a shared exponent and three 9-bit
// mantissas, because shading gathers eight gradients per sample and a float4
// each made those gathers the largest cost of a shaded frame (4 bytes
// instead of 16 per voxel, one load instead of four). Bits 0-8, 9-17, 18-26:
// q + 256 with q in [-255, 255]; bits 27-31: E; g = q * 2^(E - 32). The
// largest component keeps 8 bits: each component is within 1/255 of the
// largest, the direction within 0.4 degrees. Components below 2^-9 of the
// largest round to 0; gradients below 2^-24 and any with a NaN or infinite
// component become 0; beyond 2^7 they saturate.
#define FV_GRADIENT_ZERO (256u | (256u << 9) | (256u << 18))

// scale = 2^(8 - e): g * scale is ldexp(g, 8 - e) exactly (a power of two, |g| < 2^e)
FV_INLINE uint fv_pack_gradient_axis(float g, float scale) {
    const int q = clamp((int)rint(g * scale), -255, 255);
    return (uint)(q + 256);
}

FV_INLINE uint fv_pack_gradient(float4 g) {
    const float m = fmax(fmax(fabs(g.x), fabs(g.y)), fabs(g.z));
    if (isnan(g.x) || isnan(g.y) || isnan(g.z) || isinf(m) || !(m >= 5.9604645e-8f)) return FV_GRADIENT_ZERO;
    // m (1 + 2^-9) < 2^e, so no mantissa rounds up to 256; the exponent is read from the bits of
    // the normal float m (1 + 2^-9) (ilogb's value, without the library call per voxel)
    const int e = min(((fv_as_int(m * 1.001953125f) >> 23) & 255) - 127 + 1, 7);
    const float scale = fv_as_float((127 + 8 - e) << 23);
    return fv_pack_gradient_axis(g.x, scale) | (fv_pack_gradient_axis(g.y, scale) << 9) |
           (fv_pack_gradient_axis(g.z, scale) << 18) | ((uint)(e + 24) << 27);
}

// Decoding, lane-wise (a single word in the twin), for the packet ray
// caster's weighted sum: the scale 2^(E - 32) and the biased mantissa
// q + 256 of an axis (0, 1, 2) as a float; g = scale * (biased - 256).
#define FV_GRADIENT_BIAS 256.0f
FV_INLINE fv_lanef fv_gradient_scale_lanes(fv_laneu w) { return FV_AS_LANEF(FV_AS_LANEI((w >> 27) + 95u) << 23); }
FV_INLINE fv_lanef fv_gradient_biased_lanes(fv_laneu w, int axis) {
    return FV_CONVERT_LANEF(FV_AS_LANEI((w >> (9 * axis)) & 511u));
}

// One packed gradient.
FV_INLINE float4 fv_unpack_gradient(uint w) {
    const float scale = fv_as_float((int)((w >> 27) + 95u) << 23);
    return make_float4((float)((int)(w & 511u) - 256) * scale, (float)((int)((w >> 9) & 511u) - 256) * scale,
                       (float)((int)((w >> 18) & 511u) - 256) * scale, 0.0f);
}

FV_NAMESPACE_END

#endif  // FV_SHARED_GRADIENT_PACK_H
