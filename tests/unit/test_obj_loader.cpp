// OBJ loading (SCENE_FORMAT.md, `mesh`): vertices, faces and their indices,
// the errors and warnings of malformed or unusual files, and robustness
// against damaged input. MTL files are in test_mtl.cpp, polygon
// triangulation in test_polygon.cpp, transforms in test_mesh_transform.cpp.
#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "raytracer/core/error.h"
#include "raytracer/io/obj_loader.h"
#include "raytracer/io/obj_validation.h"
#include "obj_test_fixture.h"
#include "test_helpers.h"

namespace fs = std::filesystem;
using rt::Float;
using rt::Vec3;
using rt_test::contains;
using rt_test::expectVecNear;
using rt_test::geometricNormal;
using rt_test::gWarnings;
using rt_test::materialIndex;
using rt_test::ObjLoader;

// --- geometry --------------------------------------------------------------

TEST_F(ObjLoader, SingleTriangle) {
    rt::ObjMesh mesh = rt::loadObj(write("tri.obj", "v 0 0 0\nv 1 0 0\nv 0 2 0\nf 1 2 3\n"));
    ASSERT_EQ(mesh.positions.size(), 3u);
    expectVecNear(mesh.positions[2], Vec3(0, 2, 0));
    ASSERT_EQ(mesh.triangles.size(), 1u);
    const rt::ObjMesh::Triangle &t = mesh.triangles[0];
    EXPECT_EQ(t.position[0], 0u);
    EXPECT_EQ(t.position[1], 1u);
    EXPECT_EQ(t.position[2], 2u);
    for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(t.normal[k], -1);
        EXPECT_EQ(t.uv[k], -1);
    }
    EXPECT_EQ(t.material, -1);
    EXPECT_TRUE(mesh.normals.empty());
    EXPECT_TRUE(mesh.uvs.empty());
    EXPECT_TRUE(mesh.materials.empty());
    EXPECT_TRUE(gWarnings.empty());
}

TEST_F(ObjLoader, QuadBecomesTwoTrianglesWithTheQuadsWinding) {
    // Counter-clockwise seen from +z: normal +z. The same corners listed the
    // other way round must give -z.
    std::string vertices = "v 0 0 0\nv 2 0 0\nv 2 1 0\nv 0 1 0\n";
    for (int pass = 0; pass < 2; ++pass) {
        std::string face = pass == 0 ? "f 1 2 3 4\n" : "f 4 3 2 1\n";
        rt::ObjMesh mesh = rt::loadObj(write("quad.obj", vertices + face));
        ASSERT_EQ(mesh.triangles.size(), 2u);
        double area = 0;
        for (const rt::ObjMesh::Triangle &t : mesh.triangles) {
            Vec3 n = geometricNormal(mesh, t);
            EXPECT_NEAR(n.x, 0, 1e-6);
            EXPECT_NEAR(n.y, 0, 1e-6);
            EXPECT_GT(pass == 0 ? n.z : -n.z, 0);
            area += length(n) / 2;
        }
        EXPECT_NEAR(area, 2.0, 1e-6);
    }
}

TEST_F(ObjLoader, NegativeIndicesCountBackFromTheLastDefinition) {
    rt::ObjMesh mesh = rt::loadObj(write("neg.obj",
                                         "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\n"
                                         "f -3/-3/-1 -2/-2/-1 -1/-1/-1\n"
                                         "v 5 0 0\nv 6 0 0\nv 5 1 0\n"
                                         "f -3 -2 -1\n"));
    ASSERT_EQ(mesh.triangles.size(), 2u);
    const rt::ObjMesh::Triangle &a = mesh.triangles[0], &b = mesh.triangles[1];
    for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(a.position[k], uint32_t(k));
        EXPECT_EQ(a.uv[k], k);
        EXPECT_EQ(a.normal[k], 0);
        EXPECT_EQ(b.position[k], uint32_t(3 + k));
        EXPECT_EQ(b.normal[k], -1);
    }
}

TEST_F(ObjLoader, NormalsAndUvsAreIndexedPerCorner) {
    rt::ObjMesh mesh = rt::loadObj(write("nuv.obj",
                                         "v 0 0 0\nv 1 0 0\nv 0 1 0\n"
                                         "vt 0.25 0.5\nvt 1 0\nvt 0 1\n"
                                         "vn 0 0 2\nvn 0 3 4\n"
                                         "f 1/3/2 2/2/1 3/1/1\n"
                                         "f 1//2 2//2 3//1\n"));
    ASSERT_EQ(mesh.triangles.size(), 2u);
    const rt::ObjMesh::Triangle &a = mesh.triangles[0], &b = mesh.triangles[1];
    EXPECT_EQ(a.uv[0], 2);
    EXPECT_EQ(a.uv[1], 1);
    EXPECT_EQ(a.uv[2], 0);
    EXPECT_EQ(a.normal[0], 1);
    EXPECT_EQ(a.normal[1], 0);
    EXPECT_EQ(b.uv[0], -1);
    EXPECT_EQ(b.normal[2], 0);
    ASSERT_EQ(mesh.uvs.size(), 3u);
    EXPECT_FLOAT_EQ(mesh.uvs[0].x, 0.25f);
    EXPECT_FLOAT_EQ(mesh.uvs[0].y, 0.5f);
    // Normals are stored unit length: (0, 3, 4) / 5.
    ASSERT_EQ(mesh.normals.size(), 2u);
    expectVecNear(mesh.normals[0], Vec3(0, 0, 1));
    expectVecNear(mesh.normals[1], Vec3(0, Float(0.6), Float(0.8)));
}

TEST_F(ObjLoader, NGonCornersKeepTheirOwnNormalsAndUvs) {
    rt::ObjMesh mesh = rt::loadObj(write("pent.obj",
                                         "v 0 0 0\nv 2 0 0\nv 3 1 0\nv 1 2 0\nv -1 1 0\n"
                                         "vt 0 0\nvt 1 0\nvt 1 1\nvt 0.5 1\nvt 0 1\n"
                                         "vn 0 0 1\nvn 0 0.1 1\nvn 0.1 0 1\nvn 0 -0.1 1\nvn -0.1 0 1\n"
                                         "f 1/1/1 2/2/2 3/3/3 4/4/4 5/5/5\n"));
    ASSERT_EQ(mesh.triangles.size(), 3u);
    for (const rt::ObjMesh::Triangle &t : mesh.triangles)
        for (int k = 0; k < 3; ++k) {
            EXPECT_EQ(t.uv[k], int(t.position[k]));
            EXPECT_EQ(t.normal[k], int(t.position[k]));
        }
}

TEST_F(ObjLoader, CrlfLineEndingsAndInlineCommentsAreAccepted) {
    write("c.mtl", "newmtl a # comment\r\nKd 1 0 0 # red\r\nmap_Kd tex.png # not part of the name\r\n");
    rt::ObjMesh mesh = rt::loadObj(write("c.obj",
                                         "# header\r\nmtllib c.mtl\r\nv 0 0 0 # origin\r\nv 1 0 0\r\nv 0 1 0\r\n"
                                         "usemtl a\r\nf 1 2 3 # face\r\n"));
    ASSERT_EQ(mesh.triangles.size(), 1u);
    ASSERT_EQ(mesh.materials.size(), 1u);
    EXPECT_EQ(mesh.materials[0].name, "a");
    EXPECT_EQ(mesh.triangles[0].material, 0);
    ASSERT_TRUE(mesh.materials[0].texturePath.has_value());
    EXPECT_EQ(*mesh.materials[0].texturePath, (dir_ / "tex.png").string());
}

// --- errors ----------------------------------------------------------------

TEST_F(ObjLoader, MissingObjNamesTheFile) {
    std::string path = (dir_ / "absent.obj").string();
    std::string error = loadError(path);
    EXPECT_TRUE(contains(error, path)) << error;
    EXPECT_TRUE(contains(error, "no such file")) << error;
}

TEST_F(ObjLoader, ADirectoryIsNotReadable) {
    std::string error = loadError(dir_.string());
    EXPECT_TRUE(contains(error, dir_.string())) << error;
    EXPECT_TRUE(contains(error, "directory")) << error;
}

TEST_F(ObjLoader, MalformedObjLinesNameFileAndLine) {
    struct Case {
        const char *line;
        const char *reason;
    };
    const Case cases[] = {
        {"hello world", "unknown statement 'hello'"},
        {"f 1 2 x", "expected an index, got 'x'"},
        {"v 1 abc 2", "expected a number, got 'abc'"},
        {"f 1 2 9", "vertex index 9 is out of range (the file has 4 vertices)"},
        {"f 1 2 -7", "reaches before the first vertex"},
        {"f 0 1 2", "index 0"},
        {"f 1 2", "at least 3 corners"},
        {"f 1/1 2 3", "mix"},
        {"f 1/5 2/1 3/1", "texture coordinate index 5 is out of range"},
        {"f 1//1 2//1 3//1", "normal index 1 is out of range"},
        {"f 1 2 3 4/", "expected v, v/vt, v//vn or v/vt/vn"},
        {"f 1 2x 3", "expected an index"},
        {"v 1 2", "expected 3 or 4 or 6 numbers, got 2"},
        {"v 1e999 0 0", "the number '1e999' is out of range"},
        {"v 1e39 0 0", "out of range"},  // beyond float
        {"v 0 0 12.5e99999", "the number '12.5e99999' is out of range"},  // beyond long double too
        {"vn 0 1", "expected 3 numbers"},
        {"vt u v", "expected a number"},
        {"usemtl", "expected one material name"},
        {"mtllib", "expected a file name"},
        {"usemtlfoo bar", "unknown statement"},
    };
    for (const Case &c : cases) {
        // Four good vertices and one vt, then the bad line as line 6.
        std::string path = write("bad.obj", std::string("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\n") + c.line +
                                                "\nf 1 2 3\n");
        std::string error = loadError(path);
        EXPECT_TRUE(contains(error, path + ":6: ")) << c.line << " -> " << error;
        EXPECT_TRUE(contains(error, c.reason)) << c.line << " -> " << error;
    }
}

TEST_F(ObjLoader, NumbersInEveryDecimalForm) {
    // With a UTF-8 byte order mark in front, as some Windows tools write.
    rt::ObjMesh mesh = rt::loadObj(write("num.obj",
                                         "\xEF\xBB\xBFv .5 -.75 1.\nv +1.5e2 -3.0E-4 007.5\nv 1e-300 -0 1e-50\n"
                                         "v 1e-400 -2.5e-5000 0.00001e-99999\nf 1 2 3\n"));
    ASSERT_EQ(mesh.positions.size(), 4u);
    expectVecNear(mesh.positions[0], Vec3(0.5f, -0.75f, 1));
    EXPECT_FLOAT_EQ(mesh.positions[1].x, 150);
    EXPECT_FLOAT_EQ(mesh.positions[1].y, -3e-4f);
    EXPECT_FLOAT_EQ(mesh.positions[1].z, 7.5f);
    expectVecNear(mesh.positions[2], Vec3(0), 0);  // below float range: 0
    expectVecNear(mesh.positions[3], Vec3(0), 0);  // below even double's
}

TEST_F(ObjLoader, HarmlessStatementsAreAccepted) {
    rt::ObjMesh mesh = rt::loadObj(write("ok.obj",
                                         "# comment\no thing\ng a b\ns 1\ns off\nv 0 0 0\nv 1 0 0\nv 0 1 0 1\n"
                                         "v 0 0 1 1 0 0\nl 1 2\nf 1 2 3\n"));
    EXPECT_EQ(mesh.triangles.size(), 1u);
    EXPECT_EQ(mesh.positions.size(), 4u);
    ASSERT_EQ(gWarnings.size(), 1u);  // the ignored line element
    EXPECT_TRUE(contains(gWarnings[0], "ignored")) << gWarnings[0];
}

TEST_F(ObjLoader, ZeroAreaPolygonIsSkippedWithAWarning) {
    rt::ObjMesh mesh = rt::loadObj(write("flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 3 0 0\nf 1 2 3 4\n"));
    EXPECT_TRUE(mesh.triangles.empty());
    ASSERT_GE(gWarnings.size(), 1u);
    EXPECT_TRUE(contains(gWarnings[0], "flat.obj:5:")) << gWarnings[0];
}

// --- the shared example scene ----------------------------------------------

TEST_F(ObjLoader, SharedEmissiveLampLoads) {
    // The copy of ../shared/scenes/pathtracing/emissive_lamp.obj kept with
    // the Mitsuba references (tests/references/README.md).
    fs::path obj = fs::path(RAYTRACER_SOURCE_DIR) / "tests" / "references" / "pathtracing" / "emissive_lamp.obj";
    ASSERT_TRUE(fs::exists(obj)) << obj.string() << " not found";
    rt::ObjMesh mesh = rt::loadObj(obj.string());
    // An icosahedron (20 triangles) and one backdrop quad written with
    // negative indices (2 triangles).
    EXPECT_EQ(mesh.positions.size(), 16u);
    ASSERT_EQ(mesh.materials.size(), 2u);
    int glow = materialIndex(mesh, "lamp_glow"), backdrop = materialIndex(mesh, "backdrop");
    ASSERT_GE(glow, 0);
    ASSERT_GE(backdrop, 0);
    size_t glowCount = 0, backdropCount = 0;
    for (const rt::ObjMesh::Triangle &t : mesh.triangles) {
        glowCount += t.material == glow;
        backdropCount += t.material == backdrop;
        if (t.material == backdrop) {
            for (int k = 0; k < 3; ++k) EXPECT_GE(t.position[k], 12u);
        }
    }
    EXPECT_EQ(glowCount, 20u);
    EXPECT_EQ(backdropCount, 2u);
    EXPECT_EQ(mesh.triangles.size(), 22u);
    const rt::MtlMaterial &lamp = mesh.materials[size_t(glow)];
    ASSERT_TRUE(lamp.emission.has_value());
    expectVecNear(*lamp.emission, Vec3(8, 6.5f, 4));
    // The icosahedron is wound counter-clockwise seen from outside.
    for (const rt::ObjMesh::Triangle &t : mesh.triangles) {
        if (t.material != glow) continue;
        Vec3 faceCentre = (mesh.positions[t.position[0]] + mesh.positions[t.position[1]] + mesh.positions[t.position[2]]) / 3;
        EXPECT_GT(dot(geometricNormal(mesh, t), faceCentre), 0);
    }
}

// --- robustness ------------------------------------------------------------

namespace {

// A loaded mesh is usable: every index in range, every value finite.
void expectConsistent(const rt::ObjMesh &mesh) {
    for (const Vec3 &p : mesh.positions) ASSERT_TRUE(rt::isFinite(p));
    for (const Vec3 &n : mesh.normals) ASSERT_TRUE(rt::isFinite(n));
    for (const rt::ObjMesh::Triangle &t : mesh.triangles) {
        for (int k = 0; k < 3; ++k) {
            ASSERT_LT(t.position[k], mesh.positions.size());
            ASSERT_LT(t.normal[k], int(mesh.normals.size()));
            ASSERT_GE(t.normal[k], -1);
            ASSERT_LT(t.uv[k], int(mesh.uvs.size()));
            ASSERT_GE(t.uv[k], -1);
        }
        ASSERT_GE(t.material, -1);
        ASSERT_LT(t.material, int(mesh.materials.size()));
    }
}

}  // namespace

TEST_F(ObjLoader, TruncatedAndGarbledFilesFailCleanlyOrLoadConsistently) {
    write("f.mtl", "newmtl a\nKd 1 0.5 0\nKs 0.2 0.2 0.2\nNs 10\nsigma_a 1 2 3\nnewmtl b\nKe 1 1 1\nd 0.5\n");
    const std::string good =
        "mtllib f.mtl\nv 0 0 0\nv 2 0 0\nv 2 1 0\nv 1 1 0\nv 1 3 0\nv 0 3 0\n"
        "vt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\nusemtl a\nf 1/1/1 2/2/1 3/3/1 4/1/1 5/2/1 6/3/1\n"
        "usemtl b\nf -6 -5 -4\nf 1//1 2//1 3//1\n";
    std::mt19937 rng(12345);
    const std::string alphabet = "0123456789 -./#\nvftnlsgoe\r\tx+";
    size_t failed = 0, loaded = 0;
    auto attempt = [&](const std::string &text) {
        std::string path = write("fuzz.obj", text);
        try {
            rt::ObjMesh mesh = rt::loadObj(path);
            expectConsistent(mesh);
            ++loaded;
        } catch (const rt::InputError &e) {
            EXPECT_TRUE(contains(e.what(), "fuzz.obj") || contains(e.what(), "f.mtl")) << e.what();
            ++failed;
        }
    };
    for (size_t cut = 0; cut <= good.size(); ++cut) attempt(good.substr(0, cut));
    for (int round = 0; round < 250; ++round) {
        std::string text = good;
        int edits = 1 + int(rng() % 4);
        for (int e = 0; e < edits; ++e) {
            size_t at = rng() % text.size();
            switch (rng() % 3) {
                case 0: text[at] = alphabet[rng() % alphabet.size()]; break;
                case 1: text.erase(at, 1 + rng() % 3); break;
                default: text.insert(at, 1, alphabet[rng() % alphabet.size()]); break;
            }
            if (text.empty()) text = "v";
        }
        attempt(text);
    }
    EXPECT_GT(failed, 0u);
    EXPECT_GT(loaded, 0u);
}


// Counts beyond what the indices hold stop at the line that overflows them
// (issue 9: the real limits, 2^31 - 1 attributes and 2^30 triangles, need
// files of tens of GB, so the same checks run here with small limits).
TEST(ObjLimits, TooManyAttributesOrTrianglesNameTheLineThatOverflows) {
    rt::obj_detail::ObjLimits limits;
    limits.attributes = 3;
    limits.triangles = 2;
    const std::string quad = "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\nvn 0 0 1\nvt 0 0\nf 1 2 3\n";
    EXPECT_NO_THROW(rt::obj_detail::scanObj(quad, "ok.obj", limits));
    auto messageOf = [&](const std::string &text) {
        try {
            rt::obj_detail::scanObj(text, "big.obj", limits);
        } catch (const rt::InputError &e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    EXPECT_EQ(messageOf("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"),
              "big.obj:4: more than 3 vertices, more than the mesh's indices can address");
    EXPECT_EQ(messageOf("vn 0 0 1\nvn 0 0 1\nvn 0 0 1\nvn 0 0 1\n"),
              "big.obj:4: more than 3 normals, more than the mesh's indices can address");
    EXPECT_EQ(messageOf("vt 0 0\nvt 0 0\nvt 0 0\nvt 0 0\n"),
              "big.obj:4: more than 3 texture coordinates, more than the mesh's indices can address");
    // A quad is two triangles: the second face brings the count to 3.
    EXPECT_EQ(messageOf("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\nf 1 2 3 1\n"),
              "big.obj:5: more than 2 triangles, more than the scene's triangle indices can address");
    // The defaults are the real index spaces.
    EXPECT_EQ(rt::obj_detail::ObjLimits().attributes, uint64_t(INT32_MAX));
    EXPECT_EQ(rt::obj_detail::ObjLimits().triangles, uint64_t(1) << 30);
}
