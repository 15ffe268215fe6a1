// OpenEXR files through the OpenEXR 3 library: the float output format
// (linear radiance, half or float) and, with extra channels, the container
// of partial films and checkpoints (image/film_file.h).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "raytracer/image/image.h"

namespace rt {

// One scanline EXR in memory: any number of channels of one pixel type
// each, and string / int / double header attributes. Row 0 is the top row
// (EXR's own order).
struct ExrFile {
    enum class PixelType { Half, Float, Uint };
    struct Channel {
        std::string name;
        PixelType type = PixelType::Float;
        std::vector<float> floats;   // Half and Float channels: width * height values
        std::vector<uint32_t> uints;  // Uint channels: width * height values
    };
    int width = 0;
    int height = 0;
    std::vector<Channel> channels;
    std::map<std::string, std::string> strings;
    std::map<std::string, int> ints;
    std::map<std::string, double> doubles;
    bool compress = true;  // ZIP; false: uncompressed

    const Channel *find(const std::string &name) const;
};

// Throws InputError("PATH: reason") when the file cannot be written (and
// removes what was written of it). A malformed ExrFile (a channel of the
// wrong size, a name twice, an attribute named like one OpenEXR reserves:
// channels, compression, dataWindow, ..., type, name, version, chunkCount)
// is the caller's bug: std::invalid_argument.
void writeExrFile(const std::string &path, const ExrFile &file);
// Reads every channel (half channels come back as floats) and every string,
// int and double attribute but the reserved ones. Throws
// InputError("PATH: reason") for a missing, truncated or corrupted file, one
// that is not EXR, or one whose data window does not start at (0, 0), lies
// beyond its display window, or exceeds 2^28 pixels. Uncompressed pixels
// carry no checksum: damage to them cannot be seen.
ExrFile readExrFile(const std::string &path);

// Linear RGB as channels R, G, B: half by default, float with `asFloat`;
// `attributes` become string attributes of the header.
void writeEXR(const std::string &path, const RgbImage &image, bool asFloat,
              const std::map<std::string, std::string> &attributes = {});

// True when the file starts with the EXR magic number.
bool isExrFile(const std::string &path);

}  // namespace rt
