// The two image tests on synthetic images whose scores are worked out by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "raytracer/core/error.h"
#include "raytracer/image/image_compare.h"

namespace {

// Every channel of every pixel = level / 255.
rt::RgbImage flat8(int width, int height, int level) {
    rt::RgbImage image(width, height);
    for (float &v : image.pixels) v = float(level) / 255.0f;
    return image;
}

void setPixel8(rt::RgbImage &image, int x, int y, int level) {
    for (int c = 0; c < 3; ++c) image.at(x, y, c) = float(level) / 255.0f;
}

// 200x100, black left of column `edge`, 200/255 from it on.
rt::RgbImage verticalEdge(int edge) {
    rt::RgbImage image = flat8(200, 100, 0);
    for (int y = 0; y < 100; ++y)
        for (int x = edge; x < 200; ++x) setPixel8(image, x, y, 200);
    return image;
}

}  // namespace

TEST(CompareCoursework, ImageAgainstItselfPasses) {
    rt::RgbImage reference = verticalEdge(100);
    rt::CourseworkComparison result = rt::compareCoursework(reference, reference);
    EXPECT_EQ(result.fractionWithinTolerance, 1.0);
    EXPECT_EQ(result.fractionOutsideNeighbourhood, 0.0);
    EXPECT_EQ(result.maxChannelError, 0);
    EXPECT_TRUE(result.pass);
}

TEST(CompareCoursework, OnePixelEdgeShiftPasses) {
    // Column 99 flips from 0 to 200: 100 of 20000 pixels (0.5%) are off by
    // 200, yet each lies inside its 3x3 range [0, 200].
    rt::CourseworkComparison result = rt::compareCoursework(verticalEdge(99), verticalEdge(100));
    EXPECT_DOUBLE_EQ(result.fractionWithinTolerance, 0.995);
    EXPECT_EQ(result.fractionOutsideNeighbourhood, 0.0);
    EXPECT_EQ(result.maxChannelError, 200);
    EXPECT_TRUE(result.pass);
}

TEST(CompareCoursework, WrongSmoothRegionFails) {
    // A 5x5 patch off by 10 in a flat area: 25 of 20000 pixels (0.125%) is
    // within criterion 1 but each is outside its 3x3 range, > 0.1%.
    rt::RgbImage reference = verticalEdge(100);
    rt::RgbImage test = reference;
    for (int y = 40; y < 45; ++y)
        for (int x = 20; x < 25; ++x) setPixel8(test, x, y, 10);
    rt::CourseworkComparison result = rt::compareCoursework(test, reference);
    EXPECT_DOUBLE_EQ(result.fractionWithinTolerance, 1 - 25.0 / 20000);
    EXPECT_DOUBLE_EQ(result.fractionOutsideNeighbourhood, 25.0 / 20000);
    EXPECT_EQ(result.maxChannelError, 10);
    EXPECT_FALSE(result.pass);
}

TEST(CompareCoursework, OutsideLimitIsInclusive) {
    // 10 isolated pixels off by 10 in 100x100 = exactly 0.1%: passes; 11 fail.
    rt::RgbImage reference = flat8(100, 100, 50);
    rt::RgbImage test = reference;
    for (int i = 0; i < 10; ++i) setPixel8(test, 5 * i, 50, 60);
    rt::CourseworkComparison result = rt::compareCoursework(test, reference);
    EXPECT_DOUBLE_EQ(result.fractionOutsideNeighbourhood, 0.001);
    EXPECT_TRUE(result.pass);
    setPixel8(test, 99, 99, 60);
    EXPECT_FALSE(rt::compareCoursework(test, reference).pass);
}

TEST(CompareCoursework, OnePointFivePercentOffByThreeFails) {
    rt::RgbImage reference = flat8(100, 100, 100);
    rt::RgbImage test = reference;
    for (int i = 0; i < 150; ++i) setPixel8(test, i % 100, 2 * (i / 100), 103);
    rt::CourseworkComparison result = rt::compareCoursework(test, reference);
    EXPECT_DOUBLE_EQ(result.fractionWithinTolerance, 0.985);
    EXPECT_EQ(result.maxChannelError, 3);
    EXPECT_FALSE(result.pass);
}

TEST(CompareCoursework, WithinLimitIsInclusiveAndOffByTwoIsWithin) {
    // Everything off by 2 is "within"; then column 49 of 100x100 (1%, next
    // to an edge so inside its 3x3 range) off by 3 leaves exactly 99%.
    rt::RgbImage reference = flat8(100, 100, 0);
    for (int y = 0; y < 100; ++y)
        for (int x = 50; x < 100; ++x) setPixel8(reference, x, y, 200);
    rt::RgbImage test = reference;
    for (int y = 0; y < 100; ++y)
        for (int x = 51; x < 100; ++x) setPixel8(test, x, y, 198);
    for (int y = 0; y < 100; ++y) setPixel8(test, 49, y, 3);
    rt::CourseworkComparison result = rt::compareCoursework(test, reference);
    EXPECT_DOUBLE_EQ(result.fractionWithinTolerance, 0.99);
    EXPECT_EQ(result.fractionOutsideNeighbourhood, 0.0);
    EXPECT_TRUE(result.pass);
    setPixel8(test, 10, 10, 3);  // one more pixel off by 3
    EXPECT_FALSE(rt::compareCoursework(test, reference).pass);
}

TEST(CompareCoursework, RoundsToEightBitsFirst) {
    rt::RgbImage reference = flat8(1, 1, 100);
    rt::RgbImage test(1, 1);
    for (float &v : test.pixels) v = 102.4f / 255;  // rounds to 102: error 2
    EXPECT_EQ(rt::compareCoursework(test, reference).maxChannelError, 2);
    for (float &v : test.pixels) v = 102.6f / 255;  // rounds to 103: error 3
    EXPECT_EQ(rt::compareCoursework(test, reference).maxChannelError, 3);
}

TEST(CompareCoursework, DifferentSizesThrow) {
    EXPECT_THROW(rt::compareCoursework(flat8(4, 4, 0), flat8(4, 5, 0)), rt::InputError);
}

TEST(CompareConvergence, HandComputedSixteenBySixteen) {
    // Reference 1 everywhere. Test: the top-left 8x8 block is a checkerboard
    // of 1 +- 0.25 in all channels (its block mean stays 1); the top-right
    // block has red = 1.5.
    rt::RgbImage reference(16, 16);
    for (float &v : reference.pixels) v = 1;
    rt::RgbImage test = reference;
    for (int y = 0; y < 8; ++y) {
        for (int x = 0; x < 8; ++x) {
            for (int c = 0; c < 3; ++c) test.at(x, y, c) = (x + y) % 2 ? 1.25f : 0.75f;
            test.at(x + 8, y, 0) = 1.5f;
        }
    }
    rt::ConvergenceComparison result = rt::compareConvergence(test, reference, 8);
    // Per value (a-b)^2 / (1 + 0.01): 192 values of 0.0625 and 64 of 0.25,
    // over 16*16*3 = 768 values.
    EXPECT_NEAR(result.relMSE, (192 * 0.0625 + 64 * 0.25) / 1.01 / 768, 1e-12);
    // 2x2 blocks * 3 channels = 12 values; only the top-right red is off, by 0.5.
    EXPECT_NEAR(result.blockRelMSE, 0.25 / 1.01 / 12, 1e-12);
    // Red: mean(test) = (256 + 64 * 0.5) / 256 = 1.125; green and blue exact.
    EXPECT_NEAR(result.meanError, 0.125, 1e-12);
}

TEST(CompareConvergence, DarkReferenceUsesTheRegulariser) {
    rt::RgbImage reference(1, 1);
    rt::RgbImage test(1, 1);
    for (float &v : test.pixels) v = 0.125f;
    // 0.125^2 / (0 + 0.01) = 1.5625; mean error is infinite with a zero reference.
    rt::ConvergenceComparison result = rt::compareConvergence(test, reference, 1);
    EXPECT_NEAR(result.relMSE, 1.5625, 1e-12);
    EXPECT_EQ(result.blockRelMSE, result.relMSE);
    EXPECT_TRUE(std::isinf(result.meanError));
    EXPECT_EQ(rt::compareConvergence(reference, reference).meanError, 0.0);
}

TEST(CompareConvergence, PartialBlocksAverageThePixelsTheyHave) {
    // 3x1 with block 2: blocks {0, 1} and {2}. Red of pixel 0 is 1.5, so the
    // first block's red mean is 1.25; 2 blocks * 3 channels = 6 values.
    rt::RgbImage reference(3, 1);
    for (float &v : reference.pixels) v = 1;
    rt::RgbImage test = reference;
    test.at(0, 0, 0) = 1.5f;
    rt::ConvergenceComparison result = rt::compareConvergence(test, reference, 2);
    EXPECT_NEAR(result.blockRelMSE, 0.0625 / 1.01 / 6, 1e-12);
    EXPECT_NEAR(result.relMSE, 0.25 / 1.01 / 9, 1e-12);
    EXPECT_NEAR(result.meanError, 0.5 / 3, 1e-12);
}

TEST(CompareConvergence, NanInTestIsNeverAPass) {
    rt::RgbImage reference(2, 2);
    for (float &v : reference.pixels) v = 1;
    rt::RgbImage test = reference;
    test.at(1, 1, 2) = std::numeric_limits<float>::quiet_NaN();
    rt::ConvergenceComparison result = rt::compareConvergence(test, reference);
    EXPECT_TRUE(std::isnan(result.relMSE));
    EXPECT_TRUE(std::isnan(result.meanError));
}

TEST(CompareConvergence, DifferentSizesThrow) {
    EXPECT_THROW(rt::compareConvergence(rt::RgbImage(4, 4), rt::RgbImage(5, 4)), rt::InputError);
}
