// Partial films (farm parts) and checkpoints on disk: an EXR whose R, G, B
// channels are the finished tiles' pixel values (so any EXR viewer shows
// what the file holds) and whose "samples" channel counts each pixel's
// samples, with the render it belongs to, the finished tiles and a checksum
// in the header.
#pragma once

#include <cstdint>
#include <string>

#include "raytracer/image/film.h"

namespace rt {

// What a film is a film of: two films merge only when all of this matches.
struct FilmIdentity {
    std::string sceneName;  // the scene file's name, for messages and headers
    std::string sceneHash;  // of the contents of every file the scene was read from
    std::string settings;   // everything else that decides a pixel: "spp=64 seed=0 sampler=zsobol ..."
    std::string version;    // the raytracer's

    // The first difference from `other`, as "scene hash abc, not def"; empty
    // when they match.
    std::string difference(const FilmIdentity &other) const;
};

// How the film becomes 8-bit output (tonemap.h's DisplayMapping settings),
// so that `raytracer merge` needs no scene.
struct FilmDisplay {
    double exposure = 1, gamma = 1;
    int toneMapping = 0;
    bool srgb = false, toneMapped = true;
};

struct FilmFile {
    enum class Kind { Part, Checkpoint };
    Kind kind = Kind::Part;
    FilmIdentity identity;
    FilmDisplay display;
    int part = 0, parts = 0;  // part k of n (1-based) for Kind::Part
    uint64_t rays = 0, badSamples = 0;
    double seconds = 0;  // render time so far
    Film film;
};

// Writes the file, with a trailing checksum of all its bytes, and flushes it
// to disk; callers write to a temporary and rename it. Throws
// InputError("PATH: reason").
void writeFilmFile(const std::string &path, const FilmFile &file);

// Reads and checks a film file: the trailing checksum, EXR structure, every
// header field, tile list and the header's own checksum. Throws InputError("PATH: reason") for anything else
// (not a raytracer film, truncated, corrupted).
FilmFile readFilmFile(const std::string &path);

// The tiles of part k of n (1-based): every n-th tile from k - 1, so each
// part gets its share of the image's expensive regions.
bool tileInPart(int tile, int part, int parts);

// 16 lower-case hex digits: how hashes appear in headers.
std::string hex64(uint64_t v);

// FNV-1a, 64 bit, over `size` bytes, continuing from `hash`.
uint64_t fnv1a64(const void *data, size_t size, uint64_t hash = 0xcbf29ce484222325ull);

}  // namespace rt
