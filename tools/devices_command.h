#pragma once
#include <functional>
namespace CLI { class App; }
namespace fracvol::cli {
// `fracvol devices`: OpenCL platforms and devices.
std::function<int()> addDevicesCommand(CLI::App& app);
}  // namespace fracvol::cli
