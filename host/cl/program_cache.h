#pragma once
// The kernel programs one backend has built for its device, each once per
// source and options, with the time their builds took.
#include <map>
#include <string>

#include "host/cl/cl_include.h"

namespace fracvol::cl_util {

class ProgramCache {
public:
    // `extra_options` are appended to every program's options (tests and
    // benchmarks pass A/B knobs such as -DFV_PORTABLE).
    ProgramCache(cl::Context context, cl::Device device, std::string extra_options);

    // The program `name` built from `source` with `options`, built on first
    // use (cl_util::buildProgram: RuntimeError with the build log on failure).
    // The reference stays valid as long as the cache.
    cl::Program& get(const char* source, const std::string& name, const std::string& options = {});

    double buildSeconds() const { return build_seconds_; }

private:
    cl::Context context_;
    cl::Device device_;
    std::string extra_options_;
    std::map<std::string, cl::Program> programs_;  // by name and options
    double build_seconds_ = 0;
};

}  // namespace fracvol::cl_util
