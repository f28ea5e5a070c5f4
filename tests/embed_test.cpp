// The embedded kernel sources (cmake/embed_kernel.cmake): every #line marker
// names a real file and a line that is right after the #include it closes,
// so that a build error points at the real place.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "kernels/sources.h"

namespace {

std::vector<std::string> linesOf(const std::string& path) {
    std::ifstream in(path);
    std::vector<std::string> lines;
    for (std::string l; std::getline(in, l);) lines.push_back(l);
    return lines;
}

// Checks the markers of one embedded source; returns how many it checked.
int checkMarkers(const char* name, const std::string& source) {
    // (parsed by hand: std::regex trips GCC 12's -Wmaybe-uninitialized under ASan)
    const std::string prefix = "#line ";
    std::istringstream in(source);
    int checked = 0;
    for (std::string l; std::getline(in, l);) {
        if (l.rfind(prefix, 0) != 0) continue;
        const auto open = l.find(" \"", prefix.size()), close = l.rfind('"');
        const bool well_formed = open != std::string::npos && close > open + 1;
        EXPECT_TRUE(well_formed) << name << ": malformed marker '" << l << "'";
        if (!well_formed) continue;
        const int line = std::stoi(l.substr(prefix.size(), open - prefix.size()));
        const std::string file = l.substr(open + 2, close - open - 2);
        const auto real = linesOf(std::string(FRACVOL_SOURCE_DIR) + "/kernels/" + file);
        EXPECT_FALSE(real.empty()) << name << ": #line names " << file << ", which does not exist";
        if (real.empty()) continue;
        EXPECT_LE(line, int(real.size()) + 1) << name << ": " << l;
        // a marker after an inlined include resumes on the line after that include
        if (line > 1 && line <= int(real.size()) + 1) {
            EXPECT_NE(real[line - 2].find("#include \""), std::string::npos)
                << name << ": " << l << " does not follow an #include; line " << line - 1 << " is '"
                << real[line - 2] << "'";
        }
        ++checked;
    }
    return checked;
}

TEST(EmbeddedKernelTest, LineMarkersPointAtTheRealLines) {
    using namespace fracvol::kernels;
    const std::pair<const char*, const char*> sources[] = {
        {"volume.cl", kvolumeSource}, {"raycast.cl", kraycastSource}, {"layout_probe.cl", klayout_probeSource},
        {"kernel_path.cl", kkernel_pathSource}};
    int total = 0;
    for (const auto& [name, text] : sources) total += checkMarkers(name, text);
    // the ray caster alone inlines about a dozen headers
    EXPECT_GT(total, 20);
}

}  // namespace
