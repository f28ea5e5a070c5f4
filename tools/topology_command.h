#pragma once

#include <functional>

namespace CLI {
class App;
}

namespace fracvol::cli {

// Adds the `topology` subcommand to `app`; returns the action main() runs when that subcommand
// was chosen. The action returns the process exit code: 0 ok, 2 bad usage / bad input (message
// on stderr naming the culprit), 1 runtime failure.
std::function<int()> addTopologyCommand(CLI::App& app);

}  // namespace fracvol::cli
