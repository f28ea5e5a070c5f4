#include "host/render/lod_device.h"

#include "host/common/error.h"
#include "host/reference/reference_lod_device.h"
#include "kernels/shared/brick.h"

namespace fracvol {

std::unique_ptr<LodDevice> makeOpenClLodDevice(const std::string& selector, const std::string& extra);

std::size_t LodDevice::slotBytes() const { return std::size_t(shared::fv_slot_voxels(brick_shift_)) * 9; }

std::unique_ptr<LodDevice> makeLodDevice(const std::string& backend, const std::string& device_selector,
                                         const std::string& extra_build_options) {
    if (backend == "reference") return makeReferenceLodDevice();
    if (backend == "opencl") return makeOpenClLodDevice(device_selector, extra_build_options);
    throw InputError("backend '" + backend + "': expected opencl or reference");
}

}  // namespace fracvol
