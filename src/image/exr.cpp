#include "raytracer/image/exr.h"

#include <algorithm>
#include <map>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfCompression.h>
#include <OpenEXR/ImfDoubleAttribute.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfIntAttribute.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStdIO.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfThreading.h>
#include <OpenEXR/ImfVersion.h>

#include "raytracer/core/error.h"
#include "raytracer/core/memory.h"

namespace rt {

namespace {

// The same cap as readImage's other formats (image.cpp): 2^28 pixels, checked
// before any pixel buffer is allocated.
constexpr int64_t kMaxPixels = int64_t(1) << 28;

// Attributes OpenEXR itself reads to lay out the file (the required ones and
// the multi-part / deep ones); a user attribute of that name would clash.
const std::set<std::string> &reservedAttributeNames() {
    static const std::set<std::string> names = {
        "channels", "compression", "dataWindow", "displayWindow", "lineOrder", "pixelAspectRatio",
        "screenWindowCenter", "screenWindowWidth", "tiles", "type", "name", "version", "chunkCount",
        "maxSamplesPerPixel"};
    return names;
}

[[noreturn]] void fail(const std::string &path, const std::string &reason) {
    throw InputError(path + ": " + reason);
}

// OpenEXR starts with a thread count of 0, which (de)compresses every chunk
// on the calling thread; a 4k film then takes seconds to write.
void useAllCores() {
    static const bool once = [] {
        Imf::setGlobalThreadCount(int(std::thread::hardware_concurrency()));
        return true;
    }();
    (void)once;
}

// One line for the user from an OpenEXR exception. Its messages can span
// lines (a nested cause is appended after "\n") and name the file again as
// `image file "PATH"`, which the "PATH: " prefix already says.
std::string openExrReason(const std::exception &error, const std::string &path) {
    std::string message = error.what();
    std::string quoted = " \"" + path + "\"";
    for (size_t at; !path.empty() && (at = message.find(quoted)) != std::string::npos;)
        message.erase(at, quoted.size());
    message = message.substr(0, message.find_first_of("\r\n"));
    size_t first = message.find_first_not_of(" \t");
    size_t last = message.find_last_not_of(" \t");
    if (first == std::string::npos) return "OpenEXR error";
    return message.substr(first, last - first + 1);
}

bool hasExrMagic(const unsigned char bytes[4]) {
    return bytes[0] == 0x76 && bytes[1] == 0x2f && bytes[2] == 0x31 && bytes[3] == 0x01;
}

Imf::PixelType fileType(ExrFile::PixelType type) {
    switch (type) {
    case ExrFile::PixelType::Half: return Imf::HALF;
    case ExrFile::PixelType::Float: return Imf::FLOAT;
    case ExrFile::PixelType::Uint: return Imf::UINT;
    }
    throw std::invalid_argument("writeExrFile: unknown pixel type");
}

// A malformed ExrFile is a bug in the caller, not bad input.
void checkWritable(const ExrFile &file) {
    if (file.width <= 0 || file.height <= 0) throw std::invalid_argument("writeExrFile: image size must be positive");
    size_t count = size_t(file.width) * size_t(file.height);
    std::set<std::string> names;
    for (const ExrFile::Channel &channel : file.channels) {
        if (channel.name.empty()) throw std::invalid_argument("writeExrFile: channel with an empty name");
        if (!names.insert(channel.name).second)
            throw std::invalid_argument("writeExrFile: channel '" + channel.name + "' given twice");
        size_t values = channel.type == ExrFile::PixelType::Uint ? channel.uints.size() : channel.floats.size();
        if (values != count)
            throw std::invalid_argument("writeExrFile: channel '" + channel.name + "' does not match the image size");
    }
    auto checkName = [](const std::string &name) {
        if (name.empty()) throw std::invalid_argument("writeExrFile: attribute with an empty name");
        if (reservedAttributeNames().count(name))
            throw std::invalid_argument("writeExrFile: attribute '" + name + "' is one OpenEXR reserves");
    };
    for (const auto &entry : file.strings) checkName(entry.first);
    for (const auto &entry : file.ints) checkName(entry.first);
    for (const auto &entry : file.doubles) checkName(entry.first);
}

// Slices over our buffers. InputFile converts the file's pixel type to the
// slice's, so half channels are read straight into floats; OutputFile does
// not convert, so writing goes through a half copy (writeToStream).
Imf::Slice floatSlice(const float *values, int width) {
    // Slice takes a char * for reading and writing alike; writing only reads it.
    char *base = const_cast<char *>(reinterpret_cast<const char *>(values));
    return Imf::Slice(Imf::FLOAT, base, sizeof(float), sizeof(float) * size_t(width));
}

Imf::Slice uintSlice(const uint32_t *values, int width) {
    char *base = const_cast<char *>(reinterpret_cast<const char *>(values));
    return Imf::Slice(Imf::UINT, base, sizeof(uint32_t), sizeof(uint32_t) * size_t(width));
}

Imf::Slice halfSlice(const Imath::half *values, int width) {
    char *base = const_cast<char *>(reinterpret_cast<const char *>(values));
    return Imf::Slice(Imf::HALF, base, sizeof(Imath::half), sizeof(Imath::half) * size_t(width));
}

void writeToStream(std::ofstream &stream, const std::string &path, const ExrFile &file) {
    Imf::Header header(file.width, file.height);
    header.compression() = file.compress ? Imf::ZIP_COMPRESSION : Imf::NO_COMPRESSION;
    Imf::FrameBuffer frameBuffer;
    // One half copy per half channel, alive until writePixels is done.
    std::vector<std::vector<Imath::half>> halves;
    halves.reserve(file.channels.size());
    for (const ExrFile::Channel &channel : file.channels) {
        header.channels().insert(channel.name, Imf::Channel(fileType(channel.type)));
        if (channel.type == ExrFile::PixelType::Uint) {
            frameBuffer.insert(channel.name, uintSlice(channel.uints.data(), file.width));
        } else if (channel.type == ExrFile::PixelType::Float) {
            frameBuffer.insert(channel.name, floatSlice(channel.floats.data(), file.width));
        } else {
            // Imath::half(float) rounds to nearest, ties to even; beyond 65504 gives infinity.
            halves.emplace_back(channel.floats.begin(), channel.floats.end());
            frameBuffer.insert(channel.name, halfSlice(halves.back().data(), file.width));
        }
    }
    for (const auto &[name, value] : file.strings) header.insert(name, Imf::StringAttribute(value));
    for (const auto &[name, value] : file.ints) header.insert(name, Imf::IntAttribute(value));
    for (const auto &[name, value] : file.doubles) header.insert(name, Imf::DoubleAttribute(value));

    Imf::StdOFStream exrStream(stream, path.c_str());
    Imf::OutputFile output(exrStream, header);
    output.setFrameBuffer(frameBuffer);
    output.writePixels(file.height);
    // ~OutputFile writes the line offset table and swallows any error doing
    // so; the caller checks the stream afterwards.
}

// The header checks of readExrFile (origin, size, channel types), before any
// pixel memory is allocated, and the ExrFile it describes without pixels.
ExrFile describe(const std::string &path, const Imf::Header &header) {
    const Imath::Box2i &window = header.dataWindow();
    if (window.min.x != 0 || window.min.y != 0)
        fail(path, "data window starts at (" + std::to_string(window.min.x) + ", " + std::to_string(window.min.y) +
                       "), expected (0, 0)");
    int64_t width = int64_t(window.max.x) + 1, height = int64_t(window.max.y) + 1;
    if (width <= 0 || height <= 0) fail(path, "empty data window");
    if (width * height > kMaxPixels)
        fail(path, std::to_string(width) + "x" + std::to_string(height) + " is too large (more than " +
                       std::to_string(kMaxPixels) + " pixels)");
    // OpenEXR 3.1 never compares a chunk's decompressed size with the one the
    // header implies: a damaged data window that claims more pixels than the
    // chunks hold reads stale buffer bytes without an error. Our files have
    // equal windows and other tools' crops lie inside the display window, so
    // data beyond it (right/bottom overscan, rare) is taken for damage.
    const Imath::Box2i &display = header.displayWindow();
    if (window.max.x > display.max.x || window.max.y > display.max.y)
        fail(path, "data window " + std::to_string(width) + "x" + std::to_string(height) +
                       " extends beyond the display window (to " + std::to_string(display.max.x) + ", " +
                       std::to_string(display.max.y) + "): damaged header?");

    ExrFile file;
    file.width = int(width);
    file.height = int(height);
    file.compress = header.compression() != Imf::NO_COMPRESSION;
    for (auto it = header.channels().begin(); it != header.channels().end(); ++it) {
        const Imf::Channel &channel = it.channel();
        if (channel.xSampling != 1 || channel.ySampling != 1)
            fail(path, std::string("channel ") + it.name() + " is subsampled, which is not supported");
        ExrFile::Channel out;
        out.name = it.name();
        if (channel.type == Imf::HALF) out.type = ExrFile::PixelType::Half;
        else if (channel.type == Imf::FLOAT) out.type = ExrFile::PixelType::Float;
        else if (channel.type == Imf::UINT) out.type = ExrFile::PixelType::Uint;
        else fail(path, std::string("channel ") + it.name() + " has an unknown pixel type");
        file.channels.push_back(std::move(out));
    }
    // Every channel is read into 32-bit values.
    checkMemory(path + ": a " + std::to_string(width) + "x" + std::to_string(height) + " image of " +
                    std::to_string(file.channels.size()) + " channels",
                uint64_t(width) * uint64_t(height) * 4 * file.channels.size());
    for (auto it = header.begin(); it != header.end(); ++it) {
        if (reservedAttributeNames().count(it.name())) continue;
        const Imf::Attribute &attribute = it.attribute();
        // Other types (floats, vectors, chromaticities, ...) are not ours.
        if (auto *text = dynamic_cast<const Imf::StringAttribute *>(&attribute))
            file.strings[it.name()] = text->value();
        else if (auto *number = dynamic_cast<const Imf::IntAttribute *>(&attribute))
            file.ints[it.name()] = number->value();
        else if (auto *real = dynamic_cast<const Imf::DoubleAttribute *>(&attribute))
            file.doubles[it.name()] = real->value();
    }
    return file;
}

// Reads the header alone, so that describe() rejects an absurd or shifted
// data window before InputFile's constructor acts on it (it reads the chunk
// table the header implies, whose failure would only say "early end of file").
ExrFile readHeader(Imf::IStream &exrStream, const std::string &path) {
    // The magic number was checked by the caller; the version field follows.
    char versionBytes[4];
    exrStream.read(versionBytes, sizeof versionBytes);
    int version = int(uint32_t(uint8_t(versionBytes[0])) | uint32_t(uint8_t(versionBytes[1])) << 8 |
                      uint32_t(uint8_t(versionBytes[2])) << 16 | uint32_t(uint8_t(versionBytes[3])) << 24);
    if (Imf::getVersion(version) != Imf::EXR_VERSION || !Imf::supportsFlags(Imf::getFlags(version)))
        fail(path, "unsupported OpenEXR version field " + std::to_string(version));
    Imf::Header header;
    header.readFrom(exrStream, version);
    return describe(path, header);
}

// Walks the first header's attributes (name, type, size, value) the way
// OpenEXR 3.1's Header::readFrom reads them, before it does: an attribute
// claiming more bytes than the file holds would make OpenEXR allocate and
// clear that much (a flipped size byte: ~2 GB and seconds) before noticing
// the end of the file. OpenEXR reads a known type's value by its own
// layout, whatever the declared size says (a channel list up to its empty
// name, a preview by its width and height, fixed types by their size), so
// the walk does too, or it would lose step with OpenEXR on a damaged file.
void checkAttributeSizes(std::ifstream &stream, const std::string &path) {
    stream.seekg(0, std::ios::end);
    const int64_t fileSize = int64_t(stream.tellg());
    int64_t at = 8;  // past the magic number and the version field
    stream.seekg(at);
    auto readName = [&]() {
        // Xdr::read(is, 255, name): up to 256 bytes, ended by a zero.
        std::string name;
        for (char c; stream.get(c);) {
            ++at;
            if (c == 0) return name;
            name += c;
            if (name.size() > 255) fail(path, "corrupted header (a name is not terminated)");
        }
        fail(path, "truncated header");
    };
    auto readInt = [&]() {
        unsigned char bytes[4];
        if (!stream.read(reinterpret_cast<char *>(bytes), 4)) fail(path, "truncated header");
        at += 4;
        return int64_t(int32_t(uint32_t(bytes[0]) | uint32_t(bytes[1]) << 8 | uint32_t(bytes[2]) << 16 |
                               uint32_t(bytes[3]) << 24));
    };
    auto skip = [&](int64_t bytes, const std::string &name) {
        if (bytes < 0 || bytes > fileSize - at)
            fail(path, "corrupted header (attribute \"" + name + "\" claims " + std::to_string(bytes) +
                           " bytes; the file has " + std::to_string(std::max<int64_t>(fileSize - at, 0)) + " left)");
        at += bytes;
        stream.seekg(at);
    };
    static const std::map<std::string, int> kFixedSizes = {
        {"box2i", 16},     {"box2f", 16}, {"chromaticities", 32}, {"compression", 1}, {"double", 8},
        {"envmap", 1},     {"float", 4},  {"int", 4},             {"keycode", 28},    {"lineOrder", 1},
        {"m33f", 36},      {"m33d", 72},  {"m44f", 64},           {"m44d", 128},      {"rational", 8},
        {"tiledesc", 9},   {"timecode", 8}, {"v2i", 8},           {"v2f", 8},         {"v2d", 16},
        {"v3i", 12},       {"v3f", 12},   {"v3d", 24},            {"deepImageState", 1}};
    for (int count = 0;; ++count) {
        const std::string name = readName();
        if (name.empty()) return;  // the end of the header
        if (count > 4096) fail(path, "corrupted header (more than 4096 attributes)");
        const std::string type = readName();
        const int64_t size = readInt();
        if (size < 0) skip(size, name);
        auto fixed = kFixedSizes.find(type);
        if (fixed != kFixedSizes.end()) {
            skip(fixed->second, name);
        } else if (type == "chlist") {
            // Channel entries until an empty name: name, then 16 bytes.
            for (int channels = 0; !readName().empty(); ++channels) {
                if (channels > 4096) fail(path, "corrupted header (more than 4096 channels)");
                skip(16, name);
            }
        } else if (type == "preview") {
            const int64_t width = readInt(), height = readInt();
            if (width < 0 || height < 0 || width * height > fileSize) skip(fileSize + 1, name);
            skip(width * height * 4, name);
        } else {
            skip(size, name);  // string, stringvector, floatvector, unknown types: as declared
        }
    }
}

ExrFile readFromStream(std::ifstream &stream, const std::string &path) {
    checkAttributeSizes(stream, path);
    stream.clear();
    Imf::StdIFStream exrStream(stream, path.c_str());
    exrStream.seekg(4);
    ExrFile file = readHeader(exrStream, path);
    exrStream.seekg(0);
    Imf::InputFile input(exrStream);
    // A zero in the line offset table means the writer never finished the
    // file; OpenEXR would rebuild the table and read what it finds.
    if (!input.isComplete()) fail(path, "incomplete file (truncated, or its writer was interrupted)");
    size_t count = size_t(file.width) * size_t(file.height);
    Imf::FrameBuffer frameBuffer;
    for (ExrFile::Channel &channel : file.channels) {
        if (channel.type == ExrFile::PixelType::Uint) {
            channel.uints.resize(count);
            frameBuffer.insert(channel.name, uintSlice(channel.uints.data(), file.width));
        } else {
            channel.floats.resize(count);
            frameBuffer.insert(channel.name, floatSlice(channel.floats.data(), file.width));
        }
    }
    input.setFrameBuffer(frameBuffer);
    // All rows in one call: a missing or damaged chunk throws here, never
    // leaves rows at zero.
    input.readPixels(0, file.height - 1);
    return file;
}

}  // namespace

const ExrFile::Channel *ExrFile::find(const std::string &name) const {
    for (const Channel &channel : channels)
        if (channel.name == name) return &channel;
    return nullptr;
}

void writeExrFile(const std::string &path, const ExrFile &file) {
    checkWritable(file);
    useAllCores();
    std::ofstream stream(path, std::ios::binary | std::ios::trunc);
    if (!stream) fail(path, std::string("cannot write: ") + std::strerror(errno));
    std::string reason;
    try {
        writeToStream(stream, path, file);
        stream.close();
        if (!stream) reason = std::string("cannot write: ") + std::strerror(errno);
    } catch (const std::exception &error) {
        reason = openExrReason(error, path);
    }
    if (reason.empty()) return;
    // A half-written EXR reads back as "incomplete" at best: leave none.
    stream.close();
    std::remove(path.c_str());
    fail(path, reason);
}

ExrFile readExrFile(const std::string &path) {
    useAllCores();
    std::ifstream stream(path, std::ios::binary);
    if (!stream) fail(path, std::string("cannot open: ") + std::strerror(errno));
    // Checked here for a plain message: OpenEXR's would be "is not an image file".
    unsigned char magic[4] = {};
    stream.read(reinterpret_cast<char *>(magic), sizeof magic);
    if (stream.gcount() != sizeof magic || !hasExrMagic(magic)) fail(path, "not an OpenEXR file");
    try {
        return readFromStream(stream, path);
    } catch (const InputError &) {
        throw;
    } catch (const std::exception &error) {
        // Iex exceptions, and std::bad_alloc from sizes a damaged file claims.
        fail(path, openExrReason(error, path));
    }
}

void writeEXR(const std::string &path, const RgbImage &image, bool asFloat,
              const std::map<std::string, std::string> &attributes) {
    size_t count = size_t(std::max(image.width, 0)) * size_t(std::max(image.height, 0));
    if (image.width <= 0 || image.height <= 0 || image.pixels.size() != count * 3)
        throw std::invalid_argument("writeEXR: image buffer does not match its size");
    ExrFile file;
    file.width = image.width;
    file.height = image.height;
    file.strings = attributes;
    const char *names[3] = {"R", "G", "B"};
    for (int c = 0; c < 3; ++c) {
        ExrFile::Channel channel;
        channel.name = names[c];
        channel.type = asFloat ? ExrFile::PixelType::Float : ExrFile::PixelType::Half;
        channel.floats.resize(count);
        for (size_t p = 0; p < count; ++p) channel.floats[p] = image.pixels[p * 3 + size_t(c)];
        file.channels.push_back(std::move(channel));
    }
    writeExrFile(path, file);
}

bool isExrFile(const std::string &path) {
    std::FILE *file = std::fopen(path.c_str(), "rb");
    if (!file) return false;
    unsigned char magic[4] = {};
    bool read = std::fread(magic, 1, sizeof magic, file) == sizeof magic;
    std::fclose(file);
    return read && hasExrMagic(magic);
}

}  // namespace rt
