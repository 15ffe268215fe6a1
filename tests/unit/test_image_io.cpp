// Image files: writers and readImage against hand-written bytes, so that an
// error shared by a writer and the reader cannot hide itself in a round trip.
#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include <stb/stb_image_write.h>

#include "raytracer/core/error.h"
#include "raytracer/image/image.h"
#include "temp_dir_test.h"

namespace {

class ImageIoTest : public rt_test::TempDirTest {
protected:
    // The message of the InputError readImage throws, or "" if none.
    static std::string readError(const std::string &file) {
        try {
            rt::readImage(file);
        } catch (const rt::InputError &e) {
            return e.what();
        }
        return "";
    }
};

// 3x2 pixels, row 0 = top: every byte distinct, so a swapped row, column or
// channel shows.
rt::Rgb8Image sampleImage() {
    rt::Rgb8Image image;
    image.width = 3;
    image.height = 2;
    image.pixels = {0, 1, 2, 10, 20, 30, 255, 128, 64,   // top row
                    7, 8, 9, 100, 150, 200, 33, 66, 99};  // bottom row
    return image;
}

void expectMatches8Bit(const rt::RgbImage &read, const rt::Rgb8Image &expected) {
    ASSERT_EQ(read.width, expected.width);
    ASSERT_EQ(read.height, expected.height);
    ASSERT_EQ(read.pixels.size(), expected.pixels.size());
    for (size_t i = 0; i < read.pixels.size(); ++i)
        EXPECT_EQ(read.pixels[i], float(expected.pixels[i]) / 255.0f) << "value " << i;
}

// Little-endian / big-endian bytes of a float, written out by hand below.
std::string le(uint32_t bits) {
    return {char(bits & 0xff), char((bits >> 8) & 0xff), char((bits >> 16) & 0xff), char(bits >> 24)};
}
std::string be(uint32_t bits) {
    return {char(bits >> 24), char((bits >> 16) & 0xff), char((bits >> 8) & 0xff), char(bits & 0xff)};
}
// IEEE 754 single-precision bit patterns.
constexpr uint32_t kOne = 0x3f800000, kTwo = 0x40000000, kThree = 0x40400000;
constexpr uint32_t kFour = 0x40800000, kFive = 0x40a00000, kSix = 0x40c00000;
constexpr uint32_t kHalf = 0x3f000000, kQuarter = 0x3e800000;

}  // namespace

TEST(ImageFormatFromPath, RecognisesExtensionsCaseInsensitively) {
    rt::ImageFormat format;
    ASSERT_TRUE(rt::imageFormatFromPath("out.ppm", &format));
    EXPECT_EQ(format, rt::ImageFormat::PPM);
    ASSERT_TRUE(rt::imageFormatFromPath("dir/OUT.PNG", &format));
    EXPECT_EQ(format, rt::ImageFormat::PNG);
    ASSERT_TRUE(rt::imageFormatFromPath("a.b/render.Pfm", &format));
    EXPECT_EQ(format, rt::ImageFormat::PFM);
    EXPECT_FALSE(rt::imageFormatFromPath("photo.jpg", &format));
    EXPECT_FALSE(rt::imageFormatFromPath("noextension", &format));
    EXPECT_FALSE(rt::imageFormatFromPath("dir.png/noextension", &format));
    EXPECT_FALSE(rt::imageFormatFromPath("image.ppm.txt", &format));
}

TEST_F(ImageIoTest, WritesBinaryPpmBytes) {
    rt::writePPM(path("a.ppm"), sampleImage(), false);
    std::string header = "P6\n3 2\n255\n";
    std::string bytes = readBytes(path("a.ppm"));
    ASSERT_EQ(bytes.size(), header.size() + 18);
    EXPECT_EQ(bytes.substr(0, header.size()), header);
    EXPECT_EQ((unsigned char)bytes[header.size() + 8], 64);   // top-right blue
    EXPECT_EQ((unsigned char)bytes[header.size() + 9], 7);    // bottom-left red
}

TEST_F(ImageIoTest, RoundTripsP6P3AndPng) {
    rt::writePPM(path("a.ppm"), sampleImage(), false);
    rt::writePPM(path("b.ppm"), sampleImage(), true);
    rt::writePNG(path("c.png"), sampleImage());
    EXPECT_EQ(readBytes(path("b.ppm")).substr(0, 11), "P3\n3 2\n255\n");
    expectMatches8Bit(rt::readImage(path("a.ppm")), sampleImage());
    expectMatches8Bit(rt::readImage(path("b.ppm")), sampleImage());
    expectMatches8Bit(rt::readImage(path("c.png")), sampleImage());
}

TEST_F(ImageIoTest, RoundTripsPfmExactly) {
    rt::RgbImage image(2, 3);
    for (size_t i = 0; i < image.pixels.size(); ++i) image.pixels[i] = float(i) * 0.37f - 1.5f;
    image.at(1, 2, 2) = 12345.678f;
    rt::writePFM(path("a.pfm"), image);
    rt::RgbImage read = rt::readImage(path("a.pfm"));
    ASSERT_EQ(read.width, 2);
    ASSERT_EQ(read.height, 3);
    EXPECT_EQ(read.pixels, image.pixels);
}

TEST_F(ImageIoTest, WritesPfmLittleEndianBottomRowFirst) {
    rt::RgbImage image(1, 2);
    image.at(0, 0, 0) = 1, image.at(0, 0, 1) = 2, image.at(0, 0, 2) = 3;  // top
    image.at(0, 1, 0) = 4, image.at(0, 1, 1) = 5, image.at(0, 1, 2) = 6;  // bottom
    rt::writePFM(path("a.pfm"), image);
    std::string expected = "PF\n1 2\n-1\n" + le(kFour) + le(kFive) + le(kSix) + le(kOne) + le(kTwo) + le(kThree);
    EXPECT_EQ(readBytes(path("a.pfm")), expected);
}

TEST_F(ImageIoTest, ReadsLittleEndianPfmTopRowFirst) {
    std::string file = write("le.pfm", "PF\n1 2\n-1.0\n" + le(kFour) + le(kFive) + le(kSix) + le(kOne) +
                             le(kTwo) + le(kThree));
    rt::RgbImage image = rt::readImage(file);
    ASSERT_EQ(image.width, 1);
    ASSERT_EQ(image.height, 2);
    EXPECT_EQ(image.pixels, (std::vector<float>{1, 2, 3, 4, 5, 6}));
}

TEST_F(ImageIoTest, ReadsBigEndianPfm) {
    std::string file = write("be.pfm", "PF\n2 1\n1.0\n" + be(kOne) + be(kTwo) + be(kThree) + be(kFour) +
                             be(kFive) + be(kSix));
    rt::RgbImage image = rt::readImage(file);
    ASSERT_EQ(image.width, 2);
    ASSERT_EQ(image.height, 1);
    EXPECT_EQ(image.pixels, (std::vector<float>{1, 2, 3, 4, 5, 6}));
}

TEST_F(ImageIoTest, ReadsGreyscalePfmAsRgb) {
    // 1x2, bottom row (0.25) stored first.
    std::string file = write("grey.pfm", "Pf\n1 2\n-1\n" + le(kQuarter) + le(kHalf));
    rt::RgbImage image = rt::readImage(file);
    EXPECT_EQ(image.pixels, (std::vector<float>{0.5f, 0.5f, 0.5f, 0.25f, 0.25f, 0.25f}));
}

TEST_F(ImageIoTest, PfmScaleMagnitudeMultiplies) {
    std::string file = write("scaled.pfm", "Pf\n1 1\n-2.0\n" + le(kQuarter));
    EXPECT_EQ(rt::readImage(file).pixels, (std::vector<float>{0.5f, 0.5f, 0.5f}));
}

TEST_F(ImageIoTest, ReadsP3WithCommentsAndOddMaxval) {
    std::string file = write("c.ppm", "P3\n# made by hand\n2 # width\n1\n15\n15 0 5 # first pixel\n\n3 6 9");
    rt::RgbImage image = rt::readImage(file);
    ASSERT_EQ(image.width, 2);
    ASSERT_EQ(image.height, 1);
    EXPECT_EQ(image.pixels, (std::vector<float>{1.0f, 0.0f, 5.0f / 15, 3.0f / 15, 6.0f / 15, 9.0f / 15}));
}

TEST_F(ImageIoTest, ReadsP6WithHeaderCommentAndMaxval100) {
    std::string file = write("c.ppm", std::string("P6 # comment\n1 1\n100\n") + char(50) + char(100) + char(0));
    EXPECT_EQ(rt::readImage(file).pixels, (std::vector<float>{0.5f, 1.0f, 0.0f}));
}

TEST_F(ImageIoTest, Reads16BitP6BigEndian) {
    std::string raster = {char(0xff), char(0xff), char(0x80), char(0x00), char(0x00), char(0x01)};
    std::string file = write("16.ppm", "P6\n1 1\n65535\n" + raster);
    EXPECT_EQ(rt::readImage(file).pixels, (std::vector<float>{1.0f, 32768.0f / 65535, 1.0f / 65535}));
}

TEST_F(ImageIoTest, ReadsJpegThroughStb) {
    // A flat colour survives JPEG's 8x8 DCT up to rounding.
    std::vector<unsigned char> flat(8 * 8 * 3);
    for (size_t i = 0; i < flat.size(); i += 3) flat[i] = 200, flat[i + 1] = 100, flat[i + 2] = 50;
    ASSERT_TRUE(stbi_write_jpg(path("flat.jpg").c_str(), 8, 8, 3, flat.data(), 100));
    rt::RgbImage image = rt::readImage(path("flat.jpg"));
    ASSERT_EQ(image.width, 8);
    ASSERT_EQ(image.height, 8);
    EXPECT_NEAR(image.at(3, 4, 0), 200.0f / 255, 3.0f / 255);
    EXPECT_NEAR(image.at(3, 4, 1), 100.0f / 255, 3.0f / 255);
    EXPECT_NEAR(image.at(3, 4, 2), 50.0f / 255, 3.0f / 255);
}

TEST_F(ImageIoTest, MalformedP3ReportsPathAndLine) {
    struct Case {
        const char *contents;
        const char *where;  // "FILE:LINE:" suffix after the path
        const char *reason;
    };
    const Case cases[] = {
        {"P3\n1 1\n255\n12 x7 3\n", ":4:", "expected a pixel value, got 'x7'"},
        {"P3\n1 1\n255\n256 0 0\n", ":4:", "exceeds maxval 255"},
        {"P3\n2 1\n255\n1 2 3\n4 5\n", ":6:", "unexpected end of file"},
        {"P3\n1 1\n255\n1 2 -3\n", ":4:", "expected a pixel value, got '-3'"},
        {"P3\n1 1\n255\n1 2 3.5\n", ":4:", "expected a pixel value"},
        {"P3\n1 1\n255\n99999999999999999999 0 0\n", ":4:", "out of range"},
        {"P3\n-1 2\n255\n", ":2:", "expected a width"},
        {"P3\n2\n", ":3:", "unexpected end of file, expected a height"},
        {"P3\n0 1\n255\n", ":2:", "width 0 is out of range"},
        {"P3\n1 1\n0\n0 0 0\n", ":3:", "maxval 0 is out of range"},
        {"P3\n1 1\n65536\n0 0 0\n", ":3:", "maxval 65536 is out of range"},
        {"P3\n1 1 abc\n", ":2:", "expected a maxval, got 'abc'"},
    };
    int n = 0;
    for (const Case &c : cases) {
        std::string file = write("bad" + std::to_string(n++) + ".ppm", c.contents);
        std::string message = readError(file);
        EXPECT_NE(message.find(file + c.where), std::string::npos) << c.contents << " -> " << message;
        EXPECT_NE(message.find(c.reason), std::string::npos) << c.contents << " -> " << message;
    }
}

TEST_F(ImageIoTest, MalformedBinaryFilesReportPath) {
    const std::string cases[] = {
        "",                                        // empty
        "P6\n2 2\n255\n" + std::string(11, 'x'),   // one byte short
        "P6\n1 1\n255",                            // no raster at all
        "P6\n1 1\n300\n" + std::string("\x01\x2d") + std::string(4, '\0'),  // 16-bit 301 > maxval 300
        std::string("P6\n1 1\n100\n") + char(101) + char(0) + char(0),       // value > maxval
        "P6\n100000 100000\n255\n",                // 10^10 pixels: refused before allocating
        "P6\n16384 16384\n255\nabc",               // allowed size, but truncated
        "P3\n16384 16384\n255\n1 2 3",             // likewise as text
        "P5\n1 1\n255\nx",                         // greyscale PGM is not read
        "P3x\n1 1\n255\n0 0 0",                    // bad magic
        "PF\n1 1\n-1\n" + std::string(11, '\0'),   // float raster one byte short
        "PF\n1 1\nabc\n" + std::string(12, '\0'),  // scale not a number
        "PF\n1 1\n0\n" + std::string(12, '\0'),    // scale zero
        "Pf\n2 2\n-1\n" + std::string(12, '\0'),   // greyscale, short
        "this is not an image at all",             // not any format
        "\x89PNG\r\n\x1a\n garbage",               // PNG signature, broken body
    };
    int n = 0;
    for (const std::string &contents : cases) {
        std::string file = write("bad" + std::to_string(n++) + ".img", contents);
        std::string message = readError(file);
        EXPECT_EQ(message.rfind(file + ":", 0), 0u) << "case " << n - 1 << " -> '" << message << "'";
    }
}

TEST_F(ImageIoTest, MissingFileReportsPath) {
    std::string message = readError(path("missing.ppm"));
    EXPECT_NE(message.find(path("missing.ppm") + ": cannot open"), std::string::npos) << message;
}

TEST_F(ImageIoTest, UnwritablePathThrowsInputError) {
    std::string target = path("no_such_dir/out.ppm");
    rt::RgbImage floats(1, 1);
    for (auto write : {+[](const std::string &p) { rt::writePPM(p, sampleImage(), false); },
                       +[](const std::string &p) { rt::writePNG(p, sampleImage()); }}) {
        try {
            write(target);
            ADD_FAILURE() << "no error";
        } catch (const rt::InputError &e) {
            EXPECT_NE(std::string(e.what()).find(target), std::string::npos) << e.what();
        }
    }
    EXPECT_THROW(rt::writePFM(target, floats), rt::InputError);
}

// Only PNG and JPEG go to stb, told by their signatures: 36 bytes of text
// that stb's TGA reader took for a 12832x2313 run-length image (fuzz_image,
// over 1 s under ASan) are refused; so is a real TGA header.
TEST_F(ImageIoTest, OnlyPngAndJpegSignaturesReachStb) {
    const std::string fuzzed("\x0a\x00\x0a\x20\x32\x09\x09\x09\x09\x20\x09\x09\x20\x32\x09\x09"
                             "\x20\x20\x32\x09\x09\x09\x20\x09\x09\x20\x32\x09\x09\x09\x0d\x30\x32\x31\x31\x33",
                             36);
    std::string tga(18, '\0');
    tga[2] = 2;  // uncompressed true colour
    tga[12] = 2, tga[14] = 2, tga[16] = 24;
    tga += std::string(2 * 2 * 3, '\x7f');
    for (const std::string &bytes : {fuzzed, tga}) {
        const std::string file = path("texture.tga");
        std::ofstream(file, std::ios::binary) << bytes;
        EXPECT_EQ(readError(file), file + ": not a PPM, PFM, PNG, JPEG or EXR image");
    }
    const std::string file = path("cut.png");
    std::ofstream(file, std::ios::binary) << std::string("\x89PNG\r\n\x1a\n\0\0", 10);
    EXPECT_EQ(readError(file).rfind(file + ": damaged PNG (", 0), 0u) << readError(file);
}
