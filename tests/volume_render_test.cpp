// A volume read from a file, rendered: its bricks equal the flat path's, anisotropic spacing and
// the orientation are honoured, and the image is a pure function of the scene (brick size, nodes).
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "host/render/brick_pool.h"
#include "host/render/render_job.h"
#include "host/volume/file_brick_source.h"
#include "host/volume/readers.h"
#include "host/volume/volume_scene.h"
#include "host/volume/volume_stats.h"
#include "tests/test_support.h"

namespace fracvol {
namespace {

using volume::Volume;
using volume::VoxelType;

// A float32 volume of dims with value f(x, y, z) at voxel (x, y, z) and the given spacing.
std::shared_ptr<Volume> makeVolume(std::array<std::int64_t, 3> dims, volume::Vec3 spacing,
                                   const std::function<float(double, double, double)>& f_world) {
    volume::VolumeHeader h;
    h.format = "test";
    h.dims = dims;
    h.type = VoxelType::Float32;
    h.spacing = spacing;
    auto v = std::make_shared<Volume>(volume::allocateVolume(h, "test", {}));
    float* out = reinterpret_cast<float*>(v->voxels.data());
    for (std::int64_t z = 0; z < dims[2]; ++z)
        for (std::int64_t y = 0; y < dims[1]; ++y)
            for (std::int64_t x = 0; x < dims[0]; ++x)
                *out++ = f_world(x * spacing[0], y * spacing[1], z * spacing[2]);
    return v;
}

// A scene for `volume`: no shading, the "none" preset with a step opacity at 0.5 of the window
// [0, 1], orthographic, looking along -`view` at the centre.
struct Rendered {
    Image image;
    Scene scene;
};
// uniform_opacity >= 0: every value that opacity per step instead.
Rendered renderVolume(RenderBackend& backend, const std::shared_ptr<Volume>& v, const volume::Vec3& view,
                      const volume::Vec3& up, int brick_size = 16, int nodes = 1, double uniform_opacity = -1) {
    Scene base = defaultScene();
    base.volume.source = VolumeSource::File;
    base.volume.path = "test";
    base.volume.preset = "none";
    base.volume.window = std::array<double, 2>{0.5, 1.0};  // [0, 1]
    base.transfer.domain = {0, 1};
    base.transfer.points = {{0.0, {1, 1, 1, 0}}, {0.49, {1, 1, 1, 0}}, {0.51, {1, 1, 1, 1}}, {1.0, {1, 1, 1, 1}}};
    if (uniform_opacity >= 0)
        base.transfer.points = {{0.0, {1, 1, 1, uniform_opacity}}, {1.0, {1, 1, 1, uniform_opacity}}};
    base.shading.model = ShadingModel::None;
    base.camera.projection = Projection::Orthographic;
    base.camera.eye = {4 * view[0], 4 * view[1], 4 * view[2]};
    base.camera.target = {0, 0, 0};
    base.camera.up = up;
    base.camera.ortho_height = 2.6;
    base.render.width = base.render.height = 160;
    base.render.early_termination = 1.0;
    base.lattice.brick_size = brick_size;
    const volume::VolumeStats stats = volume::volumeStats(*v);
    const volume::VolumeScene vs = volume::sceneForVolume(base, *v, stats);
    const volume::FileBrickSource source(v, vs.window);
    distrib::ClusterConfig config;
    config.nodes = nodes;
    RenderResult r = renderScene(vs.scene, source, backend, false, config);
    return {r.image, vs.scene};
}

// Width of the silhouette along the middle row and height along the middle column, in pixels
// (sums of alpha: sub-pixel).
std::array<double, 2> silhouette(const Image& img) {
    double w = 0, h = 0;
    for (int x = 0; x < img.width; ++x) w += img.rgba[4 * (std::size_t(img.height / 2) * img.width + x) + 3];
    for (int y = 0; y < img.height; ++y) h += img.rgba[4 * (std::size_t(y) * img.width + img.width / 2) + 3];
    return {w, h};
}

// A ball of radius 28 world units in a box of 64 (1 inside, 0 outside, linear over a unit shell).
float ball(double x, double y, double z) {
    const double d = std::sqrt((x - 32) * (x - 32) + (y - 32) * (y - 32) + (z - 32) * (z - 32));
    return static_cast<float>(std::clamp(28.5 - d, 0.0, 1.0));
}

TEST(VolumeRender, ASphereOnATwoToOneGridRendersAsASphere) {
    auto backend = test::openclBackend();
    // 2:1:1 spacing: 33 voxels of 2 along x span what 65 of 1 span along y and z
    const auto v = makeVolume({33, 65, 65}, {2, 1, 1}, ball);
    for (const auto& [view, up, what] : {std::tuple{volume::Vec3{0, 0, 1}, volume::Vec3{0, 1, 0}, "along z (x by y)"},
                                         std::tuple{volume::Vec3{0, 1, 0}, volume::Vec3{0, 0, 1}, "along y (x by z)"}}) {
        const Rendered r = renderVolume(*backend, v, view, up);
        const auto [w, h] = silhouette(r.image);
        ASSERT_GT(w, 40) << what;
        EXPECT_NEAR(w / h, 1.0, 0.01) << what << ": width " << w << " px, height " << h << " px";
    }
}

TEST(VolumeRender, StepsAreEvenInTheWorldOnAnAnisotropicGrid) {
    // a uniform faint medium, 64 world units deep along x (32 coarse voxels of 2) and along y (64
    // fine voxels of 1): both absorb as 64 units of the smallest spacing, 1 - (1 - o)^64 (counting
    // steps in voxels instead would give x half the path: 1 - (1 - o)^32)
    auto backend = test::openclBackend();
    const auto v = makeVolume({33, 65, 65}, {2, 1, 1}, [](double, double, double) { return 0.75f; });
    const double o = 0.01, expected = 1 - std::pow(1 - o, 64.0);
    const std::size_t centre = 4 * (std::size_t(80) * 160 + 80) + 3;
    const Rendered along_x = renderVolume(*backend, v, {1, 0, 0}, {0, 0, 1}, 16, 1, o);
    const Rendered along_y = renderVolume(*backend, v, {0, 1, 0}, {0, 0, 1}, 16, 1, o);
    EXPECT_NEAR(along_x.image.rgba[centre], expected, 2e-3);
    EXPECT_NEAR(along_y.image.rgba[centre], expected, 2e-3);
}

TEST(VolumeRender, TheOrientationMirrorsAndRotatesTheImage) {
    auto backend = test::openclBackend();
    // an object with no mirror symmetry: a large ball towards +x, +y and a small one towards -x, -y
    const auto f = [](double x, double y, double z) {
        const double d1 = std::sqrt((x - 44) * (x - 44) + (y - 38) * (y - 38) + (z - 32) * (z - 32));
        const double d2 = std::sqrt((x - 20) * (x - 20) + (y - 20) * (y - 20) + (z - 32) * (z - 32));
        return static_cast<float>(std::clamp(std::max(12.5 - d1, 6.5 - d2), 0.0, 1.0));
    };
    const auto plain = makeVolume({65, 65, 65}, {1, 1, 1}, f);
    auto flipped = makeVolume({65, 65, 65}, {1, 1, 1}, f);
    flipped->header.direction = {{{-1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};  // index x runs towards -x (RAS-like)
    const Rendered a = renderVolume(*backend, plain, {0, 0, 1}, {0, 1, 0});
    const Rendered b = renderVolume(*backend, flipped, {0, 0, 1}, {0, 1, 0});
    // b is a mirrored left to right
    Image mirrored = b.image;
    for (int y = 0; y < b.image.height; ++y)
        for (int x = 0; x < b.image.width; ++x)
            for (int k = 0; k < 4; ++k)
                mirrored.rgba[4 * (std::size_t(y) * b.image.width + x) + k] =
                    b.image.rgba[4 * (std::size_t(y) * b.image.width + (b.image.width - 1 - x)) + k];
    mirrored.depth = a.image.depth;  // depth is not compared
    const test::ImageDiff d = test::compareImages(a.image, mirrored, 0.02);
    EXPECT_GT(d.fraction_within, 0.995) << "max " << d.max_abs;
    // and not trivially: a itself is not symmetric
    Image a_mirrored = a.image;
    for (int y = 0; y < a.image.height; ++y)
        for (int x = 0; x < a.image.width; ++x)
            for (int k = 0; k < 4; ++k)
                a_mirrored.rgba[4 * (std::size_t(y) * a.image.width + x) + k] =
                    a.image.rgba[4 * (std::size_t(y) * a.image.width + (a.image.width - 1 - x)) + k];
    EXPECT_LT(test::compareImages(a.image, a_mirrored, 0.02).fraction_within, 0.98);
}

TEST(VolumeRender, ProducedBricksEqualTheFlatLatticesBricks) {
    // the same mapped values through setLattice (the flat path: gradients on the whole lattice,
    // then pool 0) and through the file source (apron blocks): bit-identical slots
    auto backend = test::referenceBackend();
    const auto v = makeVolume({23, 17, 30}, {1.5, 1, 0.5}, [](double x, double y, double z) {
        return static_cast<float>(std::sin(0.3 * x) * std::cos(0.2 * y) + 0.05 * z);
    });
    const volume::FileBrickSource source(v, {-1.0, 3.0});
    HostLattice flat;
    flat.dims = {23, 17, 30};
    for (int z = 0; z < 30; ++z)
        for (int y = 0; y < 17; ++y)
            for (int x = 0; x < 23; ++x) flat.values.push_back(source.mappedValue(x, y, z));
    flat.periods.assign(flat.values.size(), 0);
    backend->configureBricks(8);
    backend->setLattice(flat);
    const BrickLayout layout = brickLayout(flat.dims, 8);
    const int pool = backend->createPool(layout, layout.count());
    std::vector<BrickPlacement> all;
    for (int b = 0; b < layout.count(); ++b) all.push_back({b, b});
    source.produce(*backend, pool, all, 2);
    const std::size_t bytes = layout.slotVoxels() * kPoolBytesPerVoxel + 1;
    std::vector<std::uint8_t> a(bytes), b(bytes);
    for (int brick = 0; brick < layout.count(); ++brick) {
        backend->readBrickInto(0, brick, a.data());
        backend->readBrickInto(pool, brick, b.data());
        ASSERT_EQ(a, b) << "brick " << brick;
    }
}

#ifndef FRACVOL_SHARED_DATA
#error "FRACVOL_SHARED_DATA must name ../shared/data"
#endif

TEST(VolumeRender, AFileImageIsTheSameForEveryBrickSizeAndNodeCount) {
    auto backend = test::openclBackend();
    Scene base = defaultScene();
    base.volume.source = VolumeSource::File;
    base.volume.path = std::string(FRACVOL_SHARED_DATA) + "/ct_tooth_nrrd/tooth.nhdr";
    base.render.width = base.render.height = 96;
    const volume::LoadedVolume l = volume::loadSceneVolume(base);
    Image first;
    for (const auto& [brick, nodes] : {std::pair{32, 1}, std::pair{16, 1}, std::pair{8, 3}}) {
        Scene s = l.scene.scene;
        s.lattice.brick_size = brick;
        distrib::ClusterConfig config;
        config.nodes = nodes;
        const RenderResult r = renderScene(s, *l.source, *backend, false, config);
        if (first.rgba.empty()) {
            first = r.image;
            double alpha = 0;
            for (std::size_t i = 3; i < first.rgba.size(); i += 4) alpha += first.rgba[i];
            ASSERT_GT(alpha, 0.1 * 96 * 96) << "the tooth must show";
            continue;
        }
        EXPECT_EQ(r.image.rgba, first.rgba) << "brick size " << brick << ", " << nodes << " nodes";
    }
    // and the twin agrees within the kernels' tolerance
    auto twin = test::referenceBackend();
    const RenderResult t = renderScene(l.scene.scene, *l.source, *twin, false);
    const test::ImageDiff d = test::compareImages(first, t.image, 2e-3);
    EXPECT_GT(d.fraction_within, 0.999) << "max " << d.max_abs;
}

}  // namespace
}  // namespace fracvol
