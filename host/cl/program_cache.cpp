#include "host/cl/program_cache.h"

#include <chrono>
#include <utility>

#include "host/cl/program.h"

namespace fracvol::cl_util {

ProgramCache::ProgramCache(cl::Context context, cl::Device device, std::string extra_options)
    : context_(std::move(context)), device_(std::move(device)), extra_options_(std::move(extra_options)) {}

cl::Program& ProgramCache::get(const char* source, const std::string& name, const std::string& options) {
    std::string all = options;
    if (!extra_options_.empty()) all += (all.empty() ? "" : " ") + extra_options_;
    const std::string key = name + '\n' + all;
    if (auto it = programs_.find(key); it != programs_.end()) return it->second;
    const auto t0 = std::chrono::steady_clock::now();
    cl::Program program = buildProgram(context_, device_, source, name, all);
    build_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return programs_.emplace(key, std::move(program)).first->second;
}

}  // namespace fracvol::cl_util
