// Farm parts and checkpoints: readFilmFile (trailer checksum, EXR, header,
// tile list, header checksum) on any bytes.
#include "fuzz_support.h"
#include "raytracer/core/error.h"
#include "raytracer/image/film_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    std::string path = rt_fuzz::writeFile("fuzz.exr", data, size);
    try {
        rt::FilmFile film = rt::readFilmFile(path);
    } catch (const rt::InputError &) {
    }
    return 0;
}
