// OBJ/MTL loading (SCENE_FORMAT.md, `mesh` and "MTL mapping for meshes") and
// mesh transforms. Every test writes its own small files into a fresh
// temporary folder and checks hand-computed results.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "raytracer/core/error.h"
#include "raytracer/io/obj_loader.h"

namespace fs = std::filesystem;
using rt::Float;
using rt::Vec3;

namespace {

std::vector<std::string> gWarnings;
void captureWarning(const std::string &message) { gWarnings.push_back(message); }

class ObjLoader : public ::testing::Test {
protected:
    void SetUp() override {
        const ::testing::TestInfo *info = ::testing::UnitTest::GetInstance()->current_test_info();
        dir_ = fs::temp_directory_path() /
               ("rt_obj_" + std::to_string(getpid()) + "_" + info->test_suite_name() + "_" + info->name());
        fs::remove_all(dir_);
        fs::create_directories(dir_);
        gWarnings.clear();
        rt::setWarningSink(captureWarning);
    }
    void TearDown() override {
        rt::setWarningSink(nullptr);
        fs::remove_all(dir_);
    }
    std::string write(const std::string &name, const std::string &text) {
        fs::path path = dir_ / name;
        fs::create_directories(path.parent_path());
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
    fs::path dir_;
};

Vec3 geometricNormal(const rt::ObjMesh &mesh, const rt::ObjMesh::Triangle &t) {
    const Vec3 &p0 = mesh.positions[t.position[0]];
    return cross(mesh.positions[t.position[1]] - p0, mesh.positions[t.position[2]] - p0);
}

void expectVecNear(const Vec3 &actual, const Vec3 &expected, double tolerance = 1e-5) {
    EXPECT_NEAR(actual.x, expected.x, tolerance);
    EXPECT_NEAR(actual.y, expected.y, tolerance);
    EXPECT_NEAR(actual.z, expected.z, tolerance);
}

struct P2 {
    double x, y;
};
double signedArea(const std::vector<P2> &polygon) {
    double twice = 0;
    for (size_t i = 0; i < polygon.size(); ++i) {
        const P2 &a = polygon[i], &b = polygon[(i + 1) % polygon.size()];
        twice += a.x * b.y - b.x * a.y;
    }
    return twice / 2;
}
// Crossing-number test; the sample points used below never lie on an edge.
bool inside(const std::vector<P2> &polygon, P2 p) {
    bool in = false;
    for (size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
        const P2 &a = polygon[i], &b = polygon[j];
        if ((a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x) in = !in;
    }
    return in;
}

// The plane z = 0 tilted about the x axis: (x, y) -> (x, 0.6 y, 0.8 y), so
// the triangulation has to find the plane itself. Its normal for a
// counter-clockwise polygon is (0, -0.8, 0.6).
const Vec3 kTiltedNormal(0, Float(-0.8), Float(0.6));
std::string tiltedPolygonObj(const std::vector<P2> &polygon) {
    std::string obj;
    for (const P2 &p : polygon)
        obj += "v " + std::to_string(p.x) + " " + std::to_string(0.6 * p.y) + " " + std::to_string(0.8 * p.y) + "\n";
    obj += "f";
    for (size_t i = 1; i <= polygon.size(); ++i) obj += " " + std::to_string(i);
    return obj + "\n";
}

// Each triangle of a triangulated polygon must wind like it, lie inside it
// (checked at points near its corners and centre), and together cover its area.
void expectTriangulationOf(const std::vector<P2> &polygon, const rt::ObjMesh &mesh) {
    ASSERT_EQ(mesh.triangles.size(), polygon.size() - 2);
    double total = 0;
    for (const rt::ObjMesh::Triangle &t : mesh.triangles) {
        std::vector<P2> tri = {polygon[t.position[0]], polygon[t.position[1]], polygon[t.position[2]]};
        double area = signedArea(tri);
        EXPECT_GT(area, 0) << "triangle " << t.position[0] << " " << t.position[1] << " " << t.position[2];
        EXPECT_GT(dot(geometricNormal(mesh, t), kTiltedNormal), 0);
        total += area;
        P2 centre{(tri[0].x + tri[1].x + tri[2].x) / 3, (tri[0].y + tri[1].y + tri[2].y) / 3};
        EXPECT_TRUE(inside(polygon, centre));
        for (const P2 &corner : tri)
            EXPECT_TRUE(inside(polygon, {0.9 * corner.x + 0.1 * centre.x, 0.9 * corner.y + 0.1 * centre.y}));
    }
    EXPECT_NEAR(total, signedArea(polygon), 1e-5);
}

bool contains(const std::string &text, const std::string &part) { return text.find(part) != std::string::npos; }

const rt::MtlMaterial *findMaterial(const rt::ObjMesh &mesh, const std::string &name) {
    for (const rt::MtlMaterial &m : mesh.materials)
        if (m.name == name) return &m;
    return nullptr;
}
int materialIndex(const rt::ObjMesh &mesh, const std::string &name) {
    for (size_t i = 0; i < mesh.materials.size(); ++i)
        if (mesh.materials[i].name == name) return int(i);
    return -2;
}

}  // namespace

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

TEST_F(ObjLoader, ConcaveLShapeIsEarClipped) {
    // Area 2 x 1 + 1 x 2 = 4; the reflex corner is (1, 1).
    std::vector<P2> polygon = {{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 3}, {0, 3}};
    rt::ObjMesh mesh = rt::loadObj(write("l.obj", tiltedPolygonObj(polygon)));
    EXPECT_NEAR(signedArea(polygon), 4.0, 1e-12);
    expectTriangulationOf(polygon, mesh);
}

TEST_F(ObjLoader, ConcaveDartQuadUsesTheInsideDiagonal) {
    // Area 5. The reflex corner (0, 0) must be joined to (0, -5); the shorter
    // diagonal (1, 0.5)-(-1, 0.5) lies outside (tinyobjloader would take it).
    std::vector<P2> polygon = {{0, -5}, {1, 0.5}, {0, 0}, {-1, 0.5}};
    rt::ObjMesh mesh = rt::loadObj(write("dart.obj", tiltedPolygonObj(polygon)));
    EXPECT_NEAR(signedArea(polygon), 5.0, 1e-12);
    expectTriangulationOf(polygon, mesh);
}

TEST_F(ObjLoader, ConcaveCombIsEarClipped) {
    // A 5 x 1 bar with three 1 x 2 teeth: area 5 + 3 * 2 = 11.
    std::vector<P2> polygon = {{0, 0}, {5, 0}, {5, 3}, {4, 3}, {4, 1}, {3, 1},
                               {3, 3}, {2, 3}, {2, 1}, {1, 1}, {1, 3}, {0, 3}};
    rt::ObjMesh mesh = rt::loadObj(write("comb.obj", tiltedPolygonObj(polygon)));
    EXPECT_NEAR(signedArea(polygon), 11.0, 1e-12);
    expectTriangulationOf(polygon, mesh);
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

// --- materials -------------------------------------------------------------

TEST_F(ObjLoader, UsemtlGroupsGiveEachTriangleItsMaterial) {
    write("two.mtl", "newmtl red\nKd 1 0 0\n\nnewmtl blue\nKd 0 0 1\n");
    rt::ObjMesh mesh = rt::loadObj(write("groups.obj",
                                         "mtllib two.mtl\n"
                                         "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                                         "f 1 2 3\n"          // before any usemtl: the JSON material
                                         "usemtl blue\nf 1 2 3 4\n"
                                         "o other\ng part\n"  // o and g do not reset the material
                                         "f 1 3 4\n"
                                         "usemtl red\nf 1 2 3\n"));
    ASSERT_EQ(mesh.materials.size(), 2u);
    int red = materialIndex(mesh, "red"), blue = materialIndex(mesh, "blue");
    ASSERT_GE(red, 0);
    ASSERT_GE(blue, 0);
    ASSERT_EQ(mesh.triangles.size(), 5u);
    std::vector<int> expected = {-1, blue, blue, blue, red};
    for (size_t i = 0; i < expected.size(); ++i) EXPECT_EQ(mesh.triangles[i].material, expected[i]) << i;
    EXPECT_TRUE(gWarnings.empty());
}

TEST_F(ObjLoader, SeveralLibrariesOnOneMtllibLineAreAllLoaded) {
    write("a.mtl", "newmtl first\nKd 1 1 0\n");
    write("b.mtl", "newmtl second\nKd 0 1 1\n");
    rt::ObjMesh mesh = rt::loadObj(write("libs.obj",
                                         "mtllib a.mtl b.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"
                                         "usemtl second\nf 1 2 3\nusemtl first\nf 1 2 3\n"));
    ASSERT_EQ(mesh.triangles.size(), 2u);
    EXPECT_EQ(mesh.triangles[0].material, materialIndex(mesh, "second"));
    EXPECT_EQ(mesh.triangles[1].material, materialIndex(mesh, "first"));
}

TEST_F(ObjLoader, UnknownUsemtlWarnsAndFallsBackToTheJsonMaterial) {
    write("m.mtl", "newmtl known\nKd 1 1 1\n");
    rt::ObjMesh mesh = rt::loadObj(write("unknown.obj", "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl nope\nf 1 2 3\n"
                                                        "usemtl nope\nf 1 2 3\n"));
    ASSERT_EQ(mesh.triangles.size(), 2u);
    EXPECT_EQ(mesh.triangles[0].material, -1);
    EXPECT_EQ(mesh.triangles[1].material, -1);
    ASSERT_EQ(gWarnings.size(), 1u);  // once per name
    EXPECT_TRUE(contains(gWarnings[0], "unknown.obj:5:")) << gWarnings[0];
    EXPECT_TRUE(contains(gWarnings[0], "nope")) << gWarnings[0];
}

TEST_F(ObjLoader, MtlKeysMapOntoMaterialFields) {
    // The MTL sits in a sub-folder: map_Kd resolves against the MTL's folder.
    write("mats/all.mtl",
          "newmtl glass\n"
          "Kd 0.1 0.2 0.3\nKs 0.4 0.5 0.6\nNs 120\nKe 1 2 3\nNi 1.33\nd 0.7\nillum 7\n"
          "Tf 0.9 0.8 0.7\nPr 0.25\nPm 0.75\nmap_Kd -s 2 2 1 tex/wood.png\n"
          "sigma_a 0.01 0.02 0.03\nsigma_s 1.5\ng -0.3\n"
          "newmtl tr\nTr 0.25\nillum 2\n"
          "newmtl grey\nKd 0.5\n");
    rt::ObjMesh mesh = rt::loadObj(write("m.obj", "mtllib mats/all.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl glass\nf 1 2 3\n"));
    ASSERT_EQ(mesh.materials.size(), 3u);

    const rt::MtlMaterial *glass = findMaterial(mesh, "glass");
    ASSERT_NE(glass, nullptr);
    ASSERT_TRUE(glass->diffuseColor && glass->specularColor && glass->specularExponent && glass->emission &&
                glass->refractiveIndex && glass->opacity && glass->isRefractive && glass->transmissionFilter &&
                glass->roughness && glass->metallic && glass->texturePath && glass->sigmaA && glass->sigmaS && glass->g);
    expectVecNear(*glass->diffuseColor, Vec3(0.1f, 0.2f, 0.3f));
    expectVecNear(*glass->specularColor, Vec3(0.4f, 0.5f, 0.6f));
    EXPECT_FLOAT_EQ(*glass->specularExponent, 120);
    expectVecNear(*glass->emission, Vec3(1, 2, 3));
    EXPECT_FLOAT_EQ(*glass->refractiveIndex, 1.33f);
    EXPECT_FLOAT_EQ(*glass->opacity, 0.7f);
    EXPECT_TRUE(*glass->isRefractive);
    expectVecNear(*glass->transmissionFilter, Vec3(0.9f, 0.8f, 0.7f));
    EXPECT_FLOAT_EQ(*glass->roughness, 0.25f);
    EXPECT_FLOAT_EQ(*glass->metallic, 0.75f);
    EXPECT_EQ(*glass->texturePath, (dir_ / "mats" / "tex" / "wood.png").string());
    expectVecNear(*glass->sigmaA, Vec3(0.01f, 0.02f, 0.03f));
    expectVecNear(*glass->sigmaS, Vec3(1.5f));  // one number: the same for r, g and b
    EXPECT_FLOAT_EQ(*glass->g, -0.3f);

    // Tr without d: opacity = 1 - Tr; illum 2 is present and not refractive.
    const rt::MtlMaterial *tr = findMaterial(mesh, "tr");
    ASSERT_NE(tr, nullptr);
    ASSERT_TRUE(tr->opacity.has_value());
    EXPECT_FLOAT_EQ(*tr->opacity, 0.75f);
    ASSERT_TRUE(tr->isRefractive.has_value());
    EXPECT_FALSE(*tr->isRefractive);
    EXPECT_FALSE(tr->diffuseColor || tr->specularColor || tr->specularExponent || tr->emission || tr->refractiveIndex ||
                 tr->transmissionFilter || tr->roughness || tr->metallic || tr->texturePath || tr->sigmaA || tr->sigmaS ||
                 tr->g);

    // Only what the file says: "Kd 0.5" is grey (the MTL rule), nothing else is set.
    const rt::MtlMaterial *grey = findMaterial(mesh, "grey");
    ASSERT_NE(grey, nullptr);
    ASSERT_TRUE(grey->diffuseColor.has_value());
    expectVecNear(*grey->diffuseColor, Vec3(0.5f));
    EXPECT_FALSE(grey->specularColor || grey->specularExponent || grey->emission || grey->refractiveIndex ||
                 grey->opacity || grey->isRefractive || grey->transmissionFilter || grey->roughness || grey->metallic ||
                 grey->texturePath || grey->sigmaA || grey->sigmaS || grey->g);
}

TEST_F(ObjLoader, DissolveWinsOverTr) {
    write("d.mtl", "newmtl m\nd 0.4\nTr 0.9\n");
    rt::ObjMesh mesh = rt::loadObj(write("d.obj", "mtllib d.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"));
    ASSERT_EQ(mesh.materials.size(), 1u);
    ASSERT_TRUE(mesh.materials[0].opacity.has_value());
    EXPECT_FLOAT_EQ(*mesh.materials[0].opacity, 0.4f);
}

TEST(MergeMaterial, MtlKeysReplaceAndAbsentKeysKeepTheBase) {
    rt::Material base;
    base.kd = 0.6f;
    base.ks = 0.3f;
    base.diffuseColor = Vec3(0.2f);
    base.specularColor = Vec3(0.9f);
    base.specularExponent = 7;
    base.isReflective = true;
    base.reflectivity = 0.4f;
    base.refractiveIndex = 1.2f;
    base.roughness = 0.45f;
    base.emission = Vec3(0.5f);
    base.scaleU = 3;
    base.texture = 5;

    rt::MtlMaterial mtl;
    mtl.diffuseColor = Vec3(1, 0, 0);
    mtl.specularColor = Vec3(0);  // present but black: ks = 0
    mtl.metallic = 1;
    mtl.sigmaS = Vec3(2);
    rt::Material m = rt::mergeMaterial(mtl, base);
    expectVecNear(m.diffuseColor, Vec3(1, 0, 0));
    EXPECT_EQ(m.kd, 1);
    expectVecNear(m.specularColor, Vec3(0));
    EXPECT_EQ(m.ks, 0);
    EXPECT_EQ(m.metallic, 1);
    expectVecNear(m.sigmaS, Vec3(2));
    // Everything the MTL left out is the base's.
    EXPECT_EQ(m.specularExponent, 7);
    EXPECT_TRUE(m.isReflective);
    EXPECT_FLOAT_EQ(m.reflectivity, 0.4f);
    EXPECT_FLOAT_EQ(m.refractiveIndex, 1.2f);
    EXPECT_FLOAT_EQ(m.roughness, 0.45f);
    expectVecNear(m.emission, Vec3(0.5f));
    EXPECT_EQ(m.scaleU, 3);
    EXPECT_EQ(m.texture, 5);
    expectVecNear(m.sigmaA, Vec3(0));

    rt::MtlMaterial shiny;
    shiny.specularColor = Vec3(0, 0.5f, 0);
    shiny.emission = Vec3(8, 6.5f, 4);
    shiny.opacity = 0.5f;
    shiny.isRefractive = true;
    shiny.refractiveIndex = 1.9f;
    shiny.roughness = 0.1f;
    shiny.g = 0.2f;
    rt::Material s = rt::mergeMaterial(shiny, base);
    EXPECT_EQ(s.ks, 1);
    expectVecNear(s.specularColor, Vec3(0, 0.5f, 0));
    EXPECT_FLOAT_EQ(s.kd, 0.6f);  // no Kd: the base's kd and colour stay
    expectVecNear(s.diffuseColor, Vec3(0.2f));
    expectVecNear(s.emission, Vec3(8, 6.5f, 4));
    EXPECT_FLOAT_EQ(s.opacity, 0.5f);
    EXPECT_TRUE(s.isRefractive);
    EXPECT_FLOAT_EQ(s.refractiveIndex, 1.9f);
    EXPECT_FLOAT_EQ(s.roughness, 0.1f);
    EXPECT_FLOAT_EQ(s.g, 0.2f);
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

TEST_F(ObjLoader, MissingMtlNamesTheMtlAndTheMtllibLine) {
    std::string path = write("nomtl.obj", "v 0 0 0\nmtllib gone.mtl\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    std::string error = loadError(path);
    EXPECT_TRUE(contains(error, path + ":2:")) << error;
    EXPECT_TRUE(contains(error, (dir_ / "gone.mtl").string())) << error;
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

TEST_F(ObjLoader, MalformedMtlLinesNameTheMtlAndLine) {
    struct Case {
        const char *line;
        const char *reason;
    };
    const Case cases[] = {
        {"Kd 1 x 1", "expected a number, got 'x'"},
        {"Kd 1 1", "expected 1 or 3 numbers"},
        {"Ns", "expected 1 number, got 0"},
        {"illum 1e1", "integer"},
        {"d 1.5", "[0, 1]"},
        {"Ni -1", "must be positive"},
        {"illum 2.5", "integer"},
        {"Kd spectral file.rfl", "not supported"},
        {"sigma_a 1 2", "expected 1 or 3 numbers"},
        {"g 1", "(-1, 1)"},
        {"map_Kd", "expected a file name"},
        {"0.5 0.5 0.5", "not an MTL statement"},
    };
    for (const Case &c : cases) {
        std::string mtl = write("bad.mtl", std::string("newmtl m\nKd 1 1 1\n") + c.line + "\n");
        std::string obj = write("ok.obj", "mtllib bad.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
        std::string error = loadError(obj);
        EXPECT_TRUE(contains(error, mtl + ":3: ")) << c.line << " -> " << error;
        EXPECT_TRUE(contains(error, c.reason)) << c.line << " -> " << error;
    }
}

TEST_F(ObjLoader, UnknownMtlKeywordsWarnOnce) {
    write("extra.mtl", "newmtl m\nKm 0.5\nKd 0.25 0.5 1\nKm 0.7\n");
    rt::ObjMesh mesh = rt::loadObj(write("extra.obj", "mtllib extra.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m\nf 1 2 3\n"));
    ASSERT_EQ(mesh.materials.size(), 1u);
    ASSERT_TRUE(mesh.materials[0].diffuseColor.has_value());
    expectVecNear(*mesh.materials[0].diffuseColor, Vec3(0.25f, 0.5f, 1));
    ASSERT_EQ(gWarnings.size(), 1u);
    EXPECT_TRUE(contains(gWarnings[0], "extra.mtl:2:")) << gWarnings[0];
    EXPECT_TRUE(contains(gWarnings[0], "'Km'")) << gWarnings[0];
}

TEST_F(ObjLoader, NumbersInEveryDecimalForm) {
    // With a UTF-8 byte order mark in front, as some Windows tools write.
    rt::ObjMesh mesh = rt::loadObj(write("num.obj",
                                         "\xEF\xBB\xBFv .5 -.75 1.\nv +1.5e2 -3.0E-4 007.5\nv 1e-300 -0 1e-50\nf 1 2 3\n"));
    ASSERT_EQ(mesh.positions.size(), 3u);
    expectVecNear(mesh.positions[0], Vec3(0.5f, -0.75f, 1));
    EXPECT_FLOAT_EQ(mesh.positions[1].x, 150);
    EXPECT_FLOAT_EQ(mesh.positions[1].y, -3e-4f);
    EXPECT_FLOAT_EQ(mesh.positions[1].z, 7.5f);
    expectVecNear(mesh.positions[2], Vec3(0), 0);  // below float range: 0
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

// --- transforms ------------------------------------------------------------

TEST(MeshTransform, RotatingNinetyDegreesAboutYMapsXToMinusZ) {
    rt::MeshTransform t;
    t.rotateAxis = Vec3(0, 1, 0);
    t.rotateDegrees = 90;
    // Counter-clockwise seen from +y: +x -> -z, +z -> +x.
    expectVecNear(t.applyToPoint(Vec3(1, 0, 0)), Vec3(0, 0, -1));
    expectVecNear(t.applyToPoint(Vec3(0, 0, 1)), Vec3(1, 0, 0));
    expectVecNear(t.applyToPoint(Vec3(0, 2, 0)), Vec3(0, 2, 0));
    expectVecNear(t.applyToNormal(Vec3(1, 0, 0)), Vec3(0, 0, -1));
}

TEST(MeshTransform, AnyAxisFollowsTheRightHandRule) {
    // 120 degrees about (1, 1, 1) cycles the axes: x -> y -> z -> x.
    rt::MeshTransform t;
    t.rotateAxis = Vec3(1, 1, 1);
    t.rotateDegrees = 120;
    expectVecNear(t.applyToPoint(Vec3(1, 0, 0)), Vec3(0, 1, 0));
    expectVecNear(t.applyToPoint(Vec3(0, 1, 0)), Vec3(0, 0, 1));
}

TEST(MeshTransform, ScaleThenRotateThenTranslate) {
    rt::MeshTransform t;
    t.scale = Vec3(2, 1, 1);
    t.rotateAxis = Vec3(0, 1, 0);
    t.rotateDegrees = 90;
    t.translate = Vec3(0, 0, 5);
    // (1,0,0) -> scale (2,0,0) -> rotate (0,0,-2) -> translate (0,0,3).
    // Rotating first would give (0,0,4).
    expectVecNear(t.applyToPoint(Vec3(1, 0, 0)), Vec3(0, 0, 3));
    // Uniform scale 3 then translate (1, 2, 3), no rotation.
    rt::MeshTransform u;
    u.scale = Vec3(3);
    u.translate = Vec3(1, 2, 3);
    expectVecNear(u.applyToPoint(Vec3(1, 1, -1)), Vec3(4, 5, 0));
}

TEST(MeshTransform, NormalsUseTheInverseTranspose) {
    // The plane x + y = 1 has normal (1, 1, 0); scaled x2 along x it becomes
    // x/2 + y = 1 with normal (1/2, 1, 0): not the scaled normal (2, 1, 0).
    rt::MeshTransform t;
    t.scale = Vec3(2, 1, 1);
    Vec3 n = t.applyToNormal(Vec3(1, 1, 0));
    expectVecNear(n, normalize(Vec3(0.5f, 1, 0)));
    EXPECT_NEAR(length(n), 1.0, 1e-6);
    // It stays perpendicular to a transformed tangent of the plane.
    Vec3 tangent = t.applyToPoint(Vec3(1, 0, 0)) - t.applyToPoint(Vec3(0, 1, 0));
    EXPECT_NEAR(dot(n, tangent), 0.0, 1e-6);
}

TEST_F(ObjLoader, MirroringFlipsWindingSoNormalsStayOutward) {
    // A tetrahedron wound counter-clockwise seen from outside, with smooth
    // normals pointing out from its centre.
    std::string obj =
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
        "vn -1 -1 -1\nvn 1 0 0\nvn 0 1 0\nvn 0 0 1\n"
        "f 1//1 3//3 2//2\nf 1//1 2//2 4//4\nf 1//1 4//4 3//3\nf 2//2 3//3 4//4\n";
    for (Vec3 scale : {Vec3(1), Vec3(-1, 1, 1), Vec3(-2, -1, 1), Vec3(-1, -1, -3)}) {
        rt::ObjMesh mesh = rt::loadObj(write("tet.obj", obj));
        rt::MeshTransform t;
        t.scale = scale;
        t.rotateAxis = Vec3(1, 2, 3);
        t.rotateDegrees = 40;
        t.translate = Vec3(5, -1, 2);
        rt::transformMesh(&mesh, t);
        Vec3 centre(0);
        for (const Vec3 &p : mesh.positions) centre += p / 4;
        ASSERT_EQ(mesh.triangles.size(), 4u);
        for (const rt::ObjMesh::Triangle &tri : mesh.triangles) {
            Vec3 n = geometricNormal(mesh, tri);
            Vec3 faceCentre = (mesh.positions[tri.position[0]] + mesh.positions[tri.position[1]] +
                               mesh.positions[tri.position[2]]) / 3;
            EXPECT_GT(dot(n, faceCentre - centre), 0) << "scale " << scale.x << " " << scale.y << " " << scale.z;
            // Each corner's normal index still belongs to its position (v k uses vn k).
            for (int k = 0; k < 3; ++k) {
                EXPECT_EQ(tri.normal[k], int(tri.position[k]));
                EXPECT_GT(dot(mesh.normals[size_t(tri.normal[k])], mesh.positions[tri.position[k]] - centre), 0);
            }
        }
    }
}

// --- the shared example scene ----------------------------------------------

TEST_F(ObjLoader, SharedEmissiveLampLoads) {
    // tests/unit/ -> the project root -> its sibling `shared`.
#ifdef RT_TEST_SHARED_DIR
    fs::path shared = RT_TEST_SHARED_DIR;
#else
    fs::path shared = fs::absolute(fs::path(__FILE__)).parent_path().parent_path().parent_path().parent_path() / "shared";
#endif
    fs::path obj = shared / "scenes" / "pathtracing" / "emissive_lamp.obj";
    if (!fs::exists(obj)) GTEST_SKIP() << obj.string() << " not found";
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

TEST(TriangulatePolygon, RandomStarPolygonsInRandomPlanes) {
    // Star-shaped polygons (random radius per equally spaced angle) are
    // simple and mostly concave; embedded in random planes.
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> unit(0, 1);
    for (int trial = 0; trial < 200; ++trial) {
        size_t n = 3 + rng() % 40;
        std::vector<P2> flat;
        for (size_t i = 0; i < n; ++i) {
            double angle = 2 * 3.14159265358979 * double(i) / double(n);
            double r = 0.2 + unit(rng);
            flat.push_back({r * std::cos(angle), r * std::sin(angle)});
        }
        Vec3 e1 = normalize(Vec3(Float(unit(rng) - 0.5), Float(unit(rng) - 0.5), Float(unit(rng) - 0.5)));
        Vec3 helper = std::abs(e1.x) < 0.9f ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
        Vec3 e2 = normalize(cross(e1, helper));
        Vec3 origin(Float(100 * unit(rng)), Float(-50 * unit(rng)), 3);
        std::vector<Vec3> polygon;
        for (const P2 &p : flat) polygon.push_back(origin + e1 * Float(p.x) + e2 * Float(p.y));
        bool exact = false;
        std::vector<std::array<uint32_t, 3>> tris = rt::triangulatePolygon(polygon, &exact);
        EXPECT_TRUE(exact);
        ASSERT_EQ(tris.size(), n - 2) << "trial " << trial;
        double total = 0;
        for (const auto &t : tris) {
            std::vector<P2> tri = {flat[t[0]], flat[t[1]], flat[t[2]]};
            double area = signedArea(tri);
            EXPECT_GT(area, 0) << "trial " << trial;
            total += area;
            P2 centre{(tri[0].x + tri[1].x + tri[2].x) / 3, (tri[0].y + tri[1].y + tri[2].y) / 3};
            EXPECT_TRUE(inside(flat, centre)) << "trial " << trial;
        }
        EXPECT_NEAR(total, signedArea(flat), 1e-4 * signedArea(flat)) << "trial " << trial;
    }
}

TEST(TriangulatePolygon, CollinearCornersLeaveNoSlivers) {
    // A 2 x 1 rectangle with an extra corner in the middle of each long side.
    std::vector<Vec3> polygon = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(2, 0, 0), Vec3(2, 1, 0), Vec3(1, 1, 0), Vec3(0, 1, 0)};
    std::vector<std::array<uint32_t, 3>> tris = rt::triangulatePolygon(polygon);
    double total = 0;
    for (const auto &t : tris) {
        Vec3 n = cross(polygon[t[1]] - polygon[t[0]], polygon[t[2]] - polygon[t[0]]);
        EXPECT_GT(n.z, 1e-6);
        total += n.z / 2;
    }
    EXPECT_NEAR(total, 2.0, 1e-6);
}

TEST(TriangulatePolygon, TwistedQuadStillGivesTwoTriangles) {
    // A unit square whose corners go up and down by more than its size:
    // projected on its best-fit plane it crosses itself, so no ear exists,
    // but the surface must not get a hole.
    std::vector<Vec3> twisted = {Vec3(0, 0, 0.7f), Vec3(0, 1, 3), Vec3(1, 1, 0), Vec3(1, 0, 2.3f)};
    bool exact = true;
    std::vector<std::array<uint32_t, 3>> tris = rt::triangulatePolygon(twisted, &exact);
    EXPECT_FALSE(exact);
    EXPECT_EQ(tris.size(), 2u);
    // A convex quad is exact.
    std::vector<Vec3> square = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 1, 0)};
    EXPECT_EQ(rt::triangulatePolygon(square, &exact).size(), 2u);
    EXPECT_TRUE(exact);
}
