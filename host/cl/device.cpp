#include "host/cl/device.h"

#include <algorithm>
#include <charconv>
#include <cctype>
#include <cstdio>

#include "host/cl/cl_error.h"
#include "host/common/error.h"

namespace fracvol::cl_util {
namespace {

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
    return s;
}

std::string typeName(cl_device_type t) {
    if (t & CL_DEVICE_TYPE_GPU) return "GPU";
    if (t & CL_DEVICE_TYPE_CPU) return "CPU";
    if (t & CL_DEVICE_TYPE_ACCELERATOR) return "accelerator";
    return "other";
}

std::string deviceList(const std::vector<DeviceInfo>& devices) {
    std::string s;
    for (const auto& d : devices) s += "\n  " + std::to_string(d.index) + ": " + d.platform + " / " + d.name;
    return s;
}

}  // namespace

std::vector<DeviceInfo> listDevices() {
    std::vector<DeviceInfo> out;
    std::vector<cl::Platform> platforms;
    try {
        cl::Platform::get(&platforms);
    } catch (const cl::Error& e) {
        // The ICD loader reports "no platform" as an error; that is an empty list.
        if (e.err() == -1001 || e.err() == CL_DEVICE_NOT_FOUND) return out;
        rethrow(e, "listing OpenCL platforms");
    }
    for (auto& p : platforms) {
        std::vector<cl::Device> devices;
        try {
            p.getDevices(CL_DEVICE_TYPE_ALL, &devices);
        } catch (const cl::Error& e) {
            if (e.err() == CL_DEVICE_NOT_FOUND) continue;
            rethrow(e, "listing devices of platform " + p.getInfo<CL_PLATFORM_NAME>());
        }
        for (auto& d : devices) {
            DeviceInfo info;
            info.index = static_cast<int>(out.size());
            info.platform = p.getInfo<CL_PLATFORM_NAME>();
            info.name = d.getInfo<CL_DEVICE_NAME>();
            info.type = typeName(d.getInfo<CL_DEVICE_TYPE>());
            info.version = d.getInfo<CL_DEVICE_VERSION>();
            info.compute_units = static_cast<int>(d.getInfo<CL_DEVICE_MAX_COMPUTE_UNITS>());
            info.global_mem_bytes = d.getInfo<CL_DEVICE_GLOBAL_MEM_SIZE>();
            info.max_alloc_bytes = d.getInfo<CL_DEVICE_MAX_MEM_ALLOC_SIZE>();
            info.compiler_available = d.getInfo<CL_DEVICE_COMPILER_AVAILABLE>() != CL_FALSE;
            info.device = d;
            out.push_back(std::move(info));
        }
    }
    return out;
}

DeviceInfo selectDevice(const std::string& selector) {
    auto devices = listDevices();
    if (devices.empty())
        throw RuntimeError(
            "no OpenCL device found: install an OpenCL driver (on Debian: apt-get install pocl-opencl-icd) "
            "or use --backend reference");
    if (selector.empty()) return devices.front();
    if (std::all_of(selector.begin(), selector.end(), [](unsigned char c) { return std::isdigit(c); })) {
        std::size_t i = 0;
        const auto [end, ec] = std::from_chars(selector.data(), selector.data() + selector.size(), i);
        if (ec == std::errc() && end == selector.data() + selector.size() && i < devices.size()) return devices[i];
        throw InputError("--device " + selector + ": no device with that index; devices are:" + deviceList(devices));
    }
    for (const auto& d : devices)
        if (lower(d.platform + " / " + d.name).find(lower(selector)) != std::string::npos) return d;
    throw InputError("--device '" + selector + "': no device matches; devices are:" + deviceList(devices));
}

const char* const kOtherDeviceHint =
    "hint: pick another device with --device (list them with `fracvol devices`), or render on the host with "
    "--backend reference";

std::string deviceUnfitReason(const std::string& version, bool compiler_available) {
    int major = 0, minor = 0;
    if (std::sscanf(version.c_str(), "OpenCL %d.%d", &major, &minor) != 2)
        return "its version string '" + version + "' names no OpenCL version (expected 'OpenCL 1.2' or later)";
    if (major < 1 || (major == 1 && minor < 2))
        return "it supports OpenCL " + std::to_string(major) + "." + std::to_string(minor) +
               ", and the kernels need OpenCL 1.2 or later";
    if (!compiler_available) return "its driver has no OpenCL C compiler, and the kernels are built from source";
    return {};
}

void requireDeviceCanRunKernels(const DeviceInfo& device) {
    const std::string reason = deviceUnfitReason(device.version, device.compiler_available);
    if (reason.empty()) return;
    throw RuntimeError("device " + std::to_string(device.index) + " (" + device.platform + " / " + device.name +
                       ") cannot run fracvol: " + reason + "; " + kOtherDeviceHint);
}

}  // namespace fracvol::cl_util
