// File volumes in levels (docs/lod.md, "File volumes"): the filtered levels against an independent
// filter, the bricks of both devices, images the same for every budget, tile and store state, and
// level 0 against the flat renderer of the same file.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <unistd.h>

#include "host/common/error.h"
#include "host/lod/file_levels.h"
#include "host/lod/lod_renderer.h"
#include "host/render/lod_device.h"
#include "host/render/render_job.h"
#include "host/volume/volume_scene.h"
#include "host/volume/volume_stats.h"
#include "kernels/shared/brick_source.h"
#include "tests/test_support.h"

namespace fracvol::lod {
namespace {

namespace fs = std::filesystem;
using volume::Volume;

// A uint16 volume of a few soft blobs on a ramp with a little hashed noise, not a power of two on
// any axis, anisotropic, and oriented (rotated 30 degrees about z and flipped along y), so that
// the levels' edges, the spacing and the orientation are all exercised.
std::shared_ptr<Volume> blobs(std::array<std::int64_t, 3> dims = {70, 52, 41}, bool oriented = true) {
    volume::VolumeHeader h;
    h.format = "synthetic blobs";
    h.dims = dims;
    h.type = volume::VoxelType::UInt16;
    h.spacing = {1.0, 1.25, 1.5};
    if (oriented) {
        const double c = std::cos(std::numbers::pi / 6), s = std::sin(std::numbers::pi / 6);
        h.direction = {{{c, s, 0}, {s, -c, 0}, {0, 0, 1}}};
    }
    auto v = std::make_shared<Volume>(volume::allocateVolume(h, "blobs", volume::ReadLimits{}));
    auto* p = reinterpret_cast<std::uint16_t*>(v->voxels.data());
    const double centres[3][3] = {{0.3, 0.4, 0.5}, {0.7, 0.6, 0.4}, {0.5, 0.5, 0.75}};
    for (std::int64_t z = 0; z < dims[2]; ++z)
        for (std::int64_t y = 0; y < dims[1]; ++y)
            for (std::int64_t x = 0; x < dims[0]; ++x) {
                const double u[3] = {double(x) / double(dims[0] - 1), double(y) / double(dims[1] - 1),
                                     double(z) / double(dims[2] - 1)};
                double f = 300.0 * u[0];
                for (const auto& c : centres) {
                    const double d2 = (u[0] - c[0]) * (u[0] - c[0]) + (u[1] - c[1]) * (u[1] - c[1]) +
                                      (u[2] - c[2]) * (u[2] - c[2]);
                    f += 3000.0 * std::exp(-d2 / 0.012);
                }
                const std::uint32_t hsh = std::uint32_t(x * 73856093u) ^ std::uint32_t(y * 19349663u) ^
                                          std::uint32_t(z * 83492791u);
                f += double(hsh % 97);
                p[std::size_t(x + dims[0] * (y + dims[1] * z))] = std::uint16_t(std::min(f, 65535.0));
            }
    return v;
}

struct FileScene {
    Scene scene;
    LodFileVolume file;
};

// The scene `fracvol render --volume` would make for `vol`, at size x size, in levels.
FileScene fileScene(std::shared_ptr<Volume> vol, int size = 64, int brick = 8) {
    Scene base = defaultScene();
    base.volume.source = VolumeSource::File;
    base.volume.path = "blobs";
    base.render.width = size;
    base.render.height = size;
    base.render.lod = true;
    base.lattice.brick_size = brick;
    const volume::VolumeScene vs = volume::sceneForVolume(base, *vol, volume::volumeStats(*vol));
    return {vs.scene, {vol, vs.window}};
}

std::unique_ptr<LodDevice> openclDevice() { return makeLodDevice("opencl", ""); }

Image renderWith(LodDevice& device, const FileScene& fs, std::uint64_t budget, LodFrameStats* st = nullptr,
                 BrickStore* store = nullptr, int tile = 32) {
    LodOptions o;
    o.cache_bytes = budget;
    o.store = store;
    o.tile = tile;
    LodRenderer r(device, fs.scene, o, &fs.file);
    return r.render(fs.scene.camera, st);
}

bool sameBytes(const Image& a, const Image& b) { return test::sameColourBytes(a, b); }

double coverage(const Image& img) { return test::meanAlpha(img); }

// The camera of `s` moved back along its view by `factor` (a far view samples coarse levels).
CameraSettings movedBack(const Scene& s, double factor) {
    CameraSettings c = s.camera;
    for (int a = 0; a < 3; ++a) c.eye[a] = c.target[a] + (c.eye[a] - c.target[a]) * factor;
    return c;
}

// --- the levels ---

TEST(FileLevelsTest, EachLevelIsTheTentFilterOfTheOneBelow) {
    const auto vol = blobs({37, 20, 11}, false);
    const Pyramid p = makePyramid({37, 20, 11}, 4);
    ASSERT_GE(p.levels, 3);
    const volume::ValueWindow window{100, 2100};
    const FileLevels levels(vol, window, p, 3);
    const auto* raw = reinterpret_cast<const std::uint16_t*>(vol->voxels.data());
    // level 0: the window's map, as the flat renderer's bricks
    const volume::FileBrickSource flat(vol, window, 1);
    for (int z = 0; z < 11; z += 3)
        for (int y = 0; y < 20; y += 3)
            for (int x = 0; x < 37; x += 2) ASSERT_EQ(levels.value(0, x, y, z), flat.mappedValue(x, y, z));
    // level L + 1 in double, straight from the definition: sum of w(dx) w(dy) w(dz) v(2j + d), the
    // faces repeated, for every voxel
    std::vector<double> below(std::size_t(37 * 20 * 11));
    for (std::size_t i = 0; i < below.size(); ++i) below[i] = (double(raw[i]) - 100.0) / 2000.0;
    Dims64 n = p.dims(0);
    for (int l = 1; l < p.levels; ++l) {
        const Dims64 m = p.dims(l);
        std::vector<double> next(std::size_t(m[0] * m[1] * m[2]));
        const double w[3] = {0.25, 0.5, 0.25};
        for (std::int64_t z = 0; z < m[2]; ++z)
            for (std::int64_t y = 0; y < m[1]; ++y)
                for (std::int64_t x = 0; x < m[0]; ++x) {
                    double s = 0;
                    for (int dz = -1; dz <= 1; ++dz)
                        for (int dy = -1; dy <= 1; ++dy)
                            for (int dx = -1; dx <= 1; ++dx) {
                                const std::int64_t X = std::clamp<std::int64_t>(2 * x + dx, 0, n[0] - 1);
                                const std::int64_t Y = std::clamp<std::int64_t>(2 * y + dy, 0, n[1] - 1);
                                const std::int64_t Z = std::clamp<std::int64_t>(2 * z + dz, 0, n[2] - 1);
                                s += w[dx + 1] * w[dy + 1] * w[dz + 1] * below[std::size_t(X + n[0] * (Y + n[1] * Z))];
                            }
                    next[std::size_t(x + m[0] * (y + m[1] * z))] = s;
                    // float sums of values about 1: a few float steps, accumulated over the levels
                    ASSERT_NEAR(levels.value(l, x, y, z), s, 1e-5 * l) << "level " << l << " voxel " << x << " " << y << " " << z;
                }
        below = std::move(next);
        n = m;
    }
    // the same levels whatever the thread count
    const FileLevels one(vol, window, p, 1);
    const Dims64 last = p.dims(p.levels - 1);
    for (std::int64_t z = 0; z < last[2]; ++z)
        for (std::int64_t x = 0; x < last[0]; ++x) ASSERT_EQ(one.value(p.levels - 1, x, 0, z), levels.value(p.levels - 1, x, 0, z));
}

TEST(FileLevelsTest, ApronHoldsTheLevelsVoxelsRepeatedPastItsFaces) {
    const auto vol = blobs({37, 20, 11}, false);
    const Pyramid p = makePyramid({37, 20, 11}, 4);
    const FileLevels levels(vol, {0, 4000}, p);
    const int E = 4 + 3;
    std::vector<float> apron(std::size_t(E * E * E));
    for (const BrickKey key : {BrickKey{0, 0, 0, 0}, BrickKey{0, 8, 4, 2}, BrickKey{1, 4, 2, 1}, BrickKey{2, 2, 1, 0}}) {
        levels.fillApron(key, apron.data());
        const Dims64 n = p.dims(key.level);
        for (int jz = 0; jz < E; ++jz)
            for (int jy = 0; jy < E; ++jy)
                for (int jx = 0; jx < E; ++jx) {
                    const auto at = [&](std::int64_t b, int j, std::int64_t len) {
                        return std::clamp<std::int64_t>(b * 4 - 1 + j, 0, len - 1);
                    };
                    ASSERT_EQ(apron[std::size_t(jx + E * (jy + E * jz))],
                              levels.value(key.level, at(key.x, jx, n[0]), at(key.y, jy, n[1]), at(key.z, jz, n[2])))
                        << "brick " << key.level << " " << key.x << " " << key.y << " " << key.z << " apron " << jx
                        << " " << jy << " " << jz;
                }
    }
}

TEST(FileLevelsTest, StoreKeyNamesTheFileTheWindowAndTheBrickSize) {
    const auto vol = blobs({20, 20, 20}, false);
    fs::path dir = fs::temp_directory_path() / ("fracvol_file_key_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    const fs::path file = dir / "v.raw";
    { std::ofstream(file) << "x"; }
    vol->header.files = {file};
    const std::string k = fileStoreKey(*vol, {0, 100}, 16);
    EXPECT_NE(fileStoreKey(*vol, {0, 101}, 16), k);
    EXPECT_NE(fileStoreKey(*vol, {0, 100}, 32), k);
    { std::ofstream(file) << "xy"; }  // another size
    EXPECT_NE(fileStoreKey(*vol, {0, 100}, 16), k);
    fs::remove_all(dir);
}

// --- the bricks and the images ---

TEST(FileLodTest, BricksOfBothDevicesAreIdentical) {
    const FileScene s = fileScene(blobs(), 32, 8);
    const auto& d = s.file.volume->header.dims;
    const Pyramid p = makePyramid({d[0], d[1], d[2]}, 8);
    const auto levels = std::make_shared<const FileLevels>(s.file.volume, s.file.window, p);
    const FileLodSource source(levels, [](float, float) { return false; });
    auto twin = makeLodDevice("reference", "");
    auto cl = openclDevice();
    for (LodDevice* dev : {twin.get(), cl.get()}) {
        dev->createPool(p.shift, 8);
        dev->prepare();
    }
    const std::vector<BrickKey> keys{{0, 0, 0, 0}, {0, 8, 6, 5}, {1, 2, 1, 1}, {2, 1, 1, 0}};
    const std::vector<int> slots{1, 2, 3, 4};
    const LodMade a = source.make(*twin, keys, slots), b = source.make(*cl, keys, slots);
    EXPECT_EQ(a.produced.cell_minmax, b.produced.cell_minmax);
    std::vector<std::uint8_t> sa(twin->slotBytes()), sb(cl->slotBytes());
    for (int slot : slots) {
        twin->readSlot(slot, sa.data());
        cl->readSlot(slot, sb.data());
        EXPECT_EQ(sa, sb) << "slot " << slot;
    }
    // and the slot holds the level's voxels: slot voxel (x, y, z) is level voxel B key + (x, y, z)
    const int e = 9;
    twin->readSlot(3, sa.data());
    float v;
    std::memcpy(&v, sa.data() + 4 * std::size_t(2 + e * (3 + e * 4)), 4);
    EXPECT_EQ(v, levels->value(1, 2 * 8 + 2, 1 * 8 + 3, 1 * 8 + 4));
}

TEST(FileLodTest, ImageIsTheSameForEveryBudgetTileAndStore) {
    FileScene s = fileScene(blobs(), 96, 8);
    s.scene.camera = movedBack(s.scene, 1.5);
    s.scene.render.lod_bias = 0.5;  // coarser: the near side at level 0, the far side at level 1
    auto device = openclDevice();
    LodFrameStats all;
    const Image reference = renderWith(*device, s, 64 << 20, &all);
    EXPECT_GT(coverage(reference), 0.02);
    ASSERT_GT(all.bricks_used, 40u);
    LodRenderer probe(*device, s.scene, LodOptions{}, &s.file);
    // the image samples more than one level
    const LodFrame frame = makeLodFrame(s.scene, probe.pyramid());
    double dist = 0;
    for (int a = 0; a < 3; ++a) dist += (s.scene.camera.eye[a] - s.scene.camera.target[a]) * (s.scene.camera.eye[a] - s.scene.camera.target[a]);
    dist = std::sqrt(dist);
    EXPECT_LT(levelAt(frame, dist - volume::kSceneRadius), levelAt(frame, dist + volume::kSceneRadius));
    // every brick resident at once, half of them (tiles of 16), and budgets shrunk until refused
    // (tiles of 8): the smallest holds one tile's bricks
    for (const auto& [slots, tile] : {std::pair<std::uint64_t, int>{all.bricks_used, 32}, {all.bricks_used / 2, 16}}) {
        const Image img = renderWith(*device, s, slots * bytesPerSlot(8), nullptr, nullptr, tile);
        EXPECT_TRUE(sameBytes(reference, img)) << slots << " slots, tiles of " << tile;
    }
    std::uint64_t slots = all.bricks_used, smallest = slots;
    while (slots >= 2) {
        slots = slots * 3 / 4;
        try {
            LodFrameStats st;
            const Image img = renderWith(*device, s, slots * bytesPerSlot(8), &st, nullptr, 8);
            EXPECT_TRUE(sameBytes(reference, img)) << slots << " slots";
            EXPECT_GT(st.evictions, 0u) << slots << " slots";
            smallest = slots;
        } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find("needs at least"), std::string::npos) << e.what();
            break;
        }
    }
    EXPECT_LT(smallest, all.bricks_used / 2);
    // the store: cold writes every brick made, warm reads them, the same bytes
    const fs::path dir = fs::temp_directory_path() / ("fracvol_file_store_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    LodFrameStats cold, warm;
    Image a, b;
    {
        BrickStore store(dir, fileStoreKey(*s.file.volume, s.file.window, 8));
        a = renderWith(*device, s, 64 << 20, &cold, &store);
    }
    {
        BrickStore store(dir, fileStoreKey(*s.file.volume, s.file.window, 8));
        b = renderWith(*device, s, 64 << 20, &warm, &store);
    }
    fs::remove_all(dir);
    EXPECT_GT(cold.produced, 8u);
    EXPECT_EQ(warm.produced, 0u);
    EXPECT_EQ(warm.from_store, cold.produced);
    EXPECT_TRUE(sameBytes(reference, a));
    EXPECT_TRUE(sameBytes(reference, b));
}

TEST(FileLodTest, EmptyBricksAreNotMadeAndChangeNothing) {
    // the preset leaves the ramp and the noise invisible: many bricks hold nothing to see
    FileScene s = fileScene(blobs(), 48, 8);
    auto device = openclDevice();
    LodOptions o;
    o.cache_bytes = 64 << 20;
    LodFrameStats proved, made;
    const Image a = LodRenderer(*device, s.scene, o, &s.file).render(s.scene.camera, &proved);
    o.prove_empty = false;  // made anyway
    const Image b = LodRenderer(*device, s.scene, o, &s.file).render(s.scene.camera, &made);
    EXPECT_GT(proved.proved_empty, 0u);
    EXPECT_EQ(made.proved_empty, 0u);
    EXPECT_GT(made.produced, proved.produced);
    EXPECT_GT(coverage(a), 0.05);
    EXPECT_TRUE(sameBytes(a, b));
}

TEST(FileLodTest, LevelZeroMatchesTheFlatRendererOfTheFile) {
    // close enough that every sample takes level 0: the flat renderer's image of the same file,
    // within the differences of the sample grids (anchored at the eye vs at the shell)
    FileScene s = fileScene(blobs(), 96, 8);
    s.scene.render.lod_bias = -3;
    auto device = openclDevice();
    LodRenderer r(*device, s.scene, LodOptions{}, &s.file);
    const LodFrame frame = makeLodFrame(s.scene, r.pyramid());
    ASSERT_EQ(levelAt(frame, 8.0), 0) << "the view must sample level 0 only";
    const Image lod = r.render(s.scene.camera);
    Scene flat_scene = s.scene;
    flat_scene.render.lod = false;
    const volume::FileBrickSource source(s.file.volume, s.file.window);
    auto backend = test::openclBackend();
    const RenderResult flat = renderScene(flat_scene, source, *backend, false);
    EXPECT_GT(coverage(flat.image), 0.1);
    const test::ImageDiff d = test::compareImages(flat.image, lod, 0.05);
    EXPECT_GE(d.fraction_within, 0.90) << test::writeFailureImages("lod_file_flat", flat.image, lod);
    EXPECT_LT(d.mean_abs, 0.01);
}

TEST(FileLodTest, LevelsBeyondTheHostBudgetAreRefused) {
    const FileScene s = fileScene(blobs(), 32, 8);
    auto device = makeLodDevice("reference", "");
    LodOptions o;
    o.cache_bytes = 1 << 20;
    o.host_bytes = (1 << 20) + (32 << 20);  // the pool and the scratch, nothing for the volume
    try {
        LodRenderer r(*device, s.scene, o, &s.file);
        FAIL() << "accepted";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("--host-cache-mb"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("filtered levels"), std::string::npos) << e.what();
    }
}

}  // namespace
}  // namespace fracvol::lod
