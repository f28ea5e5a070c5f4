#include "tools/devices_command.h"

#include <CLI/CLI.hpp>
#include <cstdio>

#include "host/cl/device.h"
#include "host/cl/kernel_path.h"
#include "host/cl/cl_error.h"
#include "host/common/error.h"

namespace fracvol::cli {

std::function<int()> addDevicesCommand(CLI::App& app) {
    app.add_subcommand("devices", "List OpenCL platforms and devices (index and name work with --device)");
    return [] {
        const auto devices = cl_util::listDevices();
        if (devices.empty()) {
            std::fprintf(stderr, "fracvol: no OpenCL platform or device found (install pocl-opencl-icd)\n");
            return 1;
        }
        int unfit = 0;
        for (const auto& d : devices) {
            std::printf("%d: %s / %s (%s, %s, %d compute units, %.1f GiB global memory, %.1f GiB largest buffer)\n",
                        d.index, d.platform.c_str(), d.name.c_str(), d.type.c_str(), d.version.c_str(),
                        d.compute_units, d.global_mem_bytes / double(1ull << 30), d.max_alloc_bytes / double(1ull << 30));
            // the kernel path, asked of the device's own compiler (a tiny program)
            std::string path;
            try {
                cl_util::requireDeviceCanRunKernels(d);
                cl::Context context(d.device);
                path = cl_util::kernelPathName(cl_util::queryKernelPath(context, d.device));
            } catch (const cl::Error& e) {
                path = "unavailable: " + cl_util::describe(e, "probing the kernel path");
                ++unfit;
            } catch (const std::exception& e) {
                path = std::string("unavailable: ") + e.what();
                ++unfit;
            }
            std::printf("   kernel path: %s\n", path.c_str());
        }
        return unfit == int(devices.size()) ? 1 : 0;
    };
}

}  // namespace fracvol::cli
