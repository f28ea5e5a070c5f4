#include "host/render/lod_device.h"

#include <stdexcept>
#include <string>

#include "host/common/error.h"
#include "host/reference/reference_lod_device.h"
#include "kernels/shared/brick.h"
#include "kernels/shared/brick_source.h"

namespace fracvol {

std::unique_ptr<LodDevice> makeOpenClLodDevice(const std::string& selector, const std::string& extra);

void LodDevice::checkResume(std::size_t pixels, const std::vector<FvLodResume>& resume) {
    if (!resume.empty() && resume.size() != pixels)
        throw std::logic_error("renderTile: " + std::to_string(resume.size()) + " resume states for " +
                               std::to_string(pixels) + " pixels");
}

void LodDevice::checkAprons(const std::vector<LodBrickJob>& jobs, const std::vector<float>& apron_values) const {
    if (apron_values.size() != std::size_t(shared::fv_apron_voxels(brick_shift_)) * jobs.size())
        throw std::logic_error("produceFromAprons: " + std::to_string(apron_values.size()) + " apron values for " +
                               std::to_string(jobs.size()) + " bricks");
}

std::size_t LodDevice::slotBytes() const { return std::size_t(shared::fv_slot_voxels(brick_shift_)) * 9; }

std::unique_ptr<LodDevice> makeLodDevice(const std::string& backend, const std::string& device_selector,
                                         const std::string& extra_build_options) {
    if (backend == "reference") return makeReferenceLodDevice();
    if (backend == "opencl") return makeOpenClLodDevice(device_selector, extra_build_options);
    throw InputError("backend '" + backend + "': expected opencl or reference");
}

}  // namespace fracvol
