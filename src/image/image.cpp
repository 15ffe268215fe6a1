#include "raytracer/image/image.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <initializer_list>
#include <memory>
#include <stdexcept>
#include <utility>

#include <stb/stb_image.h>
#include <stb/stb_image_write.h>

#include "raytracer/core/error.h"
#include "raytracer/core/memory.h"
#include "raytracer/core/input_file.h"
#include "raytracer/image/exr.h"

namespace rt {

namespace {

// Caps what a header may ask for before anything is allocated: 2^28 pixels is
// a 16k x 16k image, far beyond any render or texture here, and keeps
// width * height * 3 floats well inside size_t and the memory of a laptop.
constexpr uint64_t kMaxPixels = uint64_t(1) << 28;

[[noreturn]] void fail(const std::string &path, const std::string &reason) {
    throw InputError(path + ": " + reason);
}

// The float RGB image, and `decodeBytesPerPixel` for a decoder's own buffer.
void checkImageMemory(const std::string &path, int width, int height, uint64_t decodeBytesPerPixel) {
    checkMemory(path + ": a " + std::to_string(width) + "x" + std::to_string(height) + " image",
                uint64_t(width) * uint64_t(height) * (3 * sizeof(float) + decodeBytesPerPixel));
}

std::string readWholeFile(const std::string &path) {
    std::FILE *file = std::fopen(path.c_str(), "rb");
    if (!file) fail(path, std::string("cannot open: ") + std::strerror(errno));
    std::string data;
    char buffer[1 << 16];
    size_t got;
    while ((got = std::fread(buffer, 1, sizeof buffer, file)) > 0) data.append(buffer, got);
    bool failed = std::ferror(file) != 0;
    int savedErrno = errno;
    std::fclose(file);
    if (failed) fail(path, std::string("cannot read: ") + std::strerror(savedErrno));
    return data;
}

// Writes the parts one after the other as the whole file.
void writeWholeFile(const std::string &path, std::initializer_list<std::pair<const void *, size_t>> parts) {
    std::FILE *file = std::fopen(path.c_str(), "wb");
    if (!file) fail(path, std::string("cannot write: ") + std::strerror(errno));
    bool ok = true;
    for (const auto &[data, size] : parts) ok = ok && std::fwrite(data, 1, size, file) == size;
    int savedErrno = errno;
    // fclose flushes, so a full disk may only show up here.
    if (std::fclose(file) != 0 && ok) {
        ok = false;
        savedErrno = errno;
    }
    if (!ok) fail(path, std::string("cannot write: ") + std::strerror(savedErrno));
}

void writeWholeFile(const std::string &path, const std::string &data) {
    writeWholeFile(path, {{data.data(), data.size()}});
}

// A wrong-sized image handed to a writer is a bug in the caller, not bad input.
void checkShape(int width, int height, size_t values, size_t perPixel, const char *what) {
    if (width <= 0 || height <= 0 || values != size_t(width) * size_t(height) * perPixel)
        throw std::invalid_argument(std::string(what) + ": image buffer does not match its size");
}

bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f'; }
bool isDigit(char c) { return c >= '0' && c <= '9'; }

// Walks the text part of a Netpbm / PFM file: whitespace-separated tokens,
// '#' comments to the end of the line, and the line number for messages.
class TextScanner {
public:
    TextScanner(const std::string &data, const std::string &path) : data_(data), path_(path) {}

    [[noreturn]] void fail(const std::string &reason) const {
        throw InputError(path_ + ":" + std::to_string(line_) + ": " + reason);
    }

    void skipSpaceAndComments() {
        while (pos_ < data_.size()) {
            char c = data_[pos_];
            if (c == '#') {
                while (pos_ < data_.size() && data_[pos_] != '\n') ++pos_;
            } else if (isSpace(c)) {
                if (c == '\n') ++line_;
                ++pos_;
            } else {
                return;
            }
        }
    }

    // The next token, for error messages and non-integer fields (PFM scale).
    std::string token() {
        skipSpaceAndComments();
        size_t start = pos_;
        while (pos_ < data_.size() && !isSpace(data_[pos_]) && data_[pos_] != '#') ++pos_;
        return data_.substr(start, pos_ - start);
    }

    // A decimal integer in [minValue, maxValue]; anything else is an error
    // that names `what` and the line it is on.
    uint32_t unsignedInt(const char *what, uint32_t minValue, uint32_t maxValue) {
        skipSpaceAndComments();
        if (pos_ >= data_.size()) fail(std::string("unexpected end of file, expected ") + what);
        size_t start = pos_;
        uint64_t value = 0;
        while (pos_ < data_.size() && isDigit(data_[pos_])) {
            // Saturate rather than overflow; the range check below rejects it.
            value = std::min<uint64_t>(value * 10 + uint64_t(data_[pos_] - '0'), uint64_t(1) << 40);
            ++pos_;
        }
        bool endsCleanly = pos_ >= data_.size() || isSpace(data_[pos_]) || data_[pos_] == '#';
        if (pos_ == start || !endsCleanly) {
            pos_ = start;
            std::string bad = token().substr(0, 20);
            fail(std::string("expected ") + what + ", got '" + bad + "'");
        }
        if (value < minValue || value > maxValue) {
            std::string name = what;
            if (name.rfind("a ", 0) == 0) name.erase(0, 2);  // "a width" -> "width 0 is out of range"
            fail(name + " " + data_.substr(start, std::min<size_t>(pos_ - start, 20)) +
                 " is out of range [" + std::to_string(minValue) + ", " + std::to_string(maxValue) + "]");
        }
        return uint32_t(value);
    }

    // Netpbm and PFM end the header with exactly one whitespace character;
    // the binary raster starts right after it.
    size_t binaryStart() {
        if (pos_ >= data_.size()) fail("unexpected end of file after the header");
        if (data_[pos_] == '#') skipSpaceAndComments();  // "255# note\n" is legal Netpbm
        else if (!isSpace(data_[pos_])) fail("expected whitespace after the header");
        else ++pos_;
        return pos_;
    }

    size_t position() const { return pos_; }
    void setPosition(size_t pos) { pos_ = pos; }
    int line() const { return line_; }

private:
    const std::string &data_;
    const std::string &path_;
    size_t pos_ = 0;
    int line_ = 1;
};

void readDimensions(TextScanner &scanner, const std::string &path, int *width, int *height) {
    *width = int(scanner.unsignedInt("a width", 1, 1u << 30));
    *height = int(scanner.unsignedInt("a height", 1, 1u << 30));
    if (uint64_t(*width) * uint64_t(*height) > kMaxPixels)
        fail(path, std::to_string(*width) + "x" + std::to_string(*height) + " is too large (more than " +
                       std::to_string(kMaxPixels) + " pixels)");
    checkImageMemory(path, *width, *height, 0);
}

// Netpbm PPM, http://netpbm.sourceforge.net/doc/ppm.html: P3 is decimal
// text, P6 binary with 1 byte per sample (2, big-endian, when maxval > 255).
RgbImage readPPM(const std::string &path, const std::string &data) {
    TextScanner scanner(data, path);
    bool ascii = data[1] == '3';
    scanner.setPosition(2);
    int width, height;
    readDimensions(scanner, path, &width, &height);
    uint32_t maxValue = scanner.unsignedInt("a maxval", 1, 65535);
    size_t count = size_t(width) * size_t(height) * 3;
    // Divide rather than multiply by 1/maxval so that 8-bit PPM and PNG files
    // of the same pixels give bit-identical floats.
    float maxFloat = float(maxValue);

    RgbImage image;
    image.width = width;
    image.height = height;
    if (ascii) {
        // Each value takes at least two bytes, so reserving by the bytes left
        // keeps a lying header from allocating more than the file justifies.
        image.pixels.reserve(std::min(count, (data.size() - scanner.position()) / 2 + 1));
        for (size_t i = 0; i < count; ++i) {
            scanner.skipSpaceAndComments();
            if (scanner.position() >= data.size())
                scanner.fail("unexpected end of file: pixel data has " + std::to_string(i) + " of " +
                             std::to_string(count) + " values");
            uint32_t value = scanner.unsignedInt("a pixel value", 0, UINT32_MAX);
            if (value > maxValue)
                scanner.fail("pixel value " + std::to_string(value) + " exceeds maxval " +
                             std::to_string(maxValue));
            image.pixels.push_back(float(value) / maxFloat);
        }
        return image;
    }

    size_t start = scanner.binaryStart();
    size_t bytesPerSample = maxValue > 255 ? 2 : 1;
    size_t needed = count * bytesPerSample;
    if (data.size() - start < needed)
        fail(path, "truncated pixel data: " + std::to_string(data.size() - start) + " of " +
                       std::to_string(needed) + " bytes");
    image.pixels.resize(count);
    const auto *bytes = reinterpret_cast<const unsigned char *>(data.data() + start);
    for (size_t i = 0; i < count; ++i) {
        uint32_t value = bytesPerSample == 1 ? bytes[i] : (uint32_t(bytes[2 * i]) << 8) | bytes[2 * i + 1];
        if (value > maxValue)
            fail(path, "pixel value " + std::to_string(value) + " exceeds maxval " + std::to_string(maxValue));
        image.pixels[i] = float(value) / maxFloat;
    }
    return image;
}

// PFM, http://www.pauldebevec.com/Research/HDR/PFM/: "PF" (RGB) or "Pf"
// (grey), width height, scale whose sign gives the byte order (negative =
// little-endian), then 32-bit floats with the BOTTOM row first.
RgbImage readPFM(const std::string &path, const std::string &data) {
    TextScanner scanner(data, path);
    bool colour = data[1] == 'F';
    scanner.setPosition(2);
    int width, height;
    readDimensions(scanner, path, &width, &height);
    std::string scaleToken = scanner.token();
    char *end = nullptr;
    double scale = std::strtod(scaleToken.c_str(), &end);
    if (scaleToken.empty() || *end != '\0' || !std::isfinite(scale) || scale == 0)
        scanner.fail("expected a non-zero scale, got '" + scaleToken.substr(0, 20) + "'");
    bool littleEndian = scale < 0;
    size_t start = scanner.binaryStart();

    size_t channels = colour ? 3 : 1;
    size_t needed = size_t(width) * size_t(height) * channels * 4;
    if (data.size() - start < needed)
        fail(path, "truncated pixel data: " + std::to_string(data.size() - start) + " of " +
                       std::to_string(needed) + " bytes");

    // |scale| multiplies the stored values, as in pbrt-v3's ReadImagePFM.
    float magnitude = float(std::fabs(scale));
    RgbImage image(width, height);
    const auto *bytes = reinterpret_cast<const unsigned char *>(data.data() + start);
    for (int fileRow = 0; fileRow < height; ++fileRow) {
        int y = height - 1 - fileRow;
        for (int x = 0; x < width; ++x) {
            for (size_t c = 0; c < channels; ++c) {
                const unsigned char *b = bytes + ((size_t(fileRow) * size_t(width) + size_t(x)) * channels + c) * 4;
                uint32_t bits = littleEndian
                    ? uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24
                    : uint32_t(b[3]) | uint32_t(b[2]) << 8 | uint32_t(b[1]) << 16 | uint32_t(b[0]) << 24;
                float value;
                std::memcpy(&value, &bits, sizeof value);
                if (magnitude != 1.0f) value *= magnitude;
                if (colour) {
                    image.at(x, y, int(c)) = value;
                } else {
                    for (int k = 0; k < 3; ++k) image.at(x, y, k) = value;
                }
            }
        }
    }
    return image;
}

// stb may report failure without a reason.
std::string stbReason() {
    const char *reason = stbi_failure_reason();
    return reason ? reason : "unknown error";
}

// Takes ownership of stb's RGB buffer of decodedWidth x decodedHeight.
template <typename Sample>
void copyStbPixels(const std::string &path, Sample *pixels, int width, int height, int decodedWidth,
                   int decodedHeight, float maxValue, RgbImage *image) {
    if (!pixels) fail(path, "cannot decode: " + stbReason());
    std::unique_ptr<Sample, void (*)(void *)> owner(pixels, stbi_image_free);
    if (decodedWidth != width || decodedHeight != height) fail(path, "decoded size differs from the header");
    *image = RgbImage(width, height);
    for (size_t i = 0; i < image->pixels.size(); ++i) image->pixels[i] = float(pixels[i]) / maxValue;
}

// PNG, JPEG and whatever else stb_image knows; 16-bit PNGs keep their depth.
RgbImage readWithStb(const std::string &path, const std::string &data) {
    if (data.size() > size_t(INT_MAX)) fail(path, "file too large");
    const auto *buffer = reinterpret_cast<const stbi_uc *>(data.data());
    int length = int(data.size());
    // PNG and JPEG only (SCENE_FORMAT.md), told by their signatures: stb's
    // other readers recognise files loosely (fuzzing found 36 bytes of text
    // that its TGA reader took for an image of 10^8 pixels).
    static const unsigned char kPng[] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    const bool png = data.size() >= sizeof(kPng) && std::memcmp(buffer, kPng, sizeof(kPng)) == 0;
    const bool jpeg = data.size() >= 3 && buffer[0] == 0xFF && buffer[1] == 0xD8 && buffer[2] == 0xFF;
    if (!png && !jpeg) fail(path, "not a PPM, PFM, PNG, JPEG or EXR image");
    int width = 0, height = 0, channels = 0;
    if (!stbi_info_from_memory(buffer, length, &width, &height, &channels))
        fail(path, std::string(png ? "damaged PNG" : "damaged JPEG") + " (" + stbReason() + ")");
    if (width <= 0 || height <= 0 || uint64_t(width) * uint64_t(height) > kMaxPixels)
        fail(path, std::to_string(width) + "x" + std::to_string(height) + " is too large");
    checkImageMemory(path, width, height, stbi_is_16_bit_from_memory(buffer, length) ? 6 : 3);

    // Decoded before the float image is allocated: a header that promises
    // 10^8 pixels over a few bytes of data fails in stb at once, without
    // first filling a gigabyte with zeros (the fuzzer's 5 s timeout).
    const int headerWidth = width, headerHeight = height;
    RgbImage image;
    if (stbi_is_16_bit_from_memory(buffer, length)) {
        stbi_us *pixels = stbi_load_16_from_memory(buffer, length, &width, &height, &channels, 3);
        copyStbPixels(path, pixels, headerWidth, headerHeight, width, height, 65535.0f, &image);
    } else {
        stbi_uc *pixels = stbi_load_from_memory(buffer, length, &width, &height, &channels, 3);
        copyStbPixels(path, pixels, headerWidth, headerHeight, width, height, 255.0f, &image);
    }
    return image;
}

// EXR through OpenEXR (exr.cpp): channels R, G, B of any float type, or Y
// alone as grey.
RgbImage readExrRgb(const std::string &path) {
    ExrFile file = readExrFile(path);
    const ExrFile::Channel *rgb[3] = {file.find("R"), file.find("G"), file.find("B")};
    if (!rgb[0] || !rgb[1] || !rgb[2]) {
        const ExrFile::Channel *grey = file.find("Y");
        if (!grey) {
            std::string names;
            for (const ExrFile::Channel &channel : file.channels) names += (names.empty() ? "" : ", ") + channel.name;
            fail(path, "no R, G, B (or Y) channels; the file has " + (names.empty() ? "none" : names));
        }
        rgb[0] = rgb[1] = rgb[2] = grey;
    }
    for (const ExrFile::Channel *channel : rgb)
        if (channel->type == ExrFile::PixelType::Uint)
            fail(path, "channel " + channel->name + " holds integers, not colours");
    RgbImage image;
    image.width = file.width;
    image.height = file.height;
    size_t count = size_t(file.width) * size_t(file.height);
    image.pixels.resize(count * 3);
    for (size_t p = 0; p < count; ++p)
        for (size_t c = 0; c < 3; ++c) image.pixels[p * 3 + c] = rgb[c]->floats[p];
    return image;
}

void appendToString(void *context, void *data, int size) {
    static_cast<std::string *>(context)->append(static_cast<const char *>(data), size_t(size));
}

}  // namespace

bool imageFormatFromPath(const std::string &path, ImageFormat *format) {
    size_t dot = path.find_last_of('.');
    size_t slash = path.find_last_of("/\\");
    if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return false;
    std::string extension = path.substr(dot + 1);
    for (char &c : extension) c = char(std::tolower(static_cast<unsigned char>(c)));
    if (extension == "ppm") *format = ImageFormat::PPM;
    else if (extension == "png") *format = ImageFormat::PNG;
    else if (extension == "pfm") *format = ImageFormat::PFM;
    else if (extension == "exr") *format = ImageFormat::EXR;
    else return false;
    return true;
}

void writePPM(const std::string &path, const Rgb8Image &image, bool ascii) {
    checkShape(image.width, image.height, image.pixels.size(), 3, "writePPM");
    std::string out = std::string(ascii ? "P3\n" : "P6\n") + std::to_string(image.width) + " " +
                      std::to_string(image.height) + "\n255\n";
    if (!ascii) {
        // The pixels go straight from the image: no copy of a few MB.
        writeWholeFile(path, {{out.data(), out.size()}, {image.pixels.data(), image.pixels.size()}});
        return;
    }
    // Netpbm asks for text lines of at most 70 characters; one pixel
    // ("255 255 255") per line keeps that and reads easily.
    for (size_t i = 0; i < image.pixels.size(); i += 3) {
        out += std::to_string(image.pixels[i]) + ' ' + std::to_string(image.pixels[i + 1]) + ' ' +
               std::to_string(image.pixels[i + 2]) + '\n';
    }
    writeWholeFile(path, out);
}

void writePNG(const std::string &path, const Rgb8Image &image) {
    checkShape(image.width, image.height, image.pixels.size(), 3, "writePNG");
    // Encode to memory so that file errors are reported like the other writers'.
    std::string out;
    if (!stbi_write_png_to_func(appendToString, &out, image.width, image.height, 3, image.pixels.data(),
                                image.width * 3))
        fail(path, "cannot encode PNG");
    writeWholeFile(path, out);
}

void writePFM(const std::string &path, const RgbImage &image) {
    checkShape(image.width, image.height, image.pixels.size(), 3, "writePFM");
    std::string out = "PF\n" + std::to_string(image.width) + " " + std::to_string(image.height) + "\n-1\n";
    size_t header = out.size();
    out.resize(header + image.pixels.size() * 4);
    unsigned char *bytes = reinterpret_cast<unsigned char *>(&out[header]);
    for (int fileRow = 0; fileRow < image.height; ++fileRow) {
        int y = image.height - 1 - fileRow;
        for (int x = 0; x < image.width; ++x) {
            for (int c = 0; c < 3; ++c) {
                uint32_t bits;
                float value = image.at(x, y, c);
                std::memcpy(&bits, &value, sizeof bits);
                for (int k = 0; k < 4; ++k) *bytes++ = (unsigned char)(bits >> (8 * k));
            }
        }
    }
    writeWholeFile(path, out);
}

RgbImage readImage(const std::string &path) {
    checkInputFile(path);
    // Checked before reading the file into memory: OpenEXR reads it itself.
    if (isExrFile(path)) return readExrRgb(path);
    std::string data = readWholeFile(path);
    if (data.size() >= 2 && data[0] == 'P') {
        char kind = data[1];
        bool knownKind = kind == '3' || kind == '6' || kind == 'F' || kind == 'f';
        bool netpbmLike = (kind >= '1' && kind <= '7') || kind == 'F' || kind == 'f';
        if (netpbmLike && !knownKind)
            fail(path, std::string("unsupported Netpbm type P") + kind + " (only P3, P6, PF and Pf are read)");
        if (knownKind) {
            if (data.size() < 3 || !isSpace(data[2])) fail(path, "bad header: expected whitespace after the magic number");
            return (kind == '3' || kind == '6') ? readPPM(path, data) : readPFM(path, data);
        }
    }
    if (data.empty()) fail(path, "empty file");
    return readWithStb(path, data);
}

}  // namespace rt
