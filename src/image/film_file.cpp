#include "raytracer/image/film_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <algorithm>
#include <filesystem>

#include "raytracer/core/error.h"
#include "raytracer/core/input_file.h"
#include "raytracer/image/exr.h"

namespace rt {

namespace fs = std::filesystem;

namespace {

constexpr const char *kMagic = "raytracer film 1";
constexpr const char kTrailerMagic[9] = "RTFILMCK";

const char *kindName(FilmFile::Kind kind) { return kind == FilmFile::Kind::Part ? "part" : "checkpoint"; }

// Exact text for a number: C99 hex notation.
std::string hexFloat(double v) {
    char buffer[40];
    std::snprintf(buffer, sizeof(buffer), "%a", double(v));
    return buffer;
}

std::string displayText(const FilmDisplay &d) {
    return "exposure=" + hexFloat(d.exposure) + " gamma=" + hexFloat(d.gamma) +
           " tonemap=" + std::to_string(d.toneMapping) + " srgb=" + std::to_string(int(d.srgb)) +
           " tonemapped=" + std::to_string(int(d.toneMapped));
}

bool parseDisplay(const std::string &text, FilmDisplay *d) {
    char exposure[40], gamma[40];
    int tonemap = 0, srgb = 0, toneMapped = 0;
    if (std::sscanf(text.c_str(), "exposure=%39s gamma=%39s tonemap=%d srgb=%d tonemapped=%d", exposure, gamma,
                    &tonemap, &srgb, &toneMapped) != 5)
        return false;
    d->exposure = std::strtod(exposure, nullptr);
    d->gamma = std::strtod(gamma, nullptr);
    d->toneMapping = tonemap;
    d->srgb = srgb != 0;
    d->toneMapped = toneMapped != 0;
    return true;
}

// Over everything the file says: header text and the pixels, counts and
// tile flags, so a flipped bit anywhere is caught.
uint64_t checksum(const FilmFile &f, const std::string &headerText) {
    uint64_t h = fnv1a64(headerText.data(), headerText.size());
    const Film &film = f.film;
    h = fnv1a64(film.rgb().data(), film.rgb().size() * sizeof(float), h);
    h = fnv1a64(film.samples().data(), film.samples().size() * sizeof(uint32_t), h);
    return fnv1a64(film.finished().data(), film.finished().size(), h);
}

// The header fields, one string, in a fixed order (what the checksum covers).
std::string headerText(const FilmFile &f) {
    return std::string(kMagic) + "\n" + kindName(f.kind) + "\n" + f.identity.sceneName + "\n" + f.identity.sceneHash +
           "\n" + f.identity.settings + "\n" + f.identity.version + "\n" + displayText(f.display) + "\n" +
           std::to_string(f.part) + "/" + std::to_string(f.parts) + "\n" + std::to_string(f.film.grid().tileSize()) +
           "\n" + std::to_string(f.rays) + " " + std::to_string(f.badSamples) + " " + hexFloat(f.seconds) +
           "\n";
}

[[noreturn]] void fail(const std::string &path, const std::string &reason) { throw InputError(path + ": " + reason); }

}  // namespace

uint64_t fnv1a64(const void *data, size_t size, uint64_t hash) {
    const unsigned char *bytes = static_cast<const unsigned char *>(data);
    for (size_t i = 0; i < size; ++i) hash = (hash ^ bytes[i]) * 0x100000001b3ull;
    return hash;
}

std::string hex64(uint64_t v) {
    char buffer[20];
    std::snprintf(buffer, sizeof(buffer), "%016" PRIx64, v);
    return buffer;
}

bool tileInPart(int tile, int part, int parts) { return parts > 0 && tile % parts == part - 1; }

std::string FilmIdentity::difference(const FilmIdentity &o) const {
    if (sceneHash != o.sceneHash) return "scene contents differ (hash " + sceneHash + ", not " + o.sceneHash + ")";
    if (settings != o.settings) {
        // Name the first setting that differs.
        auto split = [](const std::string &s) {
            std::vector<std::string> words;
            size_t at = 0;
            while (at < s.size()) {
                size_t end = s.find(' ', at);
                if (end == std::string::npos) end = s.size();
                words.push_back(s.substr(at, end - at));
                at = end + 1;
            }
            return words;
        };
        std::vector<std::string> a = split(settings), b = split(o.settings);
        for (size_t i = 0; i < std::min(a.size(), b.size()); ++i)
            if (a[i] != b[i]) return a[i] + ", not " + b[i];
        return "settings \"" + settings + "\", not \"" + o.settings + "\"";
    }
    if (version != o.version) return "raytracer " + version + ", not " + o.version;
    return "";
}

void writeFilmFile(const std::string &path, const FilmFile &f) {
    const Film &film = f.film;
    ExrFile exr;
    exr.width = film.width();
    exr.height = film.height();
    // Checkpoints are written while rendering: no compression, so writing
    // one costs disk bandwidth but next to no CPU. Parts are written once.
    exr.compress = f.kind == FilmFile::Kind::Part;
    const size_t pixels = size_t(exr.width) * size_t(exr.height);
    const char *names[3] = {"R", "G", "B"};
    for (int c = 0; c < 3; ++c) {
        ExrFile::Channel channel;
        channel.name = names[c];
        channel.type = ExrFile::PixelType::Float;
        channel.floats.resize(pixels);
        for (size_t i = 0; i < pixels; ++i) channel.floats[i] = film.rgb()[i * 3 + size_t(c)];
        exr.channels.push_back(std::move(channel));
    }
    ExrFile::Channel samples;
    samples.name = "samples";
    samples.type = ExrFile::PixelType::Uint;
    samples.uints = film.samples();
    exr.channels.push_back(std::move(samples));

    const std::string header = headerText(f);
    exr.strings["raytracer:film"] = header;
    exr.strings["raytracer:tiles"] = describeTiles(film.finished());
    exr.strings["raytracer:checksum"] = hex64(checksum(f, header));
    exr.strings["raytracer:scene"] = f.identity.sceneName;
    exr.strings["raytracer:kind"] = kindName(f.kind);
    if (f.kind == FilmFile::Kind::Part)
        exr.strings["raytracer:part"] = std::to_string(f.part) + "/" + std::to_string(f.parts);

    try {
        writeExrFile(path, exr);
    } catch (const InputError &) {
        std::remove(path.c_str());
        fail(path, "cannot write " + std::string(kindName(f.kind)) + " file");
    }
    // The trailer: a checksum of every byte before it. EXR readers go by the
    // offset table and never look past the last chunk.
    errno = 0;
    std::FILE *out = std::fopen(path.c_str(), "r+b");
    bool good = out != nullptr;
    if (good) {
        std::vector<unsigned char> bytes;
        unsigned char buffer[1 << 16];
        size_t n;
        while ((n = std::fread(buffer, 1, sizeof(buffer), out)) > 0) bytes.insert(bytes.end(), buffer, buffer + n);
        unsigned char trailer[16];
        std::memcpy(trailer, kTrailerMagic, 8);
        uint64_t hash = fnv1a64(bytes.data(), bytes.size());
        for (int i = 0; i < 8; ++i) trailer[8 + i] = (unsigned char)(hash >> (8 * i));
        good = std::fseek(out, 0, SEEK_END) == 0 && std::fwrite(trailer, 1, 16, out) == 16 && std::fflush(out) == 0 &&
               ::fsync(::fileno(out)) == 0;
        good = std::fclose(out) == 0 && good;
    }
    if (!good) {
        int error = errno;
        std::remove(path.c_str());
        fail(path, std::string("cannot write (") + (error ? std::strerror(error) : "write failed") + ")");
    }
}

FilmFile readFilmFile(const std::string &path) {
    // The whole file against its trailer first: a torn or damaged file is
    // named as such, whatever part of it was hit.
    checkInputFile(path);
    std::FILE *in = std::fopen(path.c_str(), "rb");
    if (!in) fail(path, std::string("cannot open (") + std::strerror(errno) + ")");
    std::vector<unsigned char> bytes;
    unsigned char buffer[1 << 16];
    size_t n;
    while ((n = std::fread(buffer, 1, sizeof(buffer), in)) > 0) bytes.insert(bytes.end(), buffer, buffer + n);
    std::fclose(in);
    const bool hasTrailer = bytes.size() >= 16 && std::memcmp(&bytes[bytes.size() - 16], kTrailerMagic, 8) == 0;
    if (hasTrailer) {
        uint64_t stored = 0;
        for (int i = 0; i < 8; ++i) stored |= uint64_t(bytes[bytes.size() - 8 + size_t(i)]) << (8 * i);
        if (fnv1a64(bytes.data(), bytes.size() - 16) != stored)
            fail(path, "damaged: checksum mismatch (the file was changed or only partly written)");
    }
    if (!hasTrailer) {
        // Never decode what cannot be ours: a film always has its trailer.
        static const char kFilmKey[] = "raytracer:film";
        bool namesFilm = std::search(bytes.begin(), bytes.end(), kFilmKey, kFilmKey + sizeof(kFilmKey) - 1) != bytes.end();
        if (namesFilm) fail(path, "truncated film file (its checksum trailer is missing)");
        fail(path, std::string("not a raytracer part or checkpoint file") + (isExrFile(path) ? "" : " (not an EXR)"));
    }
    ExrFile exr;
    try {
        exr = readExrFile(path);
    } catch (const InputError &e) {
        fail(path, "truncated or damaged film file (" + std::string(e.what()).substr(path.size() + 2) + ")");
    }
    auto text = [&](const char *name) -> const std::string & {
        auto it = exr.strings.find(name);
        if (it == exr.strings.end()) fail(path, "not a raytracer part or checkpoint file (no " + std::string(name) + ")");
        return it->second;
    };
    const std::string &header = text("raytracer:film");
    const std::string &tiles = text("raytracer:tiles");
    const std::string &sum = text("raytracer:checksum");

    // The header text, line by line, in headerText()'s order.
    std::vector<std::string> lines;
    for (size_t at = 0; at < header.size();) {
        size_t end = header.find('\n', at);
        if (end == std::string::npos) break;
        lines.push_back(header.substr(at, end - at));
        at = end + 1;
    }
    if (lines.size() != 10 || lines[0] != kMagic) fail(path, "not a raytracer part or checkpoint file (unknown header)");
    FilmFile f;
    if (lines[1] == "part") f.kind = FilmFile::Kind::Part;
    else if (lines[1] == "checkpoint") f.kind = FilmFile::Kind::Checkpoint;
    else fail(path, "corrupted header (kind \"" + lines[1] + "\")");
    f.identity = {lines[2], lines[3], lines[4], lines[5]};
    int tileSize = 0;
    char secondsText[40] = {0};
    if (!parseDisplay(lines[6], &f.display) || std::sscanf(lines[7].c_str(), "%d/%d", &f.part, &f.parts) != 2 ||
        std::sscanf(lines[8].c_str(), "%d", &tileSize) != 1 || tileSize < 1 ||
        std::sscanf(lines[9].c_str(), "%" SCNu64 " %" SCNu64 " %39s", &f.rays, &f.badSamples, secondsText) != 3)
        fail(path, "corrupted header");
    f.seconds = std::strtod(secondsText, nullptr);
    // The grid must be the one the settings name: anything else is a forged
    // or damaged header, and would misplace tiles.
    char expectedSize[64];
    std::snprintf(expectedSize, sizeof(expectedSize), "size=%dx%d", exr.width, exr.height);
    if (f.identity.settings.find(" tile=" + std::to_string(tileSize)) == std::string::npos ||
        f.identity.settings.find(std::string(" ") + expectedSize + " ") == std::string::npos || tileSize > 4096)
        fail(path, "corrupted header (tile size or image size does not match its settings)");

    const ExrFile::Channel *channels[4] = {exr.find("R"), exr.find("G"), exr.find("B"), exr.find("samples")};
    for (const ExrFile::Channel *c : channels)
        if (!c) fail(path, "corrupted: a channel is missing");
    if (channels[3]->type != ExrFile::PixelType::Uint) fail(path, "corrupted: samples channel is not UINT");
    f.film = Film(TileGrid(exr.width, exr.height, tileSize));
    const size_t pixels = size_t(exr.width) * size_t(exr.height);
    for (int c = 0; c < 3; ++c) {
        if (channels[c]->type != ExrFile::PixelType::Float || channels[c]->floats.size() != pixels)
            fail(path, "corrupted: channel " + channels[c]->name + " is not FLOAT");
        for (size_t i = 0; i < pixels; ++i) f.film.rgb()[i * 3 + size_t(c)] = channels[c]->floats[i];
    }
    if (channels[3]->uints.size() != pixels) fail(path, "corrupted: samples channel has the wrong size");
    f.film.samples() = channels[3]->uints;
    if (!parseTiles(tiles, f.film.grid().tileCount(), &f.film.finished()))
        fail(path, "corrupted: bad tile list \"" + tiles.substr(0, 40) + "\"");
    if (hex64(checksum(f, header)) != sum) fail(path, "corrupted: checksum mismatch (the file was damaged)");
    if (f.kind == FilmFile::Kind::Part &&
        (f.parts < 1 || f.part < 1 || f.part > f.parts || f.parts > f.film.grid().tileCount()))
        fail(path, "corrupted header (part " + lines[7] + ")");
    return f;
}

}  // namespace rt
