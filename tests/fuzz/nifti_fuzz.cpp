// libFuzzer target: bytes as a NIfTI-1 file (.nii, or .nii.gz when they start with gzip's magic),
// through readNifti (ITK's NiftiImageIO and our checks) with a 64 MiB limit. Seeds:
// seeds/nifti_fuzz/. ITK itself is not instrumented: its bugs show as crashes only.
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

namespace fs = std::filesystem;

// One file per fuzzing process and name, rewritten for every input, removed when the process exits.
struct InputFile {
    fs::path path;
    explicit InputFile(const char* extension)
        : path(fs::temp_directory_path() / ("fracvol_nifti_fuzz_" + std::to_string(::getpid()) + extension)) {}
    ~InputFile() {
        std::error_code ec;
        fs::remove(path, ec);
    }
};

const fs::path& inputPath(bool gzip) {
    static const InputFile plain(".nii"), packed(".nii.gz");
    return gzip ? packed.path : plain.path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const fs::path& path = inputPath(size >= 2 && data[0] == 0x1f && data[1] == 0x8b);
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (!f || std::fwrite(data, 1, size, f) != size || std::fclose(f) != 0) {
        std::fprintf(stderr, "nifti_fuzz: cannot write %s\n", path.c_str());
        std::abort();
    }
    fracvol::fuzz::expectOnlyInputErrors([&] {
        const fracvol::volume::Volume v = fracvol::volume::readNifti(path, fracvol::volume::ReadLimits{64u << 20});
        // what was accepted is whole: the sizes and the buffer agree, every voxel readable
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
