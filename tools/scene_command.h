#pragma once
#include <functional>
namespace CLI { class App; }
namespace fracvol::cli {
// `fracvol scene --print-default | --check FILE`.
std::function<int()> addSceneCommand(CLI::App& app);
}  // namespace fracvol::cli
