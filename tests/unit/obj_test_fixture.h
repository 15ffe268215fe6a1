// The fixture of the OBJ/MTL tests (test_obj_loader, test_mtl, test_polygon,
// test_mesh_transform): each test writes its own small files into a fresh
// temporary folder, and warnings are captured instead of printed. One class
// for every file, so the ObjLoader suite may span them.
#pragma once

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "raytracer/core/error.h"
#include "raytracer/io/obj_loader.h"
#include "temp_dir_test.h"

namespace rt_test {

inline std::vector<std::string> gWarnings;
inline void captureWarning(const std::string &message) { gWarnings.push_back(message); }

class ObjLoader : public TempDirTest {
protected:
    void SetUp() override {
        TempDirTest::SetUp();
        gWarnings.clear();
        rt::setWarningSink(captureWarning);
    }
    void TearDown() override {
        rt::setWarningSink(nullptr);
        TempDirTest::TearDown();
    }
    // The InputError message of loading `path`, or "" when it loads.
    static std::string loadError(const std::string &path) {
        try {
            rt::loadObj(path);
        } catch (const rt::InputError &e) {
            return e.what();
        }
        return "";
    }
};

inline rt::Vec3 geometricNormal(const rt::ObjMesh &mesh, const rt::ObjMesh::Triangle &t) {
    const rt::Vec3 &p0 = mesh.positions[t.position[0]];
    return cross(mesh.positions[t.position[1]] - p0, mesh.positions[t.position[2]] - p0);
}

inline bool contains(const std::string &text, const std::string &part) { return text.find(part) != std::string::npos; }

inline int materialIndex(const rt::ObjMesh &mesh, const std::string &name) {
    for (size_t i = 0; i < mesh.materials.size(); ++i)
        if (mesh.materials[i].name == name) return int(i);
    return -2;
}

}  // namespace rt_test
