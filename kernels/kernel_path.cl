// Reports which ISA-specific branches of the shared code this device's
// compiler takes (FV_KERNEL_PATH of shared/interop.h), so that the host can
// name the kernel path in `fracvol devices` and in --stats-json. Every other
// program is built with the same options for the same device, so it takes
// the same path.
#include "shared/interop.h"

__kernel void fv_kernel_path(__global uint* out) { out[0] = FV_KERNEL_PATH; }
