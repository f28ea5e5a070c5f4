#pragma once
// The harness every reader's fuzz target shares: the readers take paths, so each input is written
// to one temporary file per process and extension (a file per run would litter /tmp; removed when
// the process exits), then read with a 64 MiB limit. InputError is the answer to bad input; what
// is accepted must be whole: the buffer as large as the dims say, every voxel readable.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "host/volume/readers.h"
#include "tests/fuzz/fuzz_support.h"

namespace fracvol::fuzz {

using VolumeReader = volume::Volume (*)(const std::filesystem::path&, const volume::ReadLimits&);

class InputFile {
public:
    InputFile(const char* target, const char* extension,
              const std::filesystem::path& dir = std::filesystem::temp_directory_path())
        : path_(dir / (std::string("fracvol_") + target + "_" + std::to_string(::getpid()) + extension)) {}
    ~InputFile() {
        std::error_code ec;
        std::filesystem::remove(path_, ec);
    }
    InputFile(const InputFile&) = delete;
    InputFile& operator=(const InputFile&) = delete;

    const std::filesystem::path& write(const std::uint8_t* data, std::size_t size) const {
        std::FILE* f = std::fopen(path_.c_str(), "wb");
        if (!f || std::fwrite(data, 1, size, f) != size || std::fclose(f) != 0) {
            std::fprintf(stderr, "fuzz harness: cannot write %s\n", path_.c_str());
            std::abort();
        }
        return path_;
    }

private:
    std::filesystem::path path_;
};

inline void readWhole(VolumeReader read, const std::filesystem::path& path) {
    expectOnlyInputErrors([&] {
        const volume::Volume v = read(path, volume::ReadLimits{std::uint64_t(64) << 20});
        if (v.voxels.size() != std::size_t(v.voxelCount()) * volume::voxelBytes(v.header.type)) {
            std::fprintf(stderr, "fuzz finding: %zu voxel bytes for %lld voxels (%s)\n", v.voxels.size(),
                         static_cast<long long>(v.voxelCount()), v.header.format.c_str());
            std::abort();
        }
        double sum = 0;
        for (std::int64_t i = 0; i < v.voxelCount(); ++i) sum += v.value(i);
        if (sum == 0.123456789) std::fputc(' ', stderr);  // keeps the reads from being optimised away
    });
}

}  // namespace fracvol::fuzz
