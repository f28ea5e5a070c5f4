#pragma once
// The scene: everything a render needs, as validated plain values.
//
// A scene is read from JSON (docs/scene.md documents every key); missing keys
// keep the defaults below, unknown keys are errors. These defaults ARE the
// built-in default scene that `fracvol render` draws without a scene file and
// that `fracvol scene --print-default` prints.
#include <array>
#include <optional>
#include <string>
#include <vector>

namespace fracvol {

using Vec3 = std::array<double, 3>;
using Vec4 = std::array<double, 4>;

enum class Formula { Julia, Mandelbrot };
enum class FieldKind { Escape, Distance };
enum class Projection { Perspective, Orthographic };
enum class RenderMode { Composite, Mip, Isosurface };
enum class CompositeOrder { FrontToBack, BackToFront };
enum class ShadingModel { None, Phong, BlinnPhong };
enum class VolumeSource { Fractal, File };
// Arithmetic of the multi-resolution bricks (docs/lod.md): auto takes double where a level's
// spacing comes near float's resolution at the slice coordinates (deep zoom).
enum class FractalPrecision { Auto, Float, Double };

// The 3D lattice is a slice of 4D space: lattice point p maps to
// x = origin + p.x u + p.y v + p.z w. Without explicit axes, u, v, w are the
// 1, i, j axes and origin = (0, 0, 0, k), all rotated by `rotation_deg`.
struct SliceAxes {
    Vec4 u{1, 0, 0, 0};
    Vec4 v{0, 1, 0, 0};
    Vec4 w{0, 0, 1, 0};
};
struct SliceSettings {
    double k = 0.0;
    // Rotation angles in degrees in the planes (1,i), (1,j), (1,k), (i,j), (i,k), (j,k), applied in that order.
    std::array<double, 6> rotation_deg{0, 0, 0, 0, 0, 0};
    std::optional<SliceAxes> axes;  // given axes replace k and rotation; must be orthonormal
    std::optional<Vec4> origin;     // only with axes
};

struct FractalSettings {
    Formula formula = Formula::Julia;
    FieldKind field = FieldKind::Escape;
    // the Douady rabbit: connected, with a period-3 attracting cycle inside
    Vec4 c{-0.123, 0.745, 0.0, 0.0};
    int max_iterations = 16;
    double bailout = 4.0;
    int max_period = 16;             // 0 turns period detection off
    double period_tolerance = 1e-3;  // in the units of q
    FractalPrecision precision = FractalPrecision::Auto;  // multi-resolution bricks (render.lod)
    SliceSettings slice;
};

struct LatticeSettings {
    std::array<int, 3> dims{192, 192, 192};
    Vec3 box_min{-1.5, -1.5, -1.5};
    Vec3 box_max{1.5, 1.5, 1.5};
    int brick_size = 32;  // brick edge B in cells (storage layout; the image does not depend on it)
    // The scene-space direction of each lattice axis (orthonormal; the box rotates about the scene's
    // origin). Not a scene key: a volume file's orientation sets it (host/volume/volume_scene.h).
    std::array<Vec3, 3> axes{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
};

struct CameraSettings {
    Projection projection = Projection::Perspective;
    Vec3 eye{0.9, -2.2, 3.2};
    Vec3 target{0, 0, 0};
    Vec3 up{0, 0, 1};
    double fov_deg = 36.0;       // vertical field of view, perspective
    double ortho_height = 3.4;   // world units spanned by the image height, orthographic
};

struct TransferPoint {
    double value = 0;
    Vec4 rgba{0, 0, 0, 0};  // colour and opacity per voxel of path length, all in [0, 1]
};
struct TransferSettings {
    std::array<double, 2> domain{0.0, 1.0};  // field values mapped onto the table
    int lut_size = 1024;
    std::vector<TransferPoint> points;       // sorted by value, at least two
    bool color_by_period = true;
    std::vector<Vec3> period_palette;        // colour of period 1, 2, 3 ...
};

struct Light {
    Vec3 direction{0, 0, 1};  // towards the light, world space
    Vec3 color{1, 1, 1};
    double intensity = 1.0;
};
struct ShadingSettings {
    ShadingModel model = ShadingModel::BlinnPhong;
    double ambient = 0.3;
    double diffuse = 0.7;
    double specular = 0.25;
    double shininess = 24.0;
    double gradient_reference = 0.05;  // |gradient| per voxel that gets full shading
    bool headlight = true;
    std::vector<Light> lights;         // at most 4 (3 with the headlight)
};

struct RenderSettings {
    RenderMode mode = RenderMode::Composite;
    CompositeOrder order = CompositeOrder::FrontToBack;
    double step = 0.5;                 // voxel units
    bool jitter = false;
    double early_termination = 0.99;   // opacity at which a ray stops; 1 disables
    double iso_value = 0.95;           // isosurface mode
    bool skip_empty = true;            // skip empty macro cells (composite mode); the image is the same
    int macro_cell = 8;                // macro-cell edge, voxels: a power of two in [2, 64]
    int width = 768;
    int height = 768;
    Vec3 background{0.02, 0.02, 0.035};
    // Multi-resolution rendering (docs/lod.md): bricks of every level made on demand, the level of
    // each sample from its pixel footprint (one voxel about one pixel at lod_bias 0, coarser above).
    bool lod = false;
    double lod_bias = 0.0;
};

// A raw file's layout (volume.raw); without it a raw file's name must say (NAME_WxHxD_TYPE.raw).
struct RawVolumeSettings {
    std::array<int, 3> dims{2, 2, 2};
    std::string type = "uint8";        // uint8, int8, uint16, int16, uint32, int32, float32, float64
    std::string byte_order = "little";  // little or big
    Vec3 spacing{1, 1, 1};
    double header_bytes = 0;            // bytes before the voxels (a whole number)
};

// What is rendered: the fractal (the "Fractal Volumes" paper's test problem), or a scanner or
// simulation volume read from a file (docs/formats.md). For a file, the lattice, the transfer
// function and the placement in the scene's box come from the file and volume.* (docs/scene.md).
struct VolumeSettings {
    VolumeSource source = VolumeSource::Fractal;
    std::string path;                       // a file or a DICOM directory; relative to the scene file
    std::optional<RawVolumeSettings> raw;   // a raw file's layout
    std::optional<std::array<double, 2>> window;  // [level, width] in the data's units (HU for CT)
    std::string preset = "auto";            // host/volume/presets.h; "none": transfer.points as given
    std::string colormap;                   // empty: the preset's colours; a name or a ParaView JSON file
};

struct Scene {
    VolumeSettings volume;
    FractalSettings fractal;
    LatticeSettings lattice;
    CameraSettings camera;
    TransferSettings transfer;
    ShadingSettings shading;
    RenderSettings render;
};

// The built-in default scene (the struct defaults plus the default transfer
// function and palette).
Scene defaultScene();

}  // namespace fracvol
