// The JSON scene loader on scene text in memory. Mesh and texture files
// are refused (the filter allows only the private folder, where nothing
// is), so every path the input names meets the "not allowed" error; OBJ,
// MTL and images have harnesses of their own.
#include <string>

#include "fuzz_support.h"
#include "raytracer/core/error.h"
#include "raytracer/io/scene_loader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    const std::string &folder = rt_fuzz::privateFolder();
    try {
        rt::Scene scene = rt::loadSceneFromString(std::string(reinterpret_cast<const char *>(data), size),
                                                  "fuzz.json", folder);
    } catch (const rt::InputError &) {
    }
    return 0;
}
