// Loader errors: each class of mistake gives one message naming the JSON path.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "raytracer/core/error.h"
#include "raytracer/io/scene_loader.h"

namespace rt {
namespace {

std::vector<std::string> gWarnings;
void captureWarning(const std::string &message) { gWarnings.push_back(message); }

class SceneLoaderTest : public ::testing::Test {
protected:
    void SetUp() override {
        gWarnings.clear();
        setWarningSink(captureWarning);
    }
    void TearDown() override { setWarningSink(nullptr); }
};

const char *kMinimalScene = R"({
  "rendermode": "phong",
  "camera": {"type": "pinhole", "width": 8, "height": 6, "position": [0, 0, 0],
             "lookAt": [0, 0, 1], "upVector": [0, 1, 0], "fov": 45},
  "scene": {"backgroundcolor": [0.1, 0.2, 0.3],
            "lightsources": [{"type": "pointlight", "position": [0, 1, 0], "intensity": [1, 1, 1]}],
            "shapes": [{"type": "sphere", "center": [0, 0, 3], "radius": 0.5,
                        "material": {"kd": 0.9, "diffusecolor": [1, 0, 0]}}]}
})";

Scene load(const std::string &text) { return loadSceneFromString(text, "test.json", "."); }

std::string errorOf(const std::string &text) {
    try {
        load(text);
    } catch (const InputError &e) {
        return e.what();
    }
    return "<no error>";
}

std::string replaced(std::string text, const std::string &from, const std::string &to) {
    size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
    return text;
}

TEST_F(SceneLoaderTest, MinimalSceneLoadsWithItsValues) {
    Scene scene = load(kMinimalScene);
    ASSERT_EQ(scene.spheres.size(), 1u);
    EXPECT_FLOAT_EQ(scene.spheres[0].radius, 0.5f);
    EXPECT_EQ(scene.settings.mode, RenderMode::Phong);
    EXPECT_EQ(scene.settings.maxBounces, 8);  // default
    EXPECT_FLOAT_EQ(scene.settings.background.z, 0.3f);
    EXPECT_EQ(scene.settings.ambient, Color(0));  // default ambient is 0
    const Material &m = scene.materials[size_t(scene.spheres[0].material)];
    EXPECT_FLOAT_EQ(m.kd, 0.9f);
    EXPECT_FLOAT_EQ(m.ks, 0.0f);                // default
    EXPECT_FLOAT_EQ(m.specularExponent, 32.0f); // default
    EXPECT_EQ(m.diffuseColor, Color(1, 0, 0));
    EXPECT_TRUE(gWarnings.empty()) << gWarnings.front();
}

TEST_F(SceneLoaderTest, MissingKeyNamesItsPath) {
    std::string text = replaced(kMinimalScene, R"("radius": 0.5,)", "");
    EXPECT_EQ(errorOf(text), "test.json: scene.shapes[0].radius: missing required key");
    text = replaced(kMinimalScene, R"("fov": 45)", R"("exposure": 1)");
    EXPECT_EQ(errorOf(text), "test.json: camera.fov: missing required key");
}

TEST_F(SceneLoaderTest, WrongTypeNamesPathAndValue) {
    std::string text = replaced(kMinimalScene, R"("radius": 0.5)", R"("radius": "0.5")");
    EXPECT_EQ(errorOf(text), "test.json: scene.shapes[0].radius: expected a number, got string \"0.5\"");
    text = replaced(kMinimalScene, R"("center": [0, 0, 3])", R"("center": [0, 0])");
    EXPECT_EQ(errorOf(text), "test.json: scene.shapes[0].center: expected an array of 3 numbers, got an array of 2 values");
    text = replaced(kMinimalScene, R"("diffusecolor": [1, 0, 0])", R"("diffusecolor": [1, true, 0])");
    EXPECT_EQ(errorOf(text), "test.json: scene.shapes[0].material.diffusecolor[1]: expected a number, got boolean true");
    text = replaced(kMinimalScene, R"("width": 8)", R"("width": 8.5)");
    EXPECT_EQ(errorOf(text), "test.json: camera.width: expected an integer, got number 8.5");
}

TEST_F(SceneLoaderTest, OutOfRangeValuesAreErrors) {
    EXPECT_EQ(errorOf(replaced(kMinimalScene, R"("radius": 0.5)", R"("radius": -1)")),
              "test.json: scene.shapes[0].radius: expected a number in (0, 1e+19], got -1");
    EXPECT_NE(errorOf(replaced(kMinimalScene, R"("fov": 45)", R"("fov": 180)")).find("camera.fov"), std::string::npos);
    EXPECT_NE(errorOf(replaced(kMinimalScene, R"("width": 8)", R"("width": 0)")).find("camera.width"),
              std::string::npos);
    EXPECT_NE(errorOf(replaced(kMinimalScene, R"("kd": 0.9)", R"("kd": -0.1)")).find("material.kd"),
              std::string::npos);
    // 1e999 overflows a double: the parser reports where.
    std::string overflow = errorOf(replaced(kMinimalScene, R"("radius": 0.5)", R"("radius": 1e999)"));
    EXPECT_EQ(overflow.rfind("test.json:7:74: JSON error: number overflow", 0), 0u) << overflow;
    // 1e300 is a double but not a float (only a float build refuses it).
    if (sizeof(Float) == sizeof(float)) {
        EXPECT_NE(errorOf(replaced(kMinimalScene, R"("radius": 0.5)", R"("radius": 1e300)"))
                      .find("shapes[0].radius: expected a finite number"),
                  std::string::npos);
    }
    EXPECT_NE(errorOf(replaced(kMinimalScene, R"("lookAt": [0, 0, 1])", R"("lookAt": [0, 0, 0])")).find("camera.lookAt"),
              std::string::npos);
    EXPECT_NE(errorOf(replaced(kMinimalScene, R"("upVector": [0, 1, 0])", R"("upVector": [0, 0, 2])"))
                  .find("camera.upVector"),
              std::string::npos);
}

TEST_F(SceneLoaderTest, UnknownTypeListsKnownOnes) {
    std::string message = errorOf(replaced(kMinimalScene, R"("type": "sphere")", R"("type": "spheer")"));
    EXPECT_EQ(message, "test.json: scene.shapes[0].type: unknown type \"spheer\" (did you mean \"sphere\"?); "
                       "known: \"sphere\", \"cylinder\", \"triangle\", \"mesh\"");
    message = errorOf(replaced(kMinimalScene, R"("rendermode": "phong")", R"("rendermode": "raster")"));
    EXPECT_NE(message.find("rendermode: unknown rendermode \"raster\""), std::string::npos) << message;
    EXPECT_NE(message.find("\"pathtracing\""), std::string::npos) << message;
    message = errorOf(replaced(kMinimalScene, R"("type": "pointlight")", R"("type": "spotlight")"));
    EXPECT_NE(message.find("scene.lightsources[0].type"), std::string::npos) << message;
    EXPECT_NE(message.find("\"arealight\""), std::string::npos) << message;
}

TEST_F(SceneLoaderTest, UnknownKeyWarnsOnceWithSuggestion) {
    std::string text = replaced(kMinimalScene, R"("kd": 0.9,)", R"("kd": 0.9, "difusecolor": [1, 1, 1],)");
    Scene scene = load(text);
    ASSERT_EQ(gWarnings.size(), 1u);
    EXPECT_EQ(gWarnings[0], "test.json: scene.shapes[0].material.difusecolor: unknown key ignored "
                            "(did you mean \"diffusecolor\"?)");
    // The same key on a second shape is not reported again.
    gWarnings.clear();
    std::string shape = R"({"type": "sphere", "center": [0, 0, 3], "radius": 0.5, "colour": 1})";
    load(replaced(kMinimalScene, R"("shapes": [)", std::string(R"("shapes": [)") + shape + "," + shape + ","));
    ASSERT_EQ(gWarnings.size(), 2u);  // "colour" once, plus the default-material warning
    int colourWarnings = 0;
    for (const std::string &w : gWarnings) colourWarnings += w.find("colour") != std::string::npos;
    EXPECT_EQ(colourWarnings, 1);
}

TEST_F(SceneLoaderTest, MalformedJsonGivesLineAndColumn) {
    std::string text = "{\n  \"camera\": {\n    \"width\": 8,\n  }\n}";
    std::string message = errorOf(text);
    EXPECT_EQ(message.rfind("test.json:4:3: JSON syntax error:", 0), 0u) << message;
    EXPECT_EQ(errorOf("").rfind("test.json:1:1: JSON syntax error: the file is empty", 0), 0u) << errorOf("");
}

TEST_F(SceneLoaderTest, MissingSceneFileNamesIt) {
    try {
        loadScene("/nonexistent/folder/scene.json");
        FAIL() << "no error";
    } catch (const InputError &e) {
        EXPECT_EQ(std::string(e.what()).rfind("/nonexistent/folder/scene.json: cannot open scene file", 0), 0u)
            << e.what();
    }
}

TEST_F(SceneLoaderTest, MissingMeshAndTextureFilesAreErrors) {
    std::string mesh = R"({"type": "mesh", "filename": "no_such_mesh.obj"})";
    std::string message = errorOf(replaced(kMinimalScene, R"("shapes": [)", std::string(R"("shapes": [)") + mesh + ","));
    EXPECT_NE(message.find("scene.shapes[0].filename: file not found: \"no_such_mesh.obj\""), std::string::npos)
        << message;
    message = errorOf(replaced(kMinimalScene, R"("kd": 0.9,)", R"("kd": 0.9, "texture": "missing.png",)"));
    EXPECT_NE(message.find("scene.shapes[0].material.texture: file not found"), std::string::npos) << message;
}

TEST_F(SceneLoaderTest, CylinderAxisIsNormalisedAndHeightIsHalfLength) {
    std::string cylinder = R"({"type": "cylinder", "center": [0, 0, 3], "axis": [0, 2, 0], "radius": 0.25,
                                "height": 0.5, "material": {}})";
    Scene scene = load(replaced(kMinimalScene, R"("shapes": [)", std::string(R"("shapes": [)") + cylinder + ","));
    ASSERT_EQ(scene.cylinders.size(), 1u);
    EXPECT_EQ(scene.cylinders[0].axis, Vec3(0, 1, 0));
    EXPECT_FLOAT_EQ(scene.cylinders[0].halfHeight, 0.5f);
    EXPECT_NE(errorOf(replaced(kMinimalScene, R"("shapes": [)",
                               R"("shapes": [{"type": "cylinder", "center": [0,0,0], "axis": [0,0,0], "radius": 1, "height": 1},)"))
                  .find("scene.shapes[0].axis: must not be the zero vector"),
              std::string::npos);
}

TEST_F(SceneLoaderTest, DegenerateTriangleIsSkippedWithWarning) {
    std::string triangle = R"({"type": "triangle", "v0": [0, 0, 1], "v1": [1, 1, 1], "v2": [2, 2, 1], "material": {}})";
    Scene scene = load(replaced(kMinimalScene, R"("shapes": [)", std::string(R"("shapes": [)") + triangle + ","));
    EXPECT_EQ(scene.triangles.size(), 0u);
    ASSERT_EQ(gWarnings.size(), 1u);
    EXPECT_NE(gWarnings[0].find("scene.shapes[0]: degenerate triangle"), std::string::npos) << gWarnings[0];
}

TEST_F(SceneLoaderTest, DefaultMaterialWarnsOnceExceptInBinaryMode) {
    std::string shape = R"({"type": "sphere", "center": [0, 0, 3], "radius": 0.5})";
    std::string text = replaced(kMinimalScene, R"("shapes": [)", std::string(R"("shapes": [)") + shape + "," + shape + ",");
    load(text);
    EXPECT_EQ(gWarnings.size(), 1u);
    gWarnings.clear();
    load(replaced(text, R"("rendermode": "phong")", R"("rendermode": "binary")"));
    EXPECT_TRUE(gWarnings.empty());
}

TEST_F(SceneLoaderTest, ToneMappingAndGammaKeys) {
    Scene scene = load(replaced(kMinimalScene, R"("fov": 45)", R"("fov": 45, "tonemapping": "aces", "gamma": "srgb")"));
    EXPECT_EQ(scene.settings.toneMapping, ToneMapping::Aces);
    EXPECT_TRUE(scene.settings.srgb);
    scene = load(replaced(kMinimalScene, R"("fov": 45)", R"("fov": 45, "gamma": 2.2)"));
    EXPECT_FLOAT_EQ(scene.settings.gamma, 2.2f);
    EXPECT_NE(errorOf(replaced(kMinimalScene, R"("fov": 45)", R"("fov": 45, "gamma": "linear")")).find("camera.gamma"),
              std::string::npos);
    EXPECT_NE(errorOf(replaced(kMinimalScene, R"("fov": 45)", R"("fov": 45, "tonemapping": "filmic")"))
                  .find("camera.tonemapping: unknown tonemapping \"filmic\""),
              std::string::npos);
}

TEST_F(SceneLoaderTest, ShapesMustBeAnArray) {
    EXPECT_EQ(errorOf(replaced(kMinimalScene, R"("shapes": [)", R"("shapes": 3, "x": [)")),
              "test.json: scene.shapes: expected an array, got number 3");
}

}  // namespace
}  // namespace rt
