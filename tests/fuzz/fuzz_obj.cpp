// The OBJ reader (our checks, then tinyobjloader) on OBJ text in memory.
// An mtllib line may name "fuzz.mtl", which holds the input's text after a
// line "#MTL" (if any), so OBJ and MTL meet in one input.
#include <string>

#include "fuzz_support.h"
#include "raytracer/core/error.h"
#include "raytracer/io/obj_loader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    std::string text(reinterpret_cast<const char *>(data), size);
    std::string mtl;
    size_t split = text.find("\n#MTL\n");
    if (split != std::string::npos) {
        mtl = text.substr(split + 6);
        text.resize(split);
    }
    rt_fuzz::writeFile("fuzz.mtl", reinterpret_cast<const uint8_t *>(mtl.data()), mtl.size());
    try {
        rt::ObjMesh mesh = rt::loadObjFromText(text, rt_fuzz::privateFolder() + "fuzz.obj");
    } catch (const rt::InputError &) {
    }
    return 0;
}
