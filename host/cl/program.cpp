#include "host/cl/program.h"

#include "host/cl/cl_error.h"
#include "host/cl/device.h"
#include "host/common/error.h"

namespace fracvol::cl_util {

std::string buildOptions(const std::string& extra) {
    // No -Werror: a warning on a compiler we never saw must not stop a render.
    // Warnings are the build-time kernel check's business (cmake/check_kernel.cmake).
    std::string options = "-cl-std=CL1.2";
    if (!extra.empty()) options += " " + extra;
    return options;
}

std::string describeDevice(const cl::Device& device) {
    return "'" + device.getInfo<CL_DEVICE_NAME>() + "' (" + device.getInfo<CL_DEVICE_VERSION>() + ", driver " +
           device.getInfo<CL_DRIVER_VERSION>() + ")";
}

cl::Program buildProgram(const cl::Context& context, const cl::Device& device, const char* source,
                         const std::string& name, const std::string& extra_options) {
    const std::string options = buildOptions(extra_options);
    cl::Program program;
    try {
        program = cl::Program(context, std::string(source));
    } catch (const cl::Error& e) {
        rethrow(e, "creating program " + name);
    }
    try {
        program.build({device}, options.c_str());
    } catch (const cl::Error& e) {
        std::string log;
        try {
            log = program.getBuildInfo<CL_PROGRAM_BUILD_LOG>(device);
        } catch (const cl::Error&) {
            log = "(no build log available)";
        }
        throw RuntimeError("building kernel program " + name + " for device " + describeDevice(device) +
                           " with options '" + options + "' failed with " + clErrorName(e.err()) + "; build log:\n" +
                           log + "\n" + kOtherDeviceHint);
    }
    return program;
}

}  // namespace fracvol::cl_util
