// libFuzzer target: bytes as a legacy VTK file (ITK is not instrumented), through readVtkLegacy
// (tests/fuzz/reader_fuzz.h). Seeds: seeds/vtk_fuzz/.
#include "tests/fuzz/reader_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const fracvol::fuzz::InputFile input("vtk_fuzz", ".vtk");
    fracvol::fuzz::readWhole(fracvol::volume::readVtkLegacy, input.write(data, size));
    return 0;
}
