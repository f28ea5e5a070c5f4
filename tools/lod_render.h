#pragma once
// `fracvol render` in levels (render.lod, docs/lod.md): one frame or a sequence (--frames with
// --camera-path or --zoom-to/--zoom), bricks made on demand within --cache-mb, kept in --store.
#include "tools/render_steps.h"

namespace fracvol::cli {

// Whether these options ask for the multi-resolution renderer whatever the scene says.
bool wantsLodRender(const RenderOptions& o);
int runLodRender(const RenderOptions& o);

}  // namespace fracvol::cli
