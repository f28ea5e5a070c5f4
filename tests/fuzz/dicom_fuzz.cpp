// libFuzzer target: bytes as the one file of a DICOM series directory, through readDicomSeries
// (tests/fuzz/reader_fuzz.h; GDCM is not instrumented). Seeds: seeds/dicom_fuzz/, and the shared
// MR series' files (../shared/data/dicom_mr_cptac_sar, copied into the corpus, never the repo).
#include "tests/fuzz/reader_fuzz.h"

namespace {

// A directory of this process holding the input as its one slice, removed at exit.
struct SeriesDirectory {
    std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                ("fracvol_dicom_fuzz_" + std::to_string(::getpid()));
    SeriesDirectory() { std::filesystem::create_directories(dir); }
    ~SeriesDirectory() {
        std::error_code ec;
        std::filesystem::remove_all(dir, ec);
    }
};

fracvol::volume::Volume readDirectoryOf(const std::filesystem::path& file, const fracvol::volume::ReadLimits& limits) {
    return fracvol::volume::readDicomSeries(file.parent_path(), limits);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const SeriesDirectory series;
    static const fracvol::fuzz::InputFile input("dicom_fuzz", ".dcm", series.dir);
    fracvol::fuzz::readWhole(readDirectoryOf, input.write(data, size));
    return 0;
}
