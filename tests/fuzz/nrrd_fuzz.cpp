// libFuzzer target: bytes as a NRRD file (header and attached data, or a detached header whose
// data files are mostly missing), through readNrrd with a 64 MiB limit. Seeds: seeds/nrrd_fuzz/.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "host/volume/readers.h"
#include "tests/fuzz/fuzz_support.h"

namespace {

// One file per fuzzing process, rewritten for every input (a file per run would litter /tmp),
// removed when the process exits.
struct InputFile {
    std::filesystem::path path =
        std::filesystem::temp_directory_path() / ("fracvol_nrrd_fuzz_" + std::to_string(::getpid()) + ".nrrd");
    ~InputFile() {
        std::error_code ec;
        std::filesystem::remove(path, ec);
    }
};

const std::filesystem::path& inputPath() {
    static const InputFile file;
    return file.path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::filesystem::path& path = inputPath();
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (!f || std::fwrite(data, 1, size, f) != size || std::fclose(f) != 0) {
        std::fprintf(stderr, "nrrd_fuzz: cannot write %s\n", path.c_str());
        std::abort();
    }
    fracvol::fuzz::expectOnlyInputErrors([&] {
        const fracvol::volume::Volume v = fracvol::volume::readNrrd(path, fracvol::volume::ReadLimits{64u << 20});
        // what was accepted is whole: every voxel readable, the sizes and the buffer agree
        if (v.voxels.size() != std::size_t(v.voxelCount()) * fracvol::volume::voxelBytes(v.header.type)) {
            std::fprintf(stderr, "fuzz finding: %zu voxel bytes for %lld voxels\n", v.voxels.size(),
                         static_cast<long long>(v.voxelCount()));
            std::abort();
        }
        double sum = 0;
        for (std::int64_t i = 0; i < v.voxelCount(); ++i) sum += v.value(i);
        (void)sum;
    });
    return 0;
}
