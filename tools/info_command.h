#pragma once
#include <functional>
namespace CLI { class App; }
namespace fracvol::cli {
// `fracvol info PATH`: what a volume file holds and how it would be rendered.
std::function<int()> addInfoCommand(CLI::App& app);
}  // namespace fracvol::cli
