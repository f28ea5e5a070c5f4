// libFuzzer target: bytes as a NRRD file (header and attached data, or a detached header whose data
// files are mostly missing), through readNrrd (tests/fuzz/reader_fuzz.h). Seeds: seeds/nrrd_fuzz/.
#include "tests/fuzz/reader_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const fracvol::fuzz::InputFile input("nrrd_fuzz", ".nrrd");
    fracvol::fuzz::readWhole(fracvol::volume::readNrrd, input.write(data, size));
    return 0;
}
