#pragma once
// One reader per format. Each reads the whole volume, honours the format's
// byte order, spacing and orientation (converted to LPS, volume.h), checks
// sizes before it allocates, and throws InputError "PATH: what is wrong" for
// bad input (truncated data, dims that do not match, an unsupported type or
// encoding, a file that is not the format its name claims). docs/formats.md
// says which library reads which format, and why.
#include <filesystem>
#include <optional>

#include "host/volume/volume.h"

namespace fracvol::volume {

// Raw voxels laid out as `layout` says.
Volume readRaw(const std::filesystem::path& path, const RawLayout& layout, const ReadLimits& limits);
// The layout the common name pattern gives: `name_WxHxD_type.raw` (type one of voxelTypeName's;
// little-endian, spacing 1), e.g. `fuel_64x64x64_uint8.raw`; nullopt when the name does not match.
std::optional<RawLayout> rawLayoutFromName(const std::filesystem::path& path);

// NRRD (.nrrd attached, .nhdr detached): raw and gzip encodings, both byte orders, `data file:`
// single, list and printf pattern forms, spacings, space directions and space origin.
Volume readNrrd(const std::filesystem::path& path, const ReadLimits& limits);

// Headers and geometry through ITK 5.2 (host/volume/itk_reader.cpp, nifti_reader.cpp), voxels
// read by us after our own size checks (docs/formats.md says why):
// NIfTI-1 and NIfTI-2 (.nii, .nii.gz), both byte orders, scl_slope/scl_inter kept as the rescale,
// qform/sform (NIfTI-2's 540-byte header parsed by us: ITK 5.2 reads NIfTI-1 only).
Volume readNifti(const std::filesystem::path& path, const ReadLimits& limits);
// MetaImage (.mhd with its data file, .mha).
Volume readMetaImage(const std::filesystem::path& path, const ReadLimits& limits);
// Legacy VTK STRUCTURED_POINTS, binary and ASCII (.vtk).
Volume readVtkLegacy(const std::filesystem::path& path, const ReadLimits& limits);
// A DICOM series through GDCM (host/volume/dicom_reader.cpp): `path` is a directory (its one
// series) or one of its files. Slices ordered by
// position along the slice normal, rescale slope/intercept applied, spacing from the geometry.
// InputError for mixed series, missing or duplicate slices, uneven slice spacing.
Volume readDicomSeries(const std::filesystem::path& path, const ReadLimits& limits);

// Multi-page TIFF stack through libtiff: 8/16-bit (and 32-bit float) greyscale, both byte
// orders; ImageJ's spacing (XResolution, YResolution, `spacing=` in the description) honoured.
Volume readTiffStack(const std::filesystem::path& path, const ReadLimits& limits);
// VolVis SLC (.slc), RLE-compressed or not.
Volume readSlc(const std::filesystem::path& path, const ReadLimits& limits);
// VolPack density files (.den): a 62-byte header, then uint8 voxels.
Volume readVolPackDen(const std::filesystem::path& path, const ReadLimits& limits);

// The reader for `path`, chosen by its extension (a directory: DICOM), after checking that the
// file exists and is readable; `raw`: the layout of a raw file (else from its name). InputError
// naming the path and the extensions understood when none fits.
Volume readVolume(const std::filesystem::path& path, const std::optional<RawLayout>& raw, const ReadLimits& limits);
// The format readVolume would choose, for people ("NRRD", "NIfTI", ...); empty when none.
std::string formatOfPath(const std::filesystem::path& path);

}  // namespace fracvol::volume
