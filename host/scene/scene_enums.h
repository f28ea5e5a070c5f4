#pragma once
// The scene file's spellings of the scene's enums, shared by the reader and
// the writer so that they cannot drift.
#include <cstddef>

#include "host/scene/scene.h"

namespace fracvol::scene_io {

template <class E>
struct EnumName {
    E value;
    const char* name;
};

constexpr EnumName<VolumeSource> kVolumeSourceNames[] = {{VolumeSource::Fractal, "fractal"},
                                                         {VolumeSource::File, "file"}};
constexpr EnumName<Formula> kFormulaNames[] = {{Formula::Julia, "julia"},
                                               {Formula::Mandelbrot, "mandelbrot"}};
constexpr EnumName<FieldKind> kFieldNames[] = {{FieldKind::Escape, "escape"},
                                               {FieldKind::Distance, "distance"}};
constexpr EnumName<Projection> kProjectionNames[] = {{Projection::Perspective, "perspective"},
                                                     {Projection::Orthographic, "orthographic"}};
constexpr EnumName<RenderMode> kModeNames[] = {{RenderMode::Composite, "composite"},
                                               {RenderMode::Mip, "mip"},
                                               {RenderMode::Isosurface, "isosurface"}};
constexpr EnumName<CompositeOrder> kOrderNames[] = {{CompositeOrder::FrontToBack, "front-to-back"},
                                                    {CompositeOrder::BackToFront, "back-to-front"}};
constexpr EnumName<ShadingModel> kShadingNames[] = {{ShadingModel::None, "none"},
                                                    {ShadingModel::Phong, "phong"},
                                                    {ShadingModel::BlinnPhong, "blinn-phong"}};
constexpr EnumName<FractalPrecision> kPrecisionNames[] = {{FractalPrecision::Auto, "auto"},
                                                          {FractalPrecision::Float, "float"},
                                                          {FractalPrecision::Double, "double"}};

// volume.preset and volume.colormap names (host/volume/presets.cpp defines each; its test checks
// that every name here has a definition). A colormap may also be a ParaView JSON file (*.json).
constexpr const char* kPresetNames[] = {"auto", "none", "ct-bone", "ct-soft-tissue", "ct-angio",
                                        "mri-t1-head", "grayscale-ramp"};
constexpr const char* kColormapNames[] = {"grayscale", "viridis", "magma", "inferno", "cool-warm"};

template <class E, std::size_t N>
inline const char* nameOf(const EnumName<E> (&names)[N], E value) {
    for (const auto& n : names) {
        if (n.value == value) return n.name;
    }
    return "?";  // unreachable for valid enum values
}

}  // namespace fracvol::scene_io
