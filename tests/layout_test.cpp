// Host and device agree on the layout of the shared structs.
#include <gtest/gtest.h>

#include <cstddef>

#include "host/render/opencl_backend.h"

namespace fracvol {
namespace {

TEST(LayoutTest, SharedStructsHaveTheSameLayoutOnHostAndDevice) {
    OpenClBackend b("");
    const auto d = b.probeLayout();
    const std::vector<unsigned> host = {
        sizeof(FvFractalParams),
        offsetof(FvFractalParams, c),
        offsetof(FvFractalParams, dims_x),
        offsetof(FvFractalParams, max_iterations),
        offsetof(FvFractalParams, bailout),
        offsetof(FvFractalParams, field),
        sizeof(FvRenderParams),
        offsetof(FvRenderParams, light_dir),
        offsetof(FvRenderParams, light_color),
        offsetof(FvRenderParams, width),
        offsetof(FvRenderParams, palette_size),
        offsetof(FvRenderParams, step),
        offsetof(FvRenderParams, gradient_reference),
        offsetof(FvRenderParams, skip_empty),
        offsetof(FvRenderParams, macro_shift),
        offsetof(FvRenderParams, world_per_step),
        sizeof(shared::FvLodParams),
        offsetof(shared::FvLodParams, inv_spacing),
        offsetof(shared::FvLodParams, h0),
        offsetof(shared::FvLodParams, levels),
        offsetof(shared::FvLodParams, tile_h),
        sizeof(shared::FvLodLevel),
        offsetof(shared::FvLodLevel, win_x),
        offsetof(shared::FvLodLevel, offset),
        offsetof(shared::FvLodLevel, hi_z),
        offsetof(shared::FvLodLevel, inv_scale),
        sizeof(shared::FvLodResume),
        offsetof(shared::FvLodResume, level),
        offsetof(shared::FvLodResume, k),
        offsetof(shared::FvLodResume, skipped),
    };
    for (std::size_t i = 0; i < host.size(); ++i) EXPECT_EQ(d[i], host[i]) << "probe entry " << i;
}

}  // namespace
}  // namespace fracvol
