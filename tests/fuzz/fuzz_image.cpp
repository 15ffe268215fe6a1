// The texture and image readers (PPM P3/P6, PFM, PNG and JPEG through stb,
// EXR through OpenEXR), by content, as readImage() picks them.
#include "fuzz_support.h"
#include "raytracer/core/error.h"
#include "raytracer/image/image.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    std::string path = rt_fuzz::writeFile("fuzz.img", data, size);
    try {
        rt::RgbImage image = rt::readImage(path);
    } catch (const rt::InputError &) {
    }
    return 0;
}
