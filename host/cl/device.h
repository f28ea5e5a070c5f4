#pragma once
// Finding and describing OpenCL devices.
#include <cstdint>
#include <string>
#include <vector>

#include "host/cl/cl_include.h"

namespace fracvol::cl_util {

struct DeviceInfo {
    int index = 0;  // position in the flat list over all platforms
    std::string platform;
    std::string name;
    std::string type;  // "CPU", "GPU", "accelerator"
    std::string version;  // CL_DEVICE_VERSION: "OpenCL 3.0 PoCL ... HSTR: <target>"
    int compute_units = 0;
    std::uint64_t global_mem_bytes = 0;
    std::uint64_t max_alloc_bytes = 0;
    bool compiler_available = true;
    cl::Device device;
};

// Every device of every platform; an empty list when there is no platform.
std::vector<DeviceInfo> listDevices();

// `selector` is empty (the first device), a decimal index into listDevices(),
// or a case-insensitive substring of "platform / device name". Throws
// InputError naming the selector and listing the devices when nothing
// matches, RuntimeError when there is no OpenCL device at all.
DeviceInfo selectDevice(const std::string& selector);

// Why a device cannot run fracvol's kernels (an OpenCL version below 1.2, a
// version string that names none, no compiler), or an empty string when it
// can. A pure function of the device's answers, so tests can give it any.
std::string deviceUnfitReason(const std::string& version, bool compiler_available);

// What a user can do when a device cannot run fracvol, for the messages that say so.
extern const char* const kOtherDeviceHint;

// Throws RuntimeError naming the device, the reason and what to do instead
// when deviceUnfitReason finds one.
void requireDeviceCanRunKernels(const DeviceInfo& device);

}  // namespace fracvol::cl_util
