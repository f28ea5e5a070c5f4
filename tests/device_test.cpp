// Devices that cannot run fracvol are refused with the reason; the runtime
// build options never turn a warning into a failed render.
#include <gtest/gtest.h>

#include "host/cl/device.h"
#include "host/cl/program.h"

namespace fracvol::cl_util {
namespace {

TEST(DeviceUnfitReasonTest, AcceptsOpenCl12AndLater) {
    EXPECT_EQ(deviceUnfitReason("OpenCL 1.2 CUDA", true), "");
    EXPECT_EQ(deviceUnfitReason("OpenCL 3.0 PoCL HSTR: pthread-x86_64-pc-linux-gnu-haswell", true), "");
    EXPECT_EQ(deviceUnfitReason("OpenCL 2.0 AMD-APP (3444.0)", true), "");
}

TEST(DeviceUnfitReasonTest, RefusesOlderVersionsNamingThem) {
    const std::string r = deviceUnfitReason("OpenCL 1.1 Mesa", true);
    EXPECT_NE(r.find("OpenCL 1.1"), std::string::npos) << r;
    EXPECT_NE(r.find("1.2 or later"), std::string::npos) << r;
    EXPECT_NE(deviceUnfitReason("OpenCL 1.0", true), "");
    EXPECT_NE(deviceUnfitReason("OpenCL 0.9", true), "");
}

TEST(DeviceUnfitReasonTest, RefusesUnreadableVersionsAndMissingCompilers) {
    EXPECT_NE(deviceUnfitReason("", true).find("names no OpenCL version"), std::string::npos);
    EXPECT_NE(deviceUnfitReason("Vendor 9", true).find("'Vendor 9'"), std::string::npos);
    EXPECT_NE(deviceUnfitReason("OpenCL 3.0 PoCL", false).find("no OpenCL C compiler"), std::string::npos);
}

TEST(BuildOptionsTest, RuntimeBuildsDoNotFailOnWarnings) {
    EXPECT_EQ(buildOptions().find("-Werror"), std::string::npos) << buildOptions();
    EXPECT_EQ(buildOptions("-DX=1"), "-cl-std=CL1.2 -DX=1");
}

}  // namespace
}  // namespace fracvol::cl_util
