// The kernel path a device's compiler takes (kernels/shared/interop.h,
// FV_KERNEL_PATH), as the device itself reports it.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "host/common/error.h"
#include "host/render/opencl_backend.h"

namespace fracvol {
namespace {

// What PoCL compiles for on this host when nothing overrides its target.
std::string hostPath() {
    if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq")) return "avx512";
    if (__builtin_cpu_supports("avx2")) return "avx2";
    return "portable";
}

TEST(KernelPathTest, PortableOptionForcesThePortablePath) {
    EXPECT_EQ(OpenClBackend("", "-DFV_PORTABLE").kernelPath(), "portable");
}

// tools/test.sh runs the OpenCL tests once per target of its ISA matrix and
// names the path each run must take: a run that PoCL compiled for another
// target than asked (POCL_LLVM_CPU_NAME without the matching
// POCL_KERNELLIB_NAME is ignored by Debian's PoCL) fails here instead of
// passing as a run of the wrong target.
TEST(KernelPathTest, IsThePathTheTargetTakes) {
    OpenClBackend b("");
    const std::string path = b.kernelPath();
    if (const char* expected = std::getenv("FRACVOL_EXPECT_KERNEL_PATH")) {
        EXPECT_EQ(path, expected) << "device " << b.deviceName();
    } else if (!std::getenv("POCL_LLVM_CPU_NAME") && !std::getenv("POCL_KERNELLIB_NAME") &&
               b.device().type == "CPU" && b.device().platform == "Portable Computing Language") {
        EXPECT_EQ(path, hostPath()) << "PoCL compiles for the host CPU: device " << b.deviceName();
    } else {
        EXPECT_TRUE(path == "portable" || path == "avx2" || path == "avx512") << path;
    }
}

// A program the device cannot build ends the render with everything a user
// needs: the program, the device and its target, the compiler's log and what
// to do instead (here an FV_LANES that interop.h refuses with #error).
TEST(KernelBuildErrorTest, NamesProgramDeviceLogAndHint) {
    OpenClBackend b("", "-DFV_LANES=7");
    try {
        b.kernelPath();  // builds volume.cl
        FAIL() << "a build with FV_LANES=7 succeeded";
    } catch (const RuntimeError& e) {
        const std::string m = e.what();
        for (const std::string& part : {std::string("volume.cl"), b.device().name, b.device().version,
                                        std::string("FV_LANES must be 8 or 16"), std::string("--device"),
                                        std::string("--backend reference")})
            EXPECT_NE(m.find(part), std::string::npos) << "missing '" << part << "' in: " << m;
    }
}

}  // namespace
}  // namespace fracvol
