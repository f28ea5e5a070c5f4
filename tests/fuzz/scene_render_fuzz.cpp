// libFuzzer target: scenes the reader accepts, rendered small on the reference
// backend (the C++ twin of the kernels, which the sanitizers can see into).
// The input is a scene file; a scene that passes is shrunk to a 10^3 lattice,
// an image of at most 12x12 and at most 64 iterations (keeping every other
// key) and must then render without a crash, a sanitizer report, or a NaN.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "host/reference/reference_backend.h"
#include "host/render/render_job.h"
#include "host/scene/json_syntax.h"
#include "host/scene/scene_json.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    fracvol::fuzz::expectOnlyInputErrors([&] {
        const auto doc = fracvol::scene_io::parseJsonStrictly(text, "fuzz.json");
        fracvol::Scene s = fracvol::sceneFromJson(doc, fracvol::defaultScene(), "fuzz.json");
        s.lattice.dims = {10, 10, 10};
        s.render.width = std::min(s.render.width, 12);
        s.render.height = std::min(s.render.height, 12);
        s.fractal.max_iterations = std::min(s.fractal.max_iterations, 64);
        // the shrunk scene must pass the same checks (the camera distance depends on dims)
        s = fracvol::sceneFromJson(nlohmann::json(fracvol::sceneToJson(s)), fracvol::defaultScene(), "shrunk");
        fracvol::ReferenceBackend backend(1);
        const fracvol::RenderResult r = fracvol::renderScene(s, backend, false);
        for (float v : r.image.rgba) {
            if (!std::isfinite(v)) {
                std::fprintf(stderr, "fuzz finding: a non-finite pixel value\n");
                std::abort();
            }
        }
    });
    return 0;
}
