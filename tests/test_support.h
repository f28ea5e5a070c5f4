#pragma once
// Shared helpers for the renderer tests: backends, synthetic lattices and
// scenes with known answers, and image comparison that writes EXRs on failure.
#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <string>

#include "host/render/backend.h"
#include "host/scene/scene.h"

namespace fracvol::test {

std::unique_ptr<RenderBackend> openclBackend();  // fails the test (throws) without a device
std::unique_ptr<RenderBackend> referenceBackend();

// A lattice of dims with value f(x, y, z) at voxel (x, y, z), periods 0.
HostLattice syntheticLattice(std::array<int, 3> dims, const std::function<float(int, int, int)>& f);

// A scene for synthetic lattices: world = voxel coordinates (box [0, dims-1]),
// orthographic camera looking along +z from z = -10, one pixel per voxel
// column over x in [0, dims_x-1] and y in [0, dims_y-1] (pixel (i, j) is the
// ray through voxel column x = dims_x-1-i, y = dims_y-1-j: the camera looks
// along +z with y up, so x runs right to left), no shading, early
// termination off, a grey transfer function of constant opacity `opacity`.
Scene syntheticScene(std::array<int, 3> dims, double opacity);

// The built-in default scene, shrunk for tests.
Scene smallDefaultScene(int lattice_n, int image_n);
// The twin's lattice of s's fractal, to hand to other backends.
HostLattice fractalLattice(const Scene& s);

// Empty-space skipping fixtures (world = voxel coordinates, as syntheticScene,
// but a perspective camera looking obliquely, so rays cross cells on all axes).
// A few small spheres in a large empty box: value 1 - d/r inside sphere of
// radius r, 0 outside; the transfer function is transparent below 0.05.
HostLattice sparseSpheresLattice(int n);
Scene sparseSpheresScene(int n, int image_n);
// Nothing skippable: a field in [0.2, 0.8] everywhere, every value faintly opaque.
HostLattice denseLattice(int n);
Scene denseScene(int n, int image_n);
// The dense field with its 9^3 corner voxels at -1, transparent (the one empty
// macro cell of 8 voxels), and a transfer function over [-1, 1] that is
// faintly opaque from -0.5 up: skipping does its lookups everywhere.
HostLattice denseLatticeWithEmptyCorner(int n);
Scene denseSceneWithEmptyCorner(int n, int image_n);

// The larger of a running worst error and a new one, a NaN counting as infinitely bad:
// std::max(worst, NaN) keeps `worst`, so a NaN error would vanish from a check.
inline double worseOf(double worst, double error) { return std::isnan(error) ? INFINITY : std::max(worst, error); }

// A NaN or infinity in either image's colour, or a NaN depth, makes the
// difference infinite (max_abs and mean_abs) and its pixel not within, so every
// check built on any of the three fails on it; so does a size mismatch.
struct ImageDiff {
    double mean_abs = 0;      // over all channels of all pixels
    double max_abs = 0;
    double fraction_within = 0;  // pixels whose every channel is within `tolerance`
    std::size_t non_finite = 0;  // colour values that are NaN or infinite, and NaN depths, in either image
};
ImageDiff compareImages(const Image& a, const Image& b, double tolerance);

// Whether the two images have the same size and the same colour bytes (bit-identical floats).
bool sameColourBytes(const Image& a, const Image& b);
// The mean opacity (alpha) over the image's pixels: how much of it the volume covers.
double meanAlpha(const Image& img);

// Writes name_a.exr, name_b.exr and name_diff.exr to the test's working
// directory and returns a line that says where.
std::string writeFailureImages(const std::string& name, const Image& a, const Image& b);

// A shell command run to its end: its exit code (-1 when it did not exit normally), its stdout,
// and its stderr (kept apart, through a file beside the test's scratch files at err_path).
struct CommandResult {
    int code = -1;
    std::string out;
    std::string err;
};
CommandResult runCommand(const std::string& shell_command, const std::string& err_path);
std::string readFile(const std::string& path);

}  // namespace fracvol::test
