#pragma once
#include <functional>
namespace CLI { class App; }
namespace fracvol::cli {
// `fracvol simulate [SCENE.json] --nodes 8,16 --topology amp,mesh --schedule static,dynamic ...`:
// one recording render, then every combination replayed in simulated time (distrib::simulateOnNodes)
// and tabulated; the action returns the exit code.
std::function<int()> addSimulateCommand(CLI::App& app);
}  // namespace fracvol::cli
