#pragma once
#include <functional>
namespace CLI { class App; }
namespace fracvol::cli {
// `fracvol render [SCENE.json] [-o OUT] ...`; the action returns the exit code.
std::function<int()> addRenderCommand(CLI::App& app);
}  // namespace fracvol::cli
