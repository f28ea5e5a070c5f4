// libFuzzer target: bytes as a TIFF file (libtiff is not instrumented), through readTiffStack
// (tests/fuzz/reader_fuzz.h). Seeds: seeds/tiff_fuzz/.
#include "tests/fuzz/reader_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const fracvol::fuzz::InputFile input("tiff_fuzz", ".tif");
    fracvol::fuzz::readWhole(fracvol::volume::readTiffStack, input.write(data, size));
    return 0;
}
