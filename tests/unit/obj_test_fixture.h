// The fixture of the OBJ/MTL tests (test_obj_loader, test_mtl, test_polygon,
// test_mesh_transform): each test writes its own small files into a fresh
// temporary folder, and warnings are captured instead of printed. One class
// for every file, so the ObjLoader suite may span them.
#pragma once

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "raytracer/core/error.h"
#include "raytracer/io/obj_loader.h"

namespace rt_test {

inline std::vector<std::string> gWarnings;
inline void captureWarning(const std::string &message) { gWarnings.push_back(message); }

class ObjLoader : public ::testing::Test {
protected:
    void SetUp() override {
        const ::testing::TestInfo *info = ::testing::UnitTest::GetInstance()->current_test_info();
        dir_ = std::filesystem::temp_directory_path() /
               ("rt_obj_" + std::to_string(getpid()) + "_" + info->test_suite_name() + "_" + info->name());
        std::filesystem::remove_all(dir_);
        std::filesystem::create_directories(dir_);
        gWarnings.clear();
        rt::setWarningSink(captureWarning);
    }
    void TearDown() override {
        rt::setWarningSink(nullptr);
        std::filesystem::remove_all(dir_);
    }
    std::string write(const std::string &name, const std::string &text) {
        std::filesystem::path path = dir_ / name;
        std::filesystem::create_directories(path.parent_path());
        std::ofstream(path, std::ios::binary) << text;
        return path.string();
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
    std::filesystem::path dir_;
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
