#include "host/cl/program.h"

#include "host/cl/cl_error.h"
#include "host/common/error.h"

namespace fracvol::cl_util {

std::string buildOptions(const std::string& extra) {
    std::string options = "-cl-std=CL1.2 -Werror";
    if (!extra.empty()) options += " " + extra;
    return options;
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
        throw RuntimeError("building kernel program " + name + " with options '" + options + "' failed with " +
                           clErrorName(e.err()) + "; build log:\n" + log);
    }
    return program;
}

}  // namespace fracvol::cl_util
