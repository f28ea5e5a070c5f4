// libFuzzer target: bytes as a VolPack .den file, through readVolPackDen
// (tests/fuzz/reader_fuzz.h). Seeds: seeds/den_fuzz/.
#include "tests/fuzz/reader_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const fracvol::fuzz::InputFile input("den_fuzz", ".den");
    fracvol::fuzz::readWhole(fracvol::volume::readVolPackDen, input.write(data, size));
    return 0;
}
