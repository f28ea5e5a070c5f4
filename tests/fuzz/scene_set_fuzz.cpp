// libFuzzer target: bytes as --set assignments, one per line, applied to the
// default scene (applySceneOverrides). Seeds: tests/fuzz/seeds/set_*.txt.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "host/scene/scene_json.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    std::vector<std::string> sets;
    for (std::size_t start = 0; start <= text.size();) {
        const std::size_t end = std::min(text.find('\n', start), text.size());
        // argv cannot hold a NUL: the command line never passes one
        std::string line = text.substr(start, end - start);
        if (line.find('\0') == std::string::npos) sets.push_back(std::move(line));
        start = end + 1;
    }
    fracvol::fuzz::expectOnlyInputErrors([&] { fracvol::applySceneOverrides(fracvol::defaultScene(), sets); });
    return 0;
}
