// fracvol: the command-line front end. Parses arguments, dispatches to the
// subcommands, and is the one place that turns errors into exit codes:
// 0 success, 2 bad usage or bad input, 1 runtime failure.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>

#include "host/common/error.h"
#include "tools/devices_command.h"
#include "tools/export_command.h"
#include "tools/info_command.h"
#include "tools/render_command.h"
#include "tools/scene_command.h"
#include "tools/simulate_command.h"
#include "tools/topology_command.h"

int main(int argc, char** argv) {
    CLI::App app{
        "fracvol: ray-cast quaternion Julia and Mandelbrot sets, and scanner and simulation volumes, with OpenCL.\n"
        "Run 'fracvol render' to draw the default scene to fracvol.png; 'fracvol SUBCOMMAND --help' for more."};
    app.require_subcommand(1);
    app.set_version_flag("--version", "fracvol 0.1.0");

    auto render = fracvol::cli::addRenderCommand(app);
    auto scene = fracvol::cli::addSceneCommand(app);
    auto devices = fracvol::cli::addDevicesCommand(app);
    auto topology = fracvol::cli::addTopologyCommand(app);
    auto simulate = fracvol::cli::addSimulateCommand(app);
    auto info = fracvol::cli::addInfoCommand(app);
    auto export_volume = fracvol::cli::addExportCommand(app);

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int code = app.exit(e);
        return code == 0 ? 0 : 2;
    }
    try {
        for (auto* sub : app.get_subcommands()) {
            const std::string name = sub->get_name();
            if (name == "render") return render();
            if (name == "scene") return scene();
            if (name == "devices") return devices();
            if (name == "info") return info();
            if (name == "export") return export_volume();
            if (name == "topology") return topology();
            if (name == "simulate") return simulate();
        }
        return 2;
    } catch (const fracvol::InputError& e) {
        std::fprintf(stderr, "fracvol: error: %s\n", e.what());
        return 2;
    } catch (const fracvol::RuntimeError& e) {
        std::fprintf(stderr, "fracvol: runtime error: %s\n", e.what());
        return 1;
    } catch (const std::bad_alloc&) {
        std::fprintf(stderr, "fracvol: runtime error: out of host memory\n");
        return 1;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "fracvol: runtime error: %s\n", e.what());
        return 1;
    }
}
