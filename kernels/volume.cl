// The volume kernels (lattice, gradients, bricks, macro cells, kernel path)
// as one program: one compile of the OpenCL C header and one link with the
// device's kernel library instead of five, 0.5 s less of a cold first render
// (bench/README.md). Each stays in its own file.
#include "fractal.cl"
#include "gradient.cl"
#include "brick.cl"
#include "brick_source.cl"
#include "macro_grid.cl"
#include "kernel_path.cl"
