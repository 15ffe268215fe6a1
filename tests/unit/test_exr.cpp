// OpenEXR files (image/exr.h): exact round trips of float and uint channels,
// half precision against hand-checked values, attributes, readImage on EXR,
// and damaged files that must fail with one clean line naming the file.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "raytracer/core/error.h"
#include "raytracer/image/exr.h"
#include "raytracer/image/image.h"
#include "temp_dir_test.h"

namespace {

class ExrTest : public rt_test::TempDirTest {
protected:
    // The message of the InputError readExrFile throws; fails the test if it
    // throws nothing or something else.
    static std::string readError(const std::string &file) {
        try {
            rt::readExrFile(file);
        } catch (const rt::InputError &e) {
            return e.what();
        } catch (const std::exception &e) {
            ADD_FAILURE() << file << ": not an InputError: " << e.what();
            return "";
        }
        ADD_FAILURE() << file << ": read without an error";
        return "";
    }
    // One line, starting "PATH: " with a reason after it.
    static void expectCleanError(const std::string &message, const std::string &file) {
        EXPECT_EQ(message.rfind(file + ": ", 0), 0u) << message;
        EXPECT_GT(message.size(), file.size() + 2) << message;
        EXPECT_EQ(message.find('\n'), std::string::npos) << message;
        EXPECT_EQ(message.find('\r'), std::string::npos) << message;
    }
};

uint32_t bitsOf(float value) {
    uint32_t bits;
    std::memcpy(&bits, &value, sizeof bits);
    return bits;
}

rt::ExrFile::Channel floatChannel(const std::string &name, rt::ExrFile::PixelType type, std::vector<float> values) {
    rt::ExrFile::Channel channel;
    channel.name = name;
    channel.type = type;
    channel.floats = std::move(values);
    return channel;
}

// 3x2: distinct values everywhere, so a swapped row, column or channel shows.
rt::ExrFile sampleFile(bool compress) {
    rt::ExrFile file;
    file.width = 3;
    file.height = 2;
    file.compress = compress;
    float tiny = std::numeric_limits<float>::denorm_min();
    float inf = std::numeric_limits<float>::infinity();
    file.channels.push_back(floatChannel("R", rt::ExrFile::PixelType::Float, {0.1f, -2.5f, 1e30f, tiny, 1 / 3.f, inf}));
    file.channels.push_back(floatChannel("G", rt::ExrFile::PixelType::Float, {1, 2, 3, 4, 5, 6}));
    rt::ExrFile::Channel count;
    count.name = "sampleCount";
    count.type = rt::ExrFile::PixelType::Uint;
    count.uints = {0u, 1u, 0xffffffffu, 0x80000000u, 12345678u, 7u};
    file.channels.push_back(count);
    return file;
}

// A 64x64 image of smooth values: ZIP shrinks every chunk, so the chunks hold
// compressed data (OpenEXR stores a chunk raw when compression would grow it).
rt::RgbImage smoothImage() {
    rt::RgbImage image(64, 64);
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x)
            for (int c = 0; c < 3; ++c) image.at(x, y, c) = float(x + y) / 128.0f + float(c);
    return image;
}

// Bytes of a 4-byte little-endian integer, as EXR stores them.
int32_t readInt32(const std::string &bytes, size_t at) {
    uint32_t value = 0;
    for (int k = 0; k < 4; ++k) value |= uint32_t(uint8_t(bytes[at + size_t(k)])) << (8 * k);
    return int32_t(value);
}
void writeInt32(std::string &bytes, size_t at, int32_t value) {
    for (int k = 0; k < 4; ++k) bytes[at + size_t(k)] = char(uint32_t(value) >> (8 * k));
}

// Offset of the 16 bytes (min.x, min.y, max.x, max.y) of the dataWindow
// attribute: name, type "box2i", size 16, then the box.
size_t dataWindowOffset(const std::string &bytes) {
    const std::string key("dataWindow\0box2i\0", 17);
    size_t at = bytes.find(key);
    EXPECT_NE(at, std::string::npos);
    EXPECT_EQ(readInt32(bytes, at + key.size()), 16);
    return at + key.size() + 4;
}

// Where chunk 0 starts: the header is followed by the offset table, 64 rows /
// 16 rows per ZIP chunk = 4 little-endian uint64, whose first entry points
// just past the table.
size_t firstChunkOffset(const std::string &bytes) {
    for (size_t at = 8; at + 8 <= bytes.size(); ++at) {
        uint64_t offset = 0;
        for (int k = 0; k < 8; ++k) offset |= uint64_t(uint8_t(bytes[at + size_t(k)])) << (8 * k);
        if (offset == at + 4 * 8) return size_t(offset);
    }
    return 0;
}

TEST_F(ExrTest, FloatAndUintChannelsRoundTripBitExact) {
    for (bool compress : {true, false}) {
        rt::ExrFile written = sampleFile(compress);
        std::string file = path(compress ? "zip.exr" : "raw.exr");
        rt::writeExrFile(file, written);
        rt::ExrFile read = rt::readExrFile(file);
        ASSERT_EQ(read.width, 3);
        ASSERT_EQ(read.height, 2);
        EXPECT_EQ(read.compress, compress);
        ASSERT_EQ(read.channels.size(), 3u);
        for (const rt::ExrFile::Channel &expected : written.channels) {
            const rt::ExrFile::Channel *got = read.find(expected.name);
            ASSERT_NE(got, nullptr) << expected.name;
            EXPECT_EQ(got->type, expected.type) << expected.name;
            EXPECT_EQ(got->uints, expected.uints) << expected.name;
            ASSERT_EQ(got->floats.size(), expected.floats.size()) << expected.name;
            for (size_t i = 0; i < expected.floats.size(); ++i)
                EXPECT_EQ(bitsOf(got->floats[i]), bitsOf(expected.floats[i])) << expected.name << " value " << i;
        }
    }
}

TEST_F(ExrTest, NanSurvivesFloatChannel) {
    rt::ExrFile written;
    written.width = written.height = 1;
    written.channels.push_back(
        floatChannel("Z", rt::ExrFile::PixelType::Float, {std::numeric_limits<float>::quiet_NaN()}));
    rt::writeExrFile(path("nan.exr"), written);
    EXPECT_TRUE(std::isnan(rt::readExrFile(path("nan.exr")).find("Z")->floats[0]));
}

TEST_F(ExrTest, HalfChannelRoundsToHalfPrecision) {
    rt::ExrFile written;
    written.width = 4;
    written.height = 2;
    // Exactly representable in half: these come back unchanged.
    std::vector<float> exact = {0.0f, 1.0f, -0.5f, 0.25f, 2048.0f, 65504.0f, 0.099975586f, 6.1035156e-05f};
    // Hand-checked roundings (11 significant bits, round to nearest even):
    // 1/3 = 0x3555 = 0.333251953125, 0.1 = 0x2e66 = 0.0999755859375,
    // 1 + 2^-11 is a tie -> 1 (even), 1 + 3 * 2^-11 is a tie -> 1 + 2^-9,
    // 2049 -> 2048 (tie to even), 70000 overflows to +inf.
    std::vector<float> inexact = {1.0f / 3.0f, 0.1f, 1.0f + 1.0f / 2048.0f, 1.0f + 3.0f / 2048.0f,
                                  2049.0f, 70000.0f, -1.0f / 3.0f, 3.14159265f};
    std::vector<float> expected = {0.333251953125f, 0.0999755859375f, 1.0f, 1.001953125f,
                                   2048.0f, std::numeric_limits<float>::infinity(), -0.333251953125f, 3.140625f};
    written.channels.push_back(floatChannel("exact", rt::ExrFile::PixelType::Half, exact));
    written.channels.push_back(floatChannel("inexact", rt::ExrFile::PixelType::Half, inexact));
    rt::writeExrFile(path("half.exr"), written);

    rt::ExrFile read = rt::readExrFile(path("half.exr"));
    const rt::ExrFile::Channel *gotExact = read.find("exact");
    const rt::ExrFile::Channel *gotInexact = read.find("inexact");
    ASSERT_NE(gotExact, nullptr);
    ASSERT_NE(gotInexact, nullptr);
    EXPECT_EQ(gotExact->type, rt::ExrFile::PixelType::Half);
    EXPECT_EQ(gotExact->floats, exact);
    EXPECT_EQ(gotInexact->floats, expected);
    for (size_t i = 0; i + 1 < inexact.size(); ++i) {
        if (std::isinf(expected[i])) continue;
        // Half keeps 11 significant bits: relative error at most 2^-11.
        EXPECT_LE(std::fabs(gotInexact->floats[i] - inexact[i]), std::fabs(inexact[i]) * (1.0f / 2048.0f)) << i;
    }
}

TEST_F(ExrTest, AttributesRoundTrip) {
    rt::ExrFile written = sampleFile(true);
    written.strings["rt.scene"] = "scenes/my scene.json";
    written.strings["comments"] = "caf\xc3\xa9 \xe2\x80\x94 \xe6\x97\xa5\xe6\x9c\xac, two  spaces";
    written.strings["empty"] = "";
    written.ints["rt.spp"] = 4096;
    written.ints["rt.negative"] = -7;
    written.doubles["rt.seconds"] = 0.1;
    written.doubles["rt.huge"] = 1e300;
    rt::writeExrFile(path("attributes.exr"), written);

    rt::ExrFile read = rt::readExrFile(path("attributes.exr"));
    EXPECT_EQ(read.strings, written.strings);
    EXPECT_EQ(read.ints, written.ints);
    ASSERT_EQ(read.doubles.size(), 2u);
    EXPECT_EQ(read.doubles.at("rt.seconds"), 0.1);  // double, not rounded to float
    EXPECT_EQ(read.doubles.at("rt.huge"), 1e300);
}

TEST_F(ExrTest, WriteExrGivesHalfOrFloatRgbThatReadImageReads) {
    rt::RgbImage image(2, 1);
    image.pixels = {1.0f / 3.0f, 0.5f, 2.0f, 100.0f, 0.1f, 0.0f};
    rt::writeEXR(path("half.exr"), image, false, {{"software", "raytracer"}});
    rt::writeEXR(path("float.exr"), image, true);

    rt::ExrFile half = rt::readExrFile(path("half.exr"));
    ASSERT_EQ(half.channels.size(), 3u);
    EXPECT_EQ(half.find("R")->type, rt::ExrFile::PixelType::Half);
    EXPECT_EQ(half.strings.at("software"), "raytracer");
    EXPECT_EQ(rt::readExrFile(path("float.exr")).find("B")->type, rt::ExrFile::PixelType::Float);

    rt::RgbImage readHalf = rt::readImage(path("half.exr"));
    ASSERT_EQ(readHalf.width, 2);
    ASSERT_EQ(readHalf.height, 1);
    std::vector<float> expectedHalf = {0.333251953125f, 0.5f, 2.0f, 100.0f, 0.0999755859375f, 0.0f};
    EXPECT_EQ(readHalf.pixels, expectedHalf);
    EXPECT_EQ(rt::readImage(path("float.exr")).pixels, image.pixels);
}

TEST_F(ExrTest, ReadImageKeepsRowOrderAndReadsYAsGrey) {
    rt::ExrFile rgb;
    rgb.width = 1;
    rgb.height = 2;
    // Written B, G, R: readImage picks channels by name, not by position.
    rgb.channels.push_back(floatChannel("B", rt::ExrFile::PixelType::Float, {3, 6}));
    rgb.channels.push_back(floatChannel("G", rt::ExrFile::PixelType::Float, {2, 5}));
    rgb.channels.push_back(floatChannel("R", rt::ExrFile::PixelType::Float, {1, 4}));
    rgb.channels.push_back(floatChannel("A", rt::ExrFile::PixelType::Float, {9, 9}));
    rt::writeExrFile(path("rgba.exr"), rgb);
    EXPECT_EQ(rt::readImage(path("rgba.exr")).pixels, (std::vector<float>{1, 2, 3, 4, 5, 6}));  // top row first

    rt::ExrFile grey;
    grey.width = 2;
    grey.height = 1;
    grey.channels.push_back(floatChannel("Y", rt::ExrFile::PixelType::Half, {0.25f, 8.0f}));
    rt::writeExrFile(path("grey.exr"), grey);
    EXPECT_EQ(rt::readImage(path("grey.exr")).pixels, (std::vector<float>{0.25f, 0.25f, 0.25f, 8, 8, 8}));
}

TEST_F(ExrTest, ReadImageWithoutRgbNamesTheFileAndItsChannels) {
    rt::ExrFile depth;
    depth.width = depth.height = 1;
    depth.channels.push_back(floatChannel("Z", rt::ExrFile::PixelType::Float, {1}));
    std::string file = path("depth.exr");
    rt::writeExrFile(file, depth);
    try {
        rt::readImage(file);
        FAIL() << "read without an error";
    } catch (const rt::InputError &e) {
        EXPECT_EQ(std::string(e.what()), file + ": no R, G, B (or Y) channels; the file has Z");
    }
}

TEST_F(ExrTest, IsExrFileChecksTheMagicNumber) {
    rt::writeEXR(path("a.exr"), smoothImage(), false);
    EXPECT_TRUE(rt::isExrFile(path("a.exr")));
    EXPECT_EQ(readBytes(path("a.exr")).substr(0, 4), std::string("\x76\x2f\x31\x01", 4));
    EXPECT_FALSE(rt::isExrFile(write("short.exr", std::string("\x76\x2f\x31", 3))));
    EXPECT_FALSE(rt::isExrFile(write("ppm.exr", "P3\n1 1\n255\n0 0 0\n")));
    EXPECT_FALSE(rt::isExrFile(path("missing.exr")));
}

TEST_F(ExrTest, TruncatedFilesThrowCleanInputError) {
    std::string whole = path("whole.exr");
    rt::writeEXR(whole, smoothImage(), false);
    std::string bytes = readBytes(whole);
    ASSERT_GT(bytes.size(), 1000u);
    std::vector<size_t> lengths = {0, 3, 4, 8, 20, 100, 300, bytes.size() / 2, bytes.size() * 3 / 4,
                                   bytes.size() - 100, bytes.size() - 10, bytes.size() - 1};
    // Every length inside the header and offset table, too.
    for (size_t n = 0; n < 400 && n < bytes.size(); n += 7) lengths.push_back(n);
    for (size_t length : lengths) {
        std::string file = write("cut_" + std::to_string(length) + ".exr", bytes.substr(0, length));
        std::string message = readError(file);
        expectCleanError(message, file);
        // readImage goes through the same reader.
        EXPECT_THROW(rt::readImage(file), rt::InputError) << file;
    }
}

TEST_F(ExrTest, UncompressedTruncatedInPixelDataThrows) {
    rt::ExrFile raw = sampleFile(false);
    rt::writeExrFile(path("raw.exr"), raw);
    std::string bytes = readBytes(path("raw.exr"));
    // The last chunk (row 1): y, size, then 3 x 4 + 3 x 4 + 3 x 4 bytes.
    for (size_t cut : {1, 4, 20, 36, 44}) {
        std::string file = write("raw_cut_" + std::to_string(cut) + ".exr", bytes.substr(0, bytes.size() - cut));
        expectCleanError(readError(file), file);
    }
}

TEST_F(ExrTest, CorruptedCompressedDataThrowsCleanInputError) {
    std::string whole = path("whole.exr");
    rt::writeEXR(whole, smoothImage(), false);
    std::string bytes = readBytes(whole);
    size_t firstChunk = firstChunkOffset(bytes);
    ASSERT_GT(firstChunk, 0u);
    ASSERT_EQ(readInt32(bytes, firstChunk), 0);  // chunk 0 holds rows from y = 0
    int chunkSize = readInt32(bytes, firstChunk + 4);
    ASSERT_GT(chunkSize, 16);
    ASSERT_LT(chunkSize, 16 * 64 * 3 * 2);  // compressed, not stored raw
    size_t dataStart = firstChunk + 8;
    std::vector<float> original = rt::readImage(whole).pixels;
    int rejected = 0, harmless = 0;
    for (size_t at = dataStart; at < dataStart + size_t(chunkSize); at += 3) {
        std::string damaged = bytes;
        damaged[at] = char(damaged[at] ^ 0x5a);
        std::string file = write("flip_" + std::to_string(at) + ".exr", damaged);
        try {
            // zlib's Adler-32 catches any change to the decoded bytes. A flip
            // may still decode to the same bytes (a back-reference to another,
            // identical run of this repetitive image): then the pixels are
            // right, and must be exactly the original ones.
            std::vector<float> pixels = rt::readImage(file).pixels;
            EXPECT_EQ(pixels, original) << file;
            ++harmless;
        } catch (const rt::InputError &e) {
            expectCleanError(e.what(), file);
            ++rejected;
        }
    }
    EXPECT_GT(rejected, 20);
    EXPECT_LT(harmless, rejected / 4);
    // The chunk header too: a y coordinate and a size that do not fit.
    std::string badY = bytes;
    writeInt32(badY, firstChunk, 5);
    expectCleanError(readError(write("bad_y.exr", badY)), path("bad_y.exr"));
    std::string badSize = bytes;
    writeInt32(badSize, firstChunk + 4, 0x7fffffff);
    expectCleanError(readError(write("bad_size.exr", badSize)), path("bad_size.exr"));
}

TEST_F(ExrTest, AbsurdOrShiftedDataWindowIsRejectedBeforeAllocating) {
    rt::writeEXR(path("ok.exr"), smoothImage(), true);
    std::string bytes = readBytes(path("ok.exr"));
    size_t box = dataWindowOffset(bytes);
    ASSERT_EQ(readInt32(bytes, box + 8), 63);
    ASSERT_EQ(readInt32(bytes, box + 12), 63);

    std::string huge = bytes;
    writeInt32(huge, box + 8, (1 << 20) - 1);
    writeInt32(huge, box + 12, (1 << 20) - 1);
    std::string file = write("huge.exr", huge);
    EXPECT_EQ(readError(file), file + ": 1048576x1048576 is too large (more than 268435456 pixels)");

    // A data window grown past the display window: OpenEXR would read the
    // chunks' missing bytes from stale buffers without an error.
    std::string wider = bytes;
    writeInt32(wider, box + 8, 100);
    file = write("wider.exr", wider);
    EXPECT_EQ(readError(file).rfind(file + ": data window 101x64 extends beyond the display window", 0), 0u);

    std::string negative = bytes;
    writeInt32(negative, box + 8, -5);
    file = write("negative.exr", negative);
    expectCleanError(readError(file), file);

    std::string shifted = bytes;
    writeInt32(shifted, box + 0, 10);
    writeInt32(shifted, box + 8, 73);
    file = write("shifted.exr", shifted);
    EXPECT_EQ(readError(file), file + ": data window starts at (10, 0), expected (0, 0)");
}

// Found by fuzz_image (tests/fuzz/corpus/image/regression-exr-attribute-
// claims-2gb): an attribute whose size says 2 GB made OpenEXR allocate and
// clear that much before noticing the end of the file (seconds, 2 GB).
TEST_F(ExrTest, AttributeLargerThanTheFileIsRejectedBeforeOpenExrReadsIt) {
    rt::writeEXR(path("ok.exr"), smoothImage(), false, {{"note", "hello"}});
    std::string bytes = readBytes(path("ok.exr"));
    const std::string key("note\0string\0", 12);
    size_t at = bytes.find(key);
    ASSERT_NE(at, std::string::npos);
    ASSERT_EQ(readInt32(bytes, at + key.size()), 5);
    writeInt32(bytes, at + key.size(), 0x7fffffff);
    std::string file = write("claims.exr", bytes);
    EXPECT_EQ(readError(file).rfind(file + ": corrupted header (attribute \"note\" claims 2147483647 bytes", 0), 0u)
        << readError(file);
    writeInt32(bytes, at + key.size(), -3);
    file = write("negative-size.exr", bytes);
    EXPECT_EQ(readError(file).rfind(file + ": corrupted header (attribute \"note\" claims -3 bytes", 0), 0u)
        << readError(file);
}

TEST_F(ExrTest, NotExrMissingAndUnwritableFilesThrowInputError) {
    std::string ppm = write("image.exr", "P3\n1 1\n255\n0 0 0\n");
    EXPECT_EQ(readError(ppm), ppm + ": not an OpenEXR file");
    std::string empty = write("empty.exr", "");
    EXPECT_EQ(readError(empty), empty + ": not an OpenEXR file");
    // The magic number alone, then garbage: OpenEXR's own header checks.
    std::string garbage = write("garbage.exr", std::string("\x76\x2f\x31\x01", 4) + std::string(64, '\x7f'));
    expectCleanError(readError(garbage), garbage);
    std::string missing = path("missing.exr");
    EXPECT_EQ(readError(missing).rfind(missing + ": cannot open: ", 0), 0u);

    std::string unwritable = path("no_such_folder/out.exr");
    try {
        rt::writeEXR(unwritable, smoothImage(), false);
        FAIL() << "wrote into a missing folder";
    } catch (const rt::InputError &e) {
        EXPECT_EQ(std::string(e.what()).rfind(unwritable + ": cannot write: ", 0), 0u) << e.what();
    }
    std::string directory = path("");
    try {
        rt::writeExrFile(directory, sampleFile(true));
        FAIL() << "wrote over a folder";
    } catch (const rt::InputError &e) {
        expectCleanError(e.what(), directory);
    }
}

TEST_F(ExrTest, MalformedExrFileIsACallerBug) {
    rt::ExrFile file = sampleFile(true);
    file.channels[0].floats.pop_back();
    EXPECT_THROW(rt::writeExrFile(path("short.exr"), file), std::invalid_argument);
    file = sampleFile(true);
    file.channels[1].name = "R";
    EXPECT_THROW(rt::writeExrFile(path("twice.exr"), file), std::invalid_argument);
    file = sampleFile(true);
    file.strings["compression"] = "none";
    EXPECT_THROW(rt::writeExrFile(path("reserved.exr"), file), std::invalid_argument);
    EXPECT_FALSE(rt::isExrFile(path("short.exr")));
}

}  // namespace
