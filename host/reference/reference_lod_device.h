#pragma once
// The C++ twin of the multi-resolution device (host/render/lod_device.h).
#include <memory>

#include "host/render/lod_device.h"

namespace fracvol {

std::unique_ptr<LodDevice> makeReferenceLodDevice();

}  // namespace fracvol
