// libFuzzer target: bytes as a MetaImage file (ITK's metaio is not instrumented), through
// readMetaImage (tests/fuzz/reader_fuzz.h). Seeds: seeds/metaimage_fuzz/.
#include "tests/fuzz/reader_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const fracvol::fuzz::InputFile input("metaimage_fuzz", ".mha");
    fracvol::fuzz::readWhole(fracvol::volume::readMetaImage, input.write(data, size));
    return 0;
}
