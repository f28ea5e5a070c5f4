// The image comparison every image test rests on: it must reject what it is
// meant to reject (a NaN, an infinity, a wrong size), not only pass equal images.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "tests/test_support.h"

namespace fracvol {
namespace {

Image flatImage(int w, int h, float value) {
    Image img;
    img.width = w;
    img.height = h;
    img.rgba.assign(4 * std::size_t(w) * h, value);
    img.depth.assign(std::size_t(w) * h, std::numeric_limits<float>::infinity());
    return img;
}

// The ways tests use the result: the maximum alone, the mean, the fraction within.
void expectEveryCheckFails(const test::ImageDiff& d, double tolerance, const char* what) {
    EXPECT_FALSE(d.max_abs <= tolerance) << what << ": max " << d.max_abs;
    EXPECT_FALSE(d.mean_abs <= tolerance) << what << ": mean " << d.mean_abs;
    EXPECT_LT(d.fraction_within, 1.0) << what;
}

TEST(CompareImagesTest, EqualImagesAreWithinAnyTolerance) {
    const Image a = flatImage(5, 3, 0.25f);
    const auto d = test::compareImages(a, a, 0.0);
    EXPECT_EQ(d.max_abs, 0.0);
    EXPECT_EQ(d.mean_abs, 0.0);
    EXPECT_EQ(d.fraction_within, 1.0);
    EXPECT_EQ(d.non_finite, 0u);
}

TEST(CompareImagesTest, DifferencesAreMeasuredPerChannel) {
    const Image a = flatImage(4, 2, 0.5f);
    Image b = a;
    b.rgba[4 * 5 + 2] = 0.75f;  // pixel 5, blue
    const auto d = test::compareImages(a, b, 0.1);
    EXPECT_DOUBLE_EQ(d.max_abs, 0.25);
    EXPECT_DOUBLE_EQ(d.mean_abs, 0.25 / 32);
    EXPECT_DOUBLE_EQ(d.fraction_within, 7.0 / 8);
}

// A NaN anywhere, in either image, alone or everywhere, fails every check.
TEST(CompareImagesTest, NanInEitherImageFailsEveryCheck) {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const Image good = flatImage(6, 4, 0.5f);
    Image one_nan = good;
    one_nan.rgba[4 * 7 + 3] = nan;
    expectEveryCheckFails(test::compareImages(good, one_nan, 0.01), 0.01, "one NaN in b");
    expectEveryCheckFails(test::compareImages(one_nan, good, 0.01), 0.01, "one NaN in a");
    const Image all_nan = flatImage(6, 4, nan);
    const auto d = test::compareImages(all_nan, all_nan, 0.01);
    expectEveryCheckFails(d, 0.01, "NaN everywhere in both");
    EXPECT_EQ(d.fraction_within, 0.0);
    EXPECT_EQ(d.non_finite, 4u * 6 * 4);
}

TEST(CompareImagesTest, InfinityFailsEvenWhenBothImagesHoldIt) {
    const float inf = std::numeric_limits<float>::infinity();
    Image a = flatImage(3, 3, 0.5f);
    a.rgba[0] = inf;
    expectEveryCheckFails(test::compareImages(a, a, 0.01), 0.01, "+inf in both");
    Image b = flatImage(3, 3, 0.5f);
    b.rgba[5] = -inf;
    expectEveryCheckFails(test::compareImages(flatImage(3, 3, 0.5f), b, 0.01), 0.01, "-inf in b");
}

// Depth is +infinity where nothing was hit (Image), so that is no defect; NaN is.
TEST(CompareImagesTest, NanDepthFailsInfiniteDepthDoesNot) {
    const Image a = flatImage(3, 2, 0.5f);
    EXPECT_EQ(test::compareImages(a, a, 0.0).max_abs, 0.0) << "+inf depth where nothing was hit";
    Image b = a;
    b.depth[4] = std::numeric_limits<float>::quiet_NaN();
    expectEveryCheckFails(test::compareImages(a, b, 0.01), 0.01, "NaN depth");
}

TEST(CompareImagesTest, SizeMismatchOrEmptyFailsEveryCheck) {
    expectEveryCheckFails(test::compareImages(flatImage(4, 3, 0), flatImage(3, 4, 0), 1.0), 1.0, "4x3 vs 3x4");
    expectEveryCheckFails(test::compareImages(Image{}, Image{}, 1.0), 1.0, "empty");
    Image short_pixels = flatImage(4, 3, 0);
    short_pixels.rgba.resize(8);
    expectEveryCheckFails(test::compareImages(flatImage(4, 3, 0), short_pixels, 1.0), 1.0, "rgba shorter than 4wh");
}

}  // namespace
}  // namespace fracvol
