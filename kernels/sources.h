#pragma once
// OpenCL C sources embedded at build time (see cmake/embed_kernel.cmake).
namespace fracvol::kernels {
extern const char* const kfractalSource;
extern const char* const kgradientSource;
extern const char* const kraycastSource;
extern const char* const klayout_probeSource;
extern const char* const kmacro_gridSource;
extern const char* const kbrickSource;
extern const char* const kkernel_pathSource;
}  // namespace fracvol::kernels
