// libFuzzer target: bytes as a VolVis SLC file, through readSlc (tests/fuzz/reader_fuzz.h). Seeds:
// seeds/slc_fuzz/.
#include "tests/fuzz/reader_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const fracvol::fuzz::InputFile input("slc_fuzz", ".slc");
    fracvol::fuzz::readWhole(fracvol::volume::readSlc, input.write(data, size));
    return 0;
}
