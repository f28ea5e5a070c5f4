// libFuzzer target: bytes as a scene file, through the strict JSON reader and
// the scene reader (loadSceneFile without the file). Seeds: examples/*.json.
#include <cstddef>
#include <cstdint>
#include <string>

#include "host/scene/json_syntax.h"
#include "host/scene/scene_json.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    fracvol::fuzz::expectOnlyInputErrors([&] {
        const auto doc = fracvol::scene_io::parseJsonStrictly(text, "fuzz.json");
        const fracvol::Scene s = fracvol::sceneFromJson(doc, fracvol::defaultScene(), "fuzz.json");
        // what was accepted writes and reads back to the same scene text
        const std::string written = fracvol::sceneJsonText(s);
        const fracvol::Scene back =
            fracvol::sceneFromJson(nlohmann::json::parse(written), fracvol::defaultScene(), "written");
        if (fracvol::sceneJsonText(back) != written) {
            std::fprintf(stderr, "fuzz finding: an accepted scene does not read back as written\n%s", written.c_str());
            std::abort();
        }
    });
    return 0;
}
