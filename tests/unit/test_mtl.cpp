// MTL files (SCENE_FORMAT.md, "MTL mapping for meshes"): usemtl groups,
// mtllib lines, how each MTL key maps onto a material field, mergeMaterial
// with the JSON material, and the errors and warnings of bad MTL lines.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "raytracer/io/obj_loader.h"
#include "raytracer/scene/material.h"
#include "obj_test_fixture.h"
#include "test_helpers.h"

using rt::Vec3;
using rt_test::contains;
using rt_test::expectVecNear;
using rt_test::gWarnings;
using rt_test::materialIndex;
using rt_test::ObjLoader;

namespace {

const rt::MtlMaterial *findMaterial(const rt::ObjMesh &mesh, const std::string &name) {
    for (const rt::MtlMaterial &m : mesh.materials)
        if (m.name == name) return &m;
    return nullptr;
}

}  // namespace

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

TEST_F(ObjLoader, MissingMtlNamesTheMtlAndTheMtllibLine) {
    std::string path = write("nomtl.obj", "v 0 0 0\nmtllib gone.mtl\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    std::string error = loadError(path);
    EXPECT_TRUE(contains(error, path + ":2:")) << error;
    EXPECT_TRUE(contains(error, (dir_ / "gone.mtl").string())) << error;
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
