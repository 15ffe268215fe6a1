// The MTL reader: the input is fuzz.mtl, named by a fixed one-triangle OBJ
// that uses its first material.
#include <string>

#include "fuzz_support.h"
#include "raytracer/core/error.h"
#include "raytracer/io/obj_loader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    rt_fuzz::writeFile("fuzz.mtl", data, size);
    static const std::string kObj = "mtllib fuzz.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nusemtl m\nf 1/1 2/1 3/1\n";
    try {
        rt::ObjMesh mesh = rt::loadObjFromText(kObj, rt_fuzz::privateFolder() + "fuzz.obj");
    } catch (const rt::InputError &) {
    }
    return 0;
}
