// Which reader a path gets: by its extension (a directory is a DICOM series), after checking
// that it exists and can be read.
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <fstream>

#include "host/common/error.h"
#include "host/volume/readers.h"

namespace fracvol::volume {
namespace {

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return s;
}

bool endsWith(const std::string& s, const std::string& suffix) {
    return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

enum class Format { None, Raw, Nrrd, Nifti, MetaImage, Vtk, Dicom, Tiff, Slc, Den };

Format formatOf(const std::filesystem::path& path) {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) return Format::Dicom;
    const std::string name = lower(path.filename().string());
    if (endsWith(name, ".nrrd") || endsWith(name, ".nhdr")) return Format::Nrrd;
    if (endsWith(name, ".nii") || endsWith(name, ".nii.gz")) return Format::Nifti;
    if (endsWith(name, ".mhd") || endsWith(name, ".mha")) return Format::MetaImage;
    if (endsWith(name, ".vtk")) return Format::Vtk;
    if (endsWith(name, ".dcm") || endsWith(name, ".ima")) return Format::Dicom;
    if (endsWith(name, ".tif") || endsWith(name, ".tiff")) return Format::Tiff;
    if (endsWith(name, ".slc")) return Format::Slc;
    if (endsWith(name, ".den")) return Format::Den;
    if (endsWith(name, ".raw") || endsWith(name, ".bin") || endsWith(name, ".dat")) return Format::Raw;
    return Format::None;
}

constexpr const char* kUnderstood =
    ".nrrd .nhdr (NRRD), .nii .nii.gz (NIfTI), .mhd .mha (MetaImage), .vtk (legacy VTK), a directory or .dcm "
    "(DICOM series), .tif .tiff (TIFF stack), .slc (VolVis SLC), .den (VolPack), .raw (raw, with its layout "
    "in the scene or its name)";

}  // namespace

std::string formatOfPath(const std::filesystem::path& path) {
    switch (formatOf(path)) {
        case Format::Raw: return "raw";
        case Format::Nrrd: return "NRRD";
        case Format::Nifti: return "NIfTI";
        case Format::MetaImage: return "MetaImage";
        case Format::Vtk: return "legacy VTK";
        case Format::Dicom: return "DICOM";
        case Format::Tiff: return "TIFF";
        case Format::Slc: return "SLC";
        case Format::Den: return "VolPack";
        case Format::None: break;
    }
    return {};
}

Volume readVolume(const std::filesystem::path& path, const std::optional<RawLayout>& raw, const ReadLimits& limits) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) throw InputError(path.string() + ": no such file or directory");
    if (!std::filesystem::is_directory(path, ec)) {
        std::ifstream probe(path, std::ios::binary);
        if (!probe) throw InputError(path.string() + ": cannot be opened for reading (" + std::strerror(errno) + ")");
    }
    if (raw) return readRaw(path, *raw, limits);
    switch (formatOf(path)) {
        case Format::Nrrd: return readNrrd(path, limits);
        case Format::Nifti: return readNifti(path, limits);
        case Format::MetaImage: return readMetaImage(path, limits);
        case Format::Vtk: return readVtkLegacy(path, limits);
        case Format::Dicom: return readDicomSeries(path, limits);
        case Format::Tiff: return readTiffStack(path, limits);
        case Format::Slc: return readSlc(path, limits);
        case Format::Den: return readVolPackDen(path, limits);
        case Format::Raw: {
            const auto layout = rawLayoutFromName(path);
            if (!layout)
                throw InputError(path.string() +
                                 ": a raw file needs its layout: name it NAME_WxHxD_TYPE.raw (e.g. "
                                 "head_256x256x128_uint16.raw) or give volume.raw in the scene (dims, type, "
                                 "byte_order, spacing)");
            return readRaw(path, *layout, limits);
        }
        case Format::None: break;
    }
    throw InputError(path.string() + ": not a volume format fracvol reads (by its name); it reads " + kUnderstood);
}

}  // namespace fracvol::volume
