#pragma once
// Volumes written to files that ParaView, 3D Slicer, ITK and VTK open (and fracvol's own readers,
// host/volume/readers.h, read back identically): NRRD (.nrrd attached, .nhdr + NAME.raw),
// MetaImage (.mha attached, .mhd + NAME.raw) and NIfTI-1 (.nii, .nii.gz through zlib). Always
// little-endian, raw (uncompressed) voxels except .nii.gz. The voxels arrive as z-slabs, in z
// order, so a volume larger than memory streams through (`fracvol export`, tools/export_command.cpp).
//
// Every file of an export (both volumes, their headers and data files) is written to a temporary
// beside it (host/common/atomic_file.h: synced, renamed into place, removed on failure or signal),
// and every one is written and flushed before the first is renamed: a failure while making or
// writing the volume leaves no file, half-written or not, under a final name.
#include <array>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "host/volume/volume.h"

namespace fracvol::volume {

enum class ExportFormat : std::uint8_t { Nrrd, NrrdDetached, MetaImage, MetaImageDetached, Nifti, NiftiGzip };

// By the name's extension (any case): .nrrd .nhdr .mha .mhd .nii .nii.gz. InputError
// "output 'OUT': ..." naming the extensions understood otherwise.
ExportFormat exportFormatFor(const std::filesystem::path& out);
// "NRRD, attached header, raw, little-endian", ... for messages.
std::string_view exportFormatName(ExportFormat format);
// The files an export to `out` writes: `out`, then its data file NAME.raw for a detached header.
std::vector<std::filesystem::path> exportFiles(const std::filesystem::path& out, ExportFormat format);
// NAME_periods.EXT beside NAME.EXT (.nii.gz counts as one extension).
std::filesystem::path periodsPathFor(const std::filesystem::path& out, ExportFormat format);

// What a header says. The world frame is LPS (volume.h); NIfTI converts it to RAS.
struct ExportHeader {
    std::array<std::int64_t, 3> dims{0, 0, 0};
    VoxelType type = VoxelType::Float32;
    Vec3 spacing{1, 1, 1};
    Vec3 origin{0, 0, 0};
    Mat3 direction = kIdentity;
    // false (the fractal): no patient frame, so NRRD says `space dimension: 3` instead of naming LPS
    bool patient_frame = true;
    // physical value = slope * stored + intercept: written by NIfTI only (scl_slope, scl_inter);
    // the other formats are handed the physical values (fileExportHeader, convertVoxels)
    double rescale_slope = 1.0;
    double rescale_intercept = 0.0;
    std::string description;  // a comment line (NRRD, MetaImage) or descrip (NIfTI, 79 bytes kept)
};

// The header text of a NRRD or MetaImage export, `data_file` naming the detached data file
// (ignored for attached headers, whose text ends where the voxels begin).
std::string headerText(ExportFormat format, const ExportHeader& header, const std::string& data_file);
// The 352 bytes before a NIfTI-1 file's voxels (348-byte header, 4 bytes of no extension).
// InputError "output 'OUT': ..." when a size exceeds NIfTI-1's 32767.
std::vector<std::uint8_t> niftiHeader(const ExportHeader& header, const std::filesystem::path& out);

// --- voxel conversions ---

// The fractal's field quantised onto `type`'s 0..max (uint8: 255, uint16: 65535) from [0, 1]:
// round(clamp(v, 0, 1) * max), halves away from zero, NaN as 0; float32: the values as they are.
void quantiseField(const float* values, std::size_t count, VoxelType type, std::uint8_t* out);
// A file's voxels (`from`, host order) as `to`: the physical value slope * stored + intercept,
// rounded to nearest (halves away from zero) and clamped to an integer type's range (NaN as 0),
// or cast to float.
void convertVoxels(const std::uint8_t* in, VoxelType from, double slope, double intercept, std::size_t count,
                   VoxelType to, std::uint8_t* out);

// --- writing ---

// The voxels of one export, taken in whole z-planes in z order, written to its files as they come.
class VolumeWriter {
public:
    // Writes the header now: `main` is the file at `out`, `data` its detached data file (the same
    // as `main` for attached formats). Both stay owned by the caller.
    VolumeWriter(const std::filesystem::path& out, ExportFormat format, const ExportHeader& header,
                 std::FILE* main, std::FILE* data);
    ~VolumeWriter();
    VolumeWriter(const VolumeWriter&) = delete;
    VolumeWriter& operator=(const VolumeWriter&) = delete;

    const ExportHeader& header() const { return header_; }
    std::int64_t planesWritten() const { return planes_; }
    // `planes` whole z-planes of the header's type, host byte order (swapped on a big-endian host).
    void writePlanes(const std::uint8_t* voxels, std::int64_t planes);
    // Ends the stream (the gzip trailer); RuntimeError unless every plane was written.
    void finish();

private:
    void write(const std::uint8_t* bytes, std::size_t size);

    std::filesystem::path out_;
    ExportFormat format_;
    ExportHeader header_;
    std::FILE* data_;
    void* gzip_ = nullptr;  // gzFile for .nii.gz (zlib.h stays out of this header)
    std::int64_t planes_ = 0;
};

// A file's volume as an export writes it: its geometry (patient_frame), and its stored type, except
// that `type` converts the physical values (convertVoxels) and a rescale (slope/intercept other
// than 1/0) is applied into float32, save for NIfTI, which keeps the stored type and writes the
// rescale as scl_slope / scl_inter.
ExportHeader fileExportHeader(const VolumeHeader& volume, ExportFormat format, std::optional<VoxelType> type);
// The voxels of `volume` into `writer` (made with fileExportHeader's header): as stored when the
// header keeps the type and rescale, else converted, a few MiB of planes at a time.
// `progress(fraction)` after each batch of planes.
void writeFileVolume(const Volume& volume, VolumeWriter& writer, const std::function<void(double)>& progress = {});

// One volume of an export: where it goes and what its header says.
struct VolumeOutput {
    std::filesystem::path path;
    ExportHeader header;
};

// Every check writeVolumes makes before it writes, made now, before the long work: each name's
// format, its files writable and creatable beside (checkCanCreateBeside), no two of them the same file.
void checkVolumeOutputs(const std::vector<VolumeOutput>& outputs);

// Writes `outputs`: `produce(writers)` hands writers[i] (for outputs[i]) their planes; then each
// writer is finished and flushed, and the files are synced and renamed into place one by one,
// `outputs[0]`'s own file last (so its presence says the export is whole). A failure before the
// renames leaves none of the final names changed; one in them (a failing fsync or rename, after
// all was written) can leave the files renamed before it, each complete. Temporaries never stay.
using ProduceVolumes = std::function<void(const std::vector<VolumeWriter*>& writers)>;
void writeVolumes(const std::vector<VolumeOutput>& outputs, const ProduceVolumes& produce);

}  // namespace fracvol::volume
