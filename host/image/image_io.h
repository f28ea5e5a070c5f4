#pragma once
// Writing rendered frames to disk (EXR keeps everything, PNG is for looking at) and reading them
// back for tests and tools. Errors are fracvol::InputError (the path or file is the problem) or
// fracvol::RuntimeError (a library or the disk failed), always naming the path.
#include <array>
#include <cstdint>
#include <filesystem>
#include <vector>

#include "host/image/image.h"

namespace fracvol {

enum class ImageFormat { Exr, Png };

// By extension, case-insensitive: .exr or .png. Anything else is an InputError.
ImageFormat imageFormatFor(const std::filesystem::path& path);

// Call before a long render so a typo in the output path fails in a second, not after an hour:
// checks the extension, that the path is not a directory, and that a file can be created (and
// removed) in its directory.
void checkOutputWritable(const std::filesystem::path& path);

// Writes by extension. EXR: FLOAT channels R, G, B, A (premultiplied) and Z (+inf = no hit);
// background is ignored. PNG: 8-bit sRGB RGB, the image composited over `background` (linear
// RGB). The file appears under its final name only once complete (temp file + rename), so a
// reader never sees a partial image and a failed write leaves any previous file untouched.
void writeImage(const std::filesystem::path& path, const Image& img,
                const std::array<float, 3>& background);

// Reads the R, G, B, A and Z channels as float; a file lacking any of them is an InputError.
Image readExr(const std::filesystem::path& path);

// Any PNG, converted by libpng to 8-bit RGB (3 bytes per pixel, row 0 at the top).
std::vector<uint8_t> readPngRgb8(const std::filesystem::path& path, int& width, int& height);

// The IEC 61966-2-1 piecewise sRGB transfer curve, not clamped (inputs outside [0, 1] follow
// the curve's formula for their side).
float srgbEncode(float linear);
float srgbDecode(float encoded);

}  // namespace fracvol
