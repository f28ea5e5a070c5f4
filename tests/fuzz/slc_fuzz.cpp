// libFuzzer target: bytes as a VolVis SLC file (.slc) through readSlc, with a 64 MiB limit on the
// voxels. The reader opens a path, so the bytes go to a temporary file of this process first. An
// accepted volume must hold exactly its dims' voxels. Seeds: tests/fuzz/seeds/slc_fuzz/.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "host/volume/readers.h"
#include "tests/fuzz/fuzz_support.h"

namespace {

// The input file, removed when the fuzzer exits.
struct InputFile {
    std::filesystem::path path =
        std::filesystem::temp_directory_path() / ("fracvol_slc_fuzz_" + std::to_string(getpid()) + ".slc");
    ~InputFile() {
        std::error_code ec;
        std::filesystem::remove(path, ec);
    }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const InputFile input;
    {
        std::ofstream out(input.path, std::ios::binary | std::ios::trunc);
        out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
        if (!out) {
            std::fprintf(stderr, "fuzz harness: cannot write %s\n", input.path.c_str());
            std::abort();
        }
    }
    fracvol::fuzz::expectOnlyInputErrors([&] {
        using namespace fracvol::volume;
        const Volume v = readSlc(input.path, ReadLimits{std::uint64_t(64) << 20});
        if (v.voxels.size() != std::uint64_t(v.voxelCount()) * voxelBytes(v.header.type)) {
            std::fprintf(stderr, "fuzz finding: %zu voxel bytes for %s\n", v.voxels.size(), v.header.format.c_str());
            std::abort();
        }
    });
    return 0;
}
