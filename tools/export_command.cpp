#include "tools/export_command.h"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "host/common/error.h"
#include "host/common/progress_bar.h"
#include "host/render/frame_params.h"
#include "host/render/render_job.h"
#include "host/volume/fractal_slabs.h"
#include "host/volume/volume_scene.h"
#include "host/volume/volume_writers.h"
#include "tools/scene_options.h"

namespace fracvol::cli {
namespace {

using volume::ExportFormat;
using volume::ExportHeader;
using volume::VoxelType;
using volume::VolumeOutput;
using volume::VolumeWriter;

struct ExportOptions {
    std::string scene_file;
    std::string volume;  // --volume PATH: volume.source = "file", volume.path = PATH
    std::string output;
    std::optional<std::string> type;
    bool no_periods = false;
    std::vector<std::string> sets;
    std::optional<std::string> device;
    std::string backend = "opencl";
    bool quiet = false;
};

std::optional<VoxelType> parseType(const std::optional<std::string>& text) {
    if (!text) return std::nullopt;
    if (*text == "float32") return VoxelType::Float32;
    if (*text == "uint8") return VoxelType::UInt8;
    if (*text == "uint16") return VoxelType::UInt16;
    throw InputError("--type '" + text->substr(0, 40) + "': expected float32, uint8 or uint16");
}

std::string dimsText(const std::array<std::int64_t, 3>& d) {
    return std::to_string(d[0]) + " x " + std::to_string(d[1]) + " x " + std::to_string(d[2]);
}

std::string shownTypes(const std::vector<VolumeOutput>& outputs) {
    std::string s;
    for (std::size_t i = 0; i < outputs.size(); ++i)
        s += (i ? " and " : "") + outputs[i].path.string() + " (" + std::string(volume::voxelTypeName(outputs[i].header.type)) + ")";
    return s;
}

// ---- the fractal, a slab at a time ----

ExportHeader fractalHeader(const Scene& scene, VoxelType type) {
    const LatticeSettings& lat = scene.lattice;
    ExportHeader h;
    for (int a = 0; a < 3; ++a) {
        h.dims[a] = lat.dims[a];
        h.spacing[a] = (lat.box_max[a] - lat.box_min[a]) / (lat.dims[a] - 1);
        h.origin[a] = lat.box_min[a];
    }
    h.type = type;
    h.patient_frame = false;
    const std::string formula = scene.fractal.formula == Formula::Julia ? "Julia" : "Mandelbrot";
    const std::string field = scene.fractal.field == FieldKind::Escape ? "escape-time" : "distance";
    h.description = "fracvol export: the quaternion " + formula + " fractal's " + field + " field" +
                    (type == VoxelType::Float32 ? "" : ", [0, 1] quantised onto 0.." +
                                                           std::string(type == VoxelType::UInt8 ? "255" : "65535"));
    return h;
}

void exportFractal(const ExportOptions& o, const Scene& scene, ExportFormat format, VoxelType type,
                   const std::string& device) {
    std::vector<VolumeOutput> outputs{{o.output, fractalHeader(scene, type)}};
    const bool periods = !o.no_periods;
    if (periods) {
        ExportHeader p = outputs[0].header;
        p.type = VoxelType::UInt8;
        p.description = "fracvol export: the fractal's periods (0: none, else the attracting cycle's period)";
        outputs.push_back({volume::periodsPathFor(o.output, format), p});
    }
    volume::checkVolumeOutputs(outputs);  // before the long work
    auto backend = makeBackend(o.backend, device);
    volume::FractalSlabs slabs(*backend, makeFractalParams(scene.fractal, scene.lattice), scene.lattice.brick_size);
    ProgressBar bar("export", !o.quiet && stderrIsTerminal());
    const double rows = double(slabs.count()) * slabs.rowsPerSlab();
    volume::writeVolumes(outputs, [&](const std::vector<VolumeWriter*>& writers) {
        volume::FractalSlab slab;
        std::vector<std::uint8_t> quantised;
        for (int s = 0; s < slabs.count(); ++s) {
            slabs.produce(s, periods, slab, [&](int done) { bar.update((double(s) * slabs.rowsPerSlab() + done) / rows); });
            const auto* values = reinterpret_cast<const std::uint8_t*>(slab.values.data());
            if (type != VoxelType::Float32) {
                quantised.resize(slab.values.size() * volume::voxelBytes(type));
                volume::quantiseField(slab.values.data(), slab.values.size(), type, quantised.data());
                values = quantised.data();
            }
            writers[0]->writePlanes(values, slab.planes);
            if (periods) writers[1]->writePlanes(slab.periods.data(), slab.planes);
        }
    });
    bar.finish();
    if (!o.quiet)
        std::fprintf(stderr, "fracvol: wrote %s: %s, %s voxels, made on %s\n", shownTypes(outputs).c_str(),
                     std::string(volume::exportFormatName(format)).c_str(), dimsText(outputs[0].header.dims).c_str(),
                     backend->deviceName().c_str());
}

// ---- a file's volume, as it was read ----

void exportFile(const ExportOptions& o, const Scene& scene, ExportFormat format, std::optional<VoxelType> type) {
    std::vector<VolumeOutput> outputs{{o.output, {}}};
    volume::checkVolumeOutputs(outputs);  // before reading, which may be long
    const volume::LoadedVolume loaded = volume::loadSceneVolume(scene);
    if (!o.quiet) std::fprintf(stderr, "fracvol: %s\n", volume::describeLoaded(loaded).c_str());
    const volume::VolumeHeader& vh = loaded.volume->header;
    ExportHeader& h = outputs[0].header;
    h = volume::fileExportHeader(vh, format, type);
    h.description = "fracvol export of " + scene.volume.path;
    ProgressBar bar("export", !o.quiet && stderrIsTerminal());
    volume::writeVolumes(outputs, [&](const std::vector<VolumeWriter*>& writers) {
        volume::writeFileVolume(*loaded.volume, *writers[0], [&](double f) { bar.update(f); });
    });
    bar.finish();
    const bool rescaled = vh.rescale_slope != 1.0 || vh.rescale_intercept != 0.0;
    const bool scl = h.rescale_slope != 1.0 || h.rescale_intercept != 0.0;
    if (!o.quiet)
        std::fprintf(stderr, "fracvol: wrote %s: %s, %s voxels%s\n", shownTypes(outputs).c_str(),
                     std::string(volume::exportFormatName(format)).c_str(), dimsText(h.dims).c_str(),
                     scl ? ", the rescale as scl_slope / scl_inter" : rescaled ? ", the rescale applied" : "");
}

int run(const ExportOptions& o) {
    const ExportFormat format = volume::exportFormatFor(o.output);  // refused before the scene is read
    const std::optional<VoxelType> type = parseType(o.type);
    const std::string device = deviceSelector(o.backend, o.device);
    std::vector<std::string> sets = o.sets;
    // --volume first, so that a --set of volume.* still applies on top of it
    if (!o.volume.empty()) sets.insert(sets.begin(), {"volume.source=file", "volume.path=" + nlohmann::json(o.volume).dump()});
    const Scene scene = sceneFromOptions(o.scene_file, sets, std::nullopt, std::nullopt);
    if (scene.volume.source == VolumeSource::File) {
        exportFile(o, scene, format, type);
    } else {
        exportFractal(o, scene, format, type.value_or(VoxelType::Float32), device);
    }
    return 0;
}

}  // namespace

std::function<int()> addExportCommand(CLI::App& app) {
    auto o = std::make_shared<ExportOptions>();
    auto* sub = app.add_subcommand(
        "export",
        "Write the scene's volume (the fractal, or the file it reads) with its spacing and origin, for ParaView, "
        "3D Slicer or VTK. The fractal is made a slab of bricks at a time, so a 1024^3 lattice needs memory for a "
        "few slabs, not the volume. Every file appears under its name only when complete.");
    sub->add_option("scene", o->scene_file, "Scene file (JSON, see docs/scene.md); without it the default scene");
    sub->add_option("-o,--output", o->output,
                    "The volume file; its extension picks the format: .nrrd (NRRD, attached header), .nhdr (NRRD "
                    "header + NAME.raw), .mha (MetaImage, attached), .mhd (MetaImage header + NAME.raw), .nii "
                    "(NIfTI-1), .nii.gz (NIfTI-1, gzip). Raw little-endian voxels (gzip for .nii.gz)")
        ->required();
    sub->add_option("--type", o->type,
                    "Voxel type. The fractal: float32 (the default: the field as computed), or uint8 / uint16: "
                    "the field's [0, 1] onto 0..255 / 0..65535, round(clamp(v, 0, 1) x max). A file: default its "
                    "stored type (float32 with its rescale applied when it has one; NIfTI keeps the stored type "
                    "and writes scl_slope/scl_inter); a type given converts the physical values, rounded and "
                    "clamped to the type's range");
    sub->add_flag("--no-periods", o->no_periods,
                  "The fractal: do not write NAME_periods.EXT, the period labels (uint8: 0 none, else the period "
                  "of the attracting cycle) in the same format beside OUT. A file's volume has none");
    sub->add_option("--volume", o->volume, "Export this volume file instead of the fractal (any format `fracvol "
                                           "info` reads); sets volume.source and volume.path");
    sub->add_option("--set", o->sets, "Override a scene key: --set lattice.dims=[512,512,512] (repeatable)")
        ->allow_extra_args(false);
    sub->add_option("--device", o->device, "OpenCL device: index or name substring (see 'fracvol devices')");
    sub->add_option("--backend", o->backend, "opencl (the kernels) or reference (the plain C++ twin)")
        ->capture_default_str();
    sub->add_flag("-q,--quiet", o->quiet, "No progress bar and no summary line");
    return [o] { return run(*o); };
}

}  // namespace fracvol::cli
