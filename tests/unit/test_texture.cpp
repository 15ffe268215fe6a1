// Texture lookup with the convention of SCENE_FORMAT.md ("Texture
// coordinates"): texel centres at s = (i + 0.5) / W, t = 1 - (j + 0.5) / H.
#include <gtest/gtest.h>

#include <limits>
#include <string>

#include "raytracer/core/error.h"
#include "raytracer/image/image.h"
#include "raytracer/scene/texture.h"
#include "temp_dir_test.h"

namespace {

// 4 x 2 texels, texel (x, y) = (x, y, 10 x + y): every texel distinct and
// exactly representable, so blends can be checked by hand.
rt::Texture gridTexture() {
    rt::Texture texture;
    texture.width = 4;
    texture.height = 2;
    for (int y = 0; y < 2; ++y)
        for (int x = 0; x < 4; ++x) texture.texels.push_back(rt::Color(rt::Float(x), rt::Float(y), rt::Float(10 * x + y)));
    return texture;
}

void expectColorNear(const rt::Color &actual, const rt::Color &expected, double tolerance = 1e-5) {
    EXPECT_NEAR(actual.x, expected.x, tolerance);
    EXPECT_NEAR(actual.y, expected.y, tolerance);
    EXPECT_NEAR(actual.z, expected.z, tolerance);
}

rt::Color average(const rt::Color &a, const rt::Color &b) { return (a + b) * rt::Float(0.5); }

}  // namespace

TEST(TextureSample, TexelCentresGiveTheTexelExactly) {
    rt::Texture texture = gridTexture();
    for (int y = 0; y < 2; ++y) {
        for (int x = 0; x < 4; ++x) {
            rt::Float u = (rt::Float(x) + rt::Float(0.5)) / 4;
            rt::Float v = 1 - (rt::Float(y) + rt::Float(0.5)) / 2;
            EXPECT_EQ(texture.sample(u, v), texture.texel(x, y)) << x << ", " << y;
        }
    }
}

TEST(TextureSample, HalfWayBetweenTexelsAverages) {
    rt::Texture texture = gridTexture();
    // s = 0.5 -> x = 1.5, between columns 1 and 2 of the top row (t = 0.75).
    expectColorNear(texture.sample(0.5f, 0.75f), average(texture.texel(1, 0), texture.texel(2, 0)));
    // t = 0.5 -> y = 0.5, between rows 0 and 1 of column 0.
    expectColorNear(texture.sample(0.125f, 0.5f), average(texture.texel(0, 0), texture.texel(0, 1)));
    // A quarter of the way from column 0 to 1: x = 0.25 -> s = 0.75 / 4.
    expectColorNear(texture.sample(0.1875f, 0.75f), texture.texel(0, 0) * 0.75f + texture.texel(1, 0) * 0.25f);
}

TEST(TextureSample, EdgesWrapBetweenFirstAndLastColumn) {
    rt::Texture texture = gridTexture();
    rt::Color seam = average(texture.texel(3, 0), texture.texel(0, 0));
    // u = 0 -> x = -0.5: half column 3 (wrapped), half column 0.
    expectColorNear(texture.sample(0.0f, 0.75f), seam);
    // u = 1 wraps to 0.
    expectColorNear(texture.sample(1.0f, 0.75f), seam);
    // A tiny negative u wraps to just below 1 (or, in float, to 0): same seam.
    expectColorNear(texture.sample(-1e-9f, 0.75f), seam);
    // v = 0 and v = 1: y = H - 0.5, half the bottom row, half the top (wrapped).
    rt::Color verticalSeam = average(texture.texel(0, 1), texture.texel(0, 0));
    expectColorNear(texture.sample(0.125f, 0.0f), verticalSeam);
    expectColorNear(texture.sample(0.125f, 1.0f), verticalSeam);
}

TEST(TextureSample, VNearOneIsTheTopRowOfTheFile) {
    rt::Texture texture = gridTexture();
    EXPECT_EQ(texture.sample(0.375f, 0.75f), texture.texel(1, 0));  // top row
    EXPECT_EQ(texture.sample(0.375f, 0.25f), texture.texel(1, 1));  // bottom row
}

TEST(TextureSample, ScaleRepeatsAndNegativeCoordinatesWrap) {
    rt::Texture texture = gridTexture();
    // scaleU 2: u = 0.0625 and 0.5625 both land on s = 0.125 (column 0);
    // scaleV 3: v = 0.25 -> t = 0.75 (top row).
    EXPECT_EQ(texture.sample(0.0625f, 0.25f, 2, 3), texture.texel(0, 0));
    EXPECT_EQ(texture.sample(0.5625f, 0.25f, 2, 3), texture.texel(0, 0));
    // v = 0.25 / 3 * 1 -> t = 0.25 (bottom row); column 3 from u = -0.0625 * 2 = -0.125 -> s = 0.875.
    expectColorNear(texture.sample(-0.0625f, 0.25f / 3, 2, 3), texture.texel(3, 1));
    // Negative u: -0.875 -> s = 0.125.
    EXPECT_EQ(texture.sample(-0.875f, 0.75f), texture.texel(0, 0));
    // Large coordinates repeat too: u = 5.375 -> s = 0.375.
    EXPECT_EQ(texture.sample(5.375f, -1.25f), texture.texel(1, 0));
}

TEST(TextureSample, NonFiniteCoordinatesDoNotCrash) {
    rt::Texture texture = gridTexture();
    rt::Color c = texture.sample(std::numeric_limits<rt::Float>::quiet_NaN(), std::numeric_limits<rt::Float>::infinity());
    EXPECT_TRUE(rt::isFinite(c));
}

class TextureFileTest : public rt_test::TempDirTest {};

TEST_F(TextureFileTest, P3P6AndPngOfTheSamePixelsSampleIdentically) {
    rt::Rgb8Image image;
    image.width = 3;
    image.height = 2;
    image.pixels = {255, 0, 0, 0, 255, 0, 0, 0, 255, 10, 20, 30, 128, 128, 128, 250, 5, 77};
    rt::writePPM(path("t3.ppm"), image, true);
    rt::writePPM(path("t6.ppm"), image, false);
    rt::writePNG(path("t.png"), image);
    rt::Texture p3 = rt::loadTexture(path("t3.ppm"));
    rt::Texture p6 = rt::loadTexture(path("t6.ppm"));
    rt::Texture png = rt::loadTexture(path("t.png"));

    ASSERT_EQ(p3.width, 3);
    ASSERT_EQ(p3.height, 2);
    // Texels are byte / 255 with no sRGB decoding; row 0 = top of the file.
    EXPECT_EQ(p3.texel(2, 1), rt::Color(250 / 255.0f, 5 / 255.0f, 77 / 255.0f));
    EXPECT_EQ(p3.texel(1, 1), rt::Color(128 / 255.0f));
    EXPECT_EQ(p3.texels, p6.texels);
    EXPECT_EQ(p3.texels, png.texels);

    const rt::Float uvs[][2] = {{0.1f, 0.2f}, {0.5f, 0.75f}, {0.0f, 0.0f}, {0.99f, 0.51f}, {-3.3f, 7.7f}};
    for (const auto &uv : uvs) {
        EXPECT_EQ(p3.sample(uv[0], uv[1]), p6.sample(uv[0], uv[1]));
        EXPECT_EQ(p3.sample(uv[0], uv[1]), png.sample(uv[0], uv[1]));
    }
    // The top-left texel centre: s = 1/6, t = 0.75.
    expectColorNear(png.sample(rt::Float(1) / 6, 0.75f), rt::Color(1, 0, 0));
}

TEST_F(TextureFileTest, MissingFileNamesThePath) {
    try {
        rt::loadTexture(path("missing.png"));
        FAIL() << "no error";
    } catch (const rt::InputError &e) {
        EXPECT_NE(std::string(e.what()).find(path("missing.png")), std::string::npos) << e.what();
    }
}
