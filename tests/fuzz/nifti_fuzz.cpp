// libFuzzer target: bytes as a NIfTI file (.nii, or .nii.gz when they start with gzip's magic),
// through readNifti (tests/fuzz/reader_fuzz.h; ITK is not instrumented). Seeds: seeds/nifti_fuzz/.
#include "tests/fuzz/reader_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const fracvol::fuzz::InputFile plain("nifti_fuzz", ".nii"), packed("nifti_fuzz", ".nii.gz");
    const bool gzip = size >= 2 && data[0] == 0x1f && data[1] == 0x8b;
    fracvol::fuzz::readWhole(fracvol::volume::readNifti, (gzip ? packed : plain).write(data, size));
    return 0;
}
