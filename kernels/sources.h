#pragma once
// OpenCL C sources embedded at build time (see cmake/embed_kernel.cmake).
namespace fracvol::kernels {
// fractal.cl, gradient.cl, brick.cl, macro_grid.cl and kernel_path.cl in one program
extern const char* const kvolumeSource;
extern const char* const kraycastSource;
extern const char* const klayout_probeSource;
extern const char* const kkernel_pathSource;
extern const char* const klodSource;
}  // namespace fracvol::kernels
