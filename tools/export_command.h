#pragma once
#include <functional>
namespace CLI { class App; }
namespace fracvol::cli {
// `fracvol export [SCENE] -o OUT`: the scene's volume (the fractal, streamed a slab at a time, or
// the file it reads) written as NRRD, MetaImage or NIfTI for ParaView, 3D Slicer or VTK.
std::function<int()> addExportCommand(CLI::App& app);
}  // namespace fracvol::cli
