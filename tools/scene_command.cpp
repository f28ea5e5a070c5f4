#include "tools/scene_command.h"

#include <CLI/CLI.hpp>
#include <iostream>
#include <memory>

#include "host/scene/scene_json.h"

namespace fracvol::cli {

std::function<int()> addSceneCommand(CLI::App& app) {
    struct Options {
        bool print_default = false;
        std::string check;
    };
    auto o = std::make_shared<Options>();
    auto* sub = app.add_subcommand("scene", "Print the default scene, or check a scene file");
    auto* p = sub->add_flag("--print-default", o->print_default,
                            "Print the built-in default scene as JSON (every key; see docs/scene.md)");
    auto* c = sub->add_option("--check", o->check, "Validate a scene file and print it merged with the defaults");
    p->excludes(c);
    sub->require_option(1);
    return [o] {
        Scene s = defaultScene();
        if (!o->check.empty()) s = loadSceneFile(o->check, s);
        std::cout << sceneJsonText(s);
        return 0;
    };
}

}  // namespace fracvol::cli
