// Meshes and textures through the whole pipeline: an OBJ scene must render
// like the same geometry written as JSON triangles, and textures must land
// where the spec's (u, v) convention puts them.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "raytracer/core/error.h"
#include "raytracer/image/image_compare.h"
#include "raytracer/io/scene_loader.h"
#include "raytracer/render/renderer.h"
#include "raytracer/render/tonemap.h"
#include "temp_dir_test.h"

namespace rt {
namespace {

namespace fs = std::filesystem;

class MeshSceneTest : public rt_test::TempDirTest {
protected:
    Scene load(const std::string &json) { return loadSceneFromString(json, "test.json", dir_.string()); }
    RgbImage render(const Scene &scene) {
        auto integrator = makeIntegrator(scene);
        RenderOptions options;
        RgbImage radiance = rt::render(scene, *integrator, options, nullptr);
        Rgb8Image bytes = toDisplayImage(radiance, scene.settings, integrator->toneMapped());
        RgbImage out(bytes.width, bytes.height);
        for (size_t i = 0; i < bytes.pixels.size(); ++i) out.pixels[i] = float(bytes.pixels[i]) / 255.0f;
        return out;
    }
};

const char *kCamera = R"("camera": {"width": 64, "height": 48, "position": [1.5, 1.2, -2.5], "lookAt": [0, 0.2, 0],
                                    "upVector": [0, 1, 0], "fov": 40})";
const char *kLights = R"("ambientlight": [0.1, 0.1, 0.1],
      "lightsources": [{"type": "pointlight", "position": [2, 3, -2], "intensity": [0.9, 0.9, 0.9]}])";

// A textured unit cube of quads written with negative indices, transformed
// (scale, rotate 30 degrees about +y, translate), against the same cube as
// JSON triangles whose vertices were transformed by hand.
TEST_F(MeshSceneTest, ObjCubeRendersLikeJsonTriangles) {
    // 2x2 texture: red, green / blue, white (top row first).
    write("tex.ppm", "P3 2 2 255\n255 0 0  0 255 0\n0 0 255  255 255 255\n");
    write("cube.mtl", "newmtl box\nKd 1 1 1\nmap_Kd tex.ppm\n");
    std::string obj = "mtllib cube.mtl\nusemtl box\n";
    // Faces of the cube [-0.5, 0.5]^3, counter-clockwise seen from outside.
    const float faces[6][4][3] = {
        {{-.5f, -.5f, .5f}, {.5f, -.5f, .5f}, {.5f, .5f, .5f}, {-.5f, .5f, .5f}},
        {{.5f, -.5f, -.5f}, {-.5f, -.5f, -.5f}, {-.5f, .5f, -.5f}, {.5f, .5f, -.5f}},
        {{.5f, -.5f, .5f}, {.5f, -.5f, -.5f}, {.5f, .5f, -.5f}, {.5f, .5f, .5f}},
        {{-.5f, -.5f, -.5f}, {-.5f, -.5f, .5f}, {-.5f, .5f, .5f}, {-.5f, .5f, -.5f}},
        {{-.5f, .5f, .5f}, {.5f, .5f, .5f}, {.5f, .5f, -.5f}, {-.5f, .5f, -.5f}},
        {{-.5f, -.5f, -.5f}, {.5f, -.5f, -.5f}, {.5f, -.5f, .5f}, {-.5f, -.5f, .5f}}};
    const float uvs[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    // The transform: scale 0.6, rotate 30 degrees about +y (right-hand rule:
    // x -> x cos + z sin, z -> -x sin + z cos), translate (0, 0.3, 0).
    const double c = std::cos(30.0 * M_PI / 180.0), s = std::sin(30.0 * M_PI / 180.0);
    auto place = [&](const float *p) {
        double x = 0.6 * p[0], y = 0.6 * p[1], z = 0.6 * p[2];
        return std::to_string(x * c + z * s) + ", " + std::to_string(y + 0.3) + ", " + std::to_string(-x * s + z * c);
    };
    std::string triangles;
    auto triangle = [&](int f, int a, int b, int d) {
        auto uv = [&](int k) { return "[" + std::to_string(uvs[k][0]) + ", " + std::to_string(uvs[k][1]) + "]"; };
        triangles += R"(, {"type": "triangle", "v0": [)" + place(faces[f][a]) + R"(], "v1": [)" + place(faces[f][b]) +
                     R"(], "v2": [)" + place(faces[f][d]) + R"(], "uv0": )" + uv(a) + R"(, "uv1": )" + uv(b) +
                     R"(, "uv2": )" + uv(d) + R"(, "material": {"texture": "tex.ppm"}})";
    };
    for (int f = 0; f < 6; ++f) {
        for (int k = 0; k < 4; ++k) {
            obj += "v " + std::to_string(faces[f][k][0]) + " " + std::to_string(faces[f][k][1]) + " " +
                   std::to_string(faces[f][k][2]) + "\n";
            obj += "vt " + std::to_string(uvs[k][0]) + " " + std::to_string(uvs[k][1]) + "\n";
        }
        obj += "f -4/-4 -3/-3 -2/-2 -1/-1\n";
        triangle(f, 0, 1, 2);
        triangle(f, 0, 2, 3);
    }
    write("cube.obj", obj);

    std::string floor = R"({"type": "sphere", "center": [0, -100, 0], "radius": 99.7, "material": {"diffusecolor": [0.5, 0.5, 0.5]}})";
    std::string meshScene = std::string("{") + kCamera + R"(, "scene": {)" + kLights + R"(, "shapes": [)" + floor +
                            R"(, {"type": "mesh", "filename": "cube.obj", "transform": {"scale": 0.6,
                               "rotate": [0, 1, 0, 30], "translate": [0, 0.3, 0]}}]}})";
    std::string jsonScene = std::string("{") + kCamera + R"(, "scene": {)" + kLights + R"(, "shapes": [)" + floor +
                            triangles + "]}}";
    Scene fromObj = load(meshScene);
    Scene fromJson = load(jsonScene);
    EXPECT_EQ(fromObj.triangles.size(), 12u);
    EXPECT_EQ(fromObj.textures.size(), 1u);
    RgbImage a = render(fromObj), b = render(fromJson);
    CourseworkComparison result = compareCoursework(a, b);
    EXPECT_TRUE(result.pass) << "within " << result.fractionWithinTolerance << " outside "
                             << result.fractionOutsideNeighbourhood;
    // The cube is really there: many pixels differ from a render without it.
    Scene empty = load(std::string("{") + kCamera + R"(, "scene": {)" + kLights + R"(, "shapes": [)" + floor + "]}}");
    EXPECT_FALSE(compareCoursework(a, render(empty)).pass);
}

// A triangle facing the camera, lit only by ambient light 1 with kd 1: the
// pixel is the texture colour. The centre pixel's ray hits barycentric
// point (u, v) = (1/3, 1/3) of a triangle with uv0..uv2 chosen so that the
// interpolated (s, t) = (0.25, 0.5): texel position x = 0.25*2 - 0.5 = 0,
// y = (1 - 0.5)*2 - 0.5 = 0.5: half-way between texel (0,0) red and (0,1)
// blue in column 0.
TEST_F(MeshSceneTest, TextureLookupFollowsTheSpecConvention) {
    write("tex.ppm", "P3 2 2 255\n255 0 0  0 255 0\n0 0 255  255 255 255\n");
    // Triangle centroid at (0, 0, 2): vertices (-1,-1,2), (1,-1,2), (0,2,2).
    // uv0 = (0, 0), uv1 = (0.75, 0), uv2 = (0, 1.5): centroid uv = (0.25, 0.5).
    std::string scene = R"({"camera": {"width": 3, "height": 3, "position": [0, 0, 0], "lookAt": [0, 0, 1],
        "upVector": [0, 1, 0], "fov": 1},
      "scene": {"ambientlight": [1, 1, 1], "shapes": [
        {"type": "triangle", "v0": [-1, -1, 2], "v1": [1, -1, 2], "v2": [0, 2, 2],
         "uv0": [0, 0], "uv1": [0.75, 0], "uv2": [0, 1.5], "material": {"kd": 1, "texture": "tex.ppm"}}]}})";
    RgbImage image = render(load(scene));
    // floor(255.999 * 0.5) = 127 for red and blue, 0 for green.
    EXPECT_FLOAT_EQ(image.at(1, 1, 0), 127 / 255.0f);
    EXPECT_FLOAT_EQ(image.at(1, 1, 1), 0.0f);
    EXPECT_FLOAT_EQ(image.at(1, 1, 2), 127 / 255.0f);
}

// Sphere (u, v) of the spec at the point the centre ray hits: the camera on
// -z looks at the sphere's -z pole: p = (0, 0, -1), u = 0.5 + atan2(-1, 0)
// / 2pi = 0.25, v = 0.5. With scaleU 2: s = 0.5 -> x = 0.5*2 - 0.5 = 0.5
// between columns 0 and 1 of row 0.5: the mean of all four texels.
TEST_F(MeshSceneTest, SphereTextureCoordinates) {
    write("tex.ppm", "P3 2 2 255\n255 0 0  0 255 0\n0 0 255  255 255 255\n");
    std::string scene = R"({"camera": {"width": 3, "height": 3, "position": [0, 0, -5], "lookAt": [0, 0, 0],
        "upVector": [0, 1, 0], "fov": 1},
      "scene": {"ambientlight": [1, 1, 1], "shapes": [
        {"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": {"texture": "tex.ppm", "scaleU": 2}}]}})";
    Scene loaded = load(scene);
    Hit hit;
    Ray ray{Vec3(0, 0, -5), Vec3(0, 0, 1)};
    ASSERT_TRUE(loaded.intersect(ray, kInfinity, &hit));
    Vec2 uv = loaded.textureCoordinates(loaded.interaction(ray, hit));
    EXPECT_NEAR(uv.x, 0.25, 1e-6);
    EXPECT_NEAR(uv.y, 0.5, 1e-6);
    RgbImage image = render(loaded);
    // Mean of (255,0,0), (0,255,0), (0,0,255), (255,255,255) = (127.5, 127.5, 127.5)/255.
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(image.at(1, 1, c) * 255.0f, 127.0f, 1.0f);
}

// Cylinder body and caps: the camera looks down -y onto the top cap centre
// (cap u = 0.5 + d.T/2r = 0.5, v = 0.5), and from the side at the body.
TEST_F(MeshSceneTest, CylinderTextureCoordinates) {
    write("tex.ppm", "P3 2 2 255\n255 0 0  0 255 0\n0 0 255  255 255 255\n");
    std::string scene = R"({"camera": {"width": 3, "height": 3, "position": [0, 5, 0], "lookAt": [0, 0, 0],
        "upVector": [0, 0, 1], "fov": 1},
      "scene": {"ambientlight": [1, 1, 1], "shapes": [
        {"type": "cylinder", "center": [0, 0, 0], "axis": [0, 1, 0], "radius": 1, "height": 2,
         "material": {"texture": "tex.ppm"}}]}})";
    Scene loaded = load(scene);
    Hit hit;
    Ray down{Vec3(0, 5, 0), Vec3(0, -1, 0)};
    ASSERT_TRUE(loaded.intersect(down, kInfinity, &hit));
    Vec2 cap = loaded.textureCoordinates(loaded.interaction(down, hit));
    EXPECT_NEAR(cap.x, 0.5, 1e-6);
    EXPECT_NEAR(cap.y, 0.5, 1e-6);
    // Axis +y: |A.y| > 0.9 so e = (1,0,0), T = normalize(e x A) = (0,0,1),
    // B = A x T = (1,0,0). A side ray along -x hits d = (1, 1, 0): body
    // u = 0.5 + atan2(d.B = 1, d.T = 0)/2pi = 0.75, v = (1 + 2)/4 = 0.75.
    Ray side{Vec3(5, 1, 0), Vec3(-1, 0, 0)};
    ASSERT_TRUE(loaded.intersect(side, kInfinity, &hit));
    Vec2 body = loaded.textureCoordinates(loaded.interaction(side, hit));
    EXPECT_NEAR(body.x, 0.75, 1e-5);
    EXPECT_NEAR(body.y, 0.75, 1e-5);
}

// What Blender's OBJ exporter writes: o/s statements, quads with v/vt/vn,
// two usemtl groups, MTL keys we do not use (Ka, Ps, Pc, Pcr, aniso,
// map_Bump with options) and a texture path with Windows separators.
TEST_F(MeshSceneTest, BlenderStyleExportLoads) {
    fs::create_directories(dir_ / "textures");
    write("textures/wood.ppm", "P3 1 1 255\n200 100 50\n");
    write("export.mtl",
          "# Blender 3.6.0 MTL File\nnewmtl Wood\nNs 250.0\nKa 1 1 1\nKd 0.8 0.8 0.8\nKs 0.5 0.5 0.5\nKe 0 0 0\n"
          "Ni 1.45\nd 1.0\nillum 2\nmap_Kd textures\\wood.ppm\nmap_Bump -bm 1.0 textures/normal.png\n\n"
          "newmtl Paint\nNs 250\nKd 0.1 0.3 0.8\nKs 0 0 0\nillum 2\nPr 0.5\nPm 0.0\nPs 0.0\nPc 0.0\nPcr 0.03\n"
          "aniso 0.0\nanisor 0.0\n");
    write("export.obj",
          "# Blender 3.6.0\nmtllib export.mtl\no Plane\nv -1 0 1\nv 1 0 1\nv -1 0 -1\nv 1 0 -1\nv 0 1 0\n"
          "vn 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\ns 0\nusemtl Wood\nf 1/1/1 2/2/1 4/3/1 3/4/1\n"
          "usemtl Paint\ns 1\nf 1/1/1 5/2/1 2/3/1\n");
    Scene scene = load(std::string("{") + kCamera + R"(, "scene": {"shapes": [{"type": "mesh", "filename": "export.obj",
        "material": {"ks": 0.2, "specularexponent": 7}}]}})");
    ASSERT_EQ(scene.triangles.size(), 3u);
    ASSERT_EQ(scene.textures.size(), 1u);
    const Material &wood = scene.materials[size_t(scene.triangleShading[0].material)];
    const Material &paint = scene.materials[size_t(scene.triangleShading[2].material)];
    EXPECT_EQ(wood.texture, 0);
    EXPECT_FLOAT_EQ(wood.ks, 1.0f);           // Ks non-zero -> ks = 1
    EXPECT_FLOAT_EQ(wood.specularColor.x, 0.5f);
    EXPECT_FLOAT_EQ(wood.specularExponent, 250.0f);
    EXPECT_NEAR(wood.refractiveIndex, 1.45, 1e-6);
    EXPECT_FALSE(wood.isRefractive);          // illum 2
    EXPECT_FLOAT_EQ(paint.ks, 0.0f);          // Ks 0 -> ks = 0
    EXPECT_NEAR(paint.roughness, 0.5, 1e-6);   // Pr
    // MTL numbers pass through tinyobjloader's floats: compare to float precision.
    EXPECT_NEAR(paint.diffuseColor.x, 0.1, 1e-6);
    EXPECT_NEAR(paint.diffuseColor.y, 0.3, 1e-6);
    EXPECT_NEAR(paint.diffuseColor.z, 0.8, 1e-6);
    EXPECT_EQ(paint.texture, -1);
}

TEST_F(MeshSceneTest, OneTextureFileIsLoadedOnce) {
    write("tex.ppm", "P3 1 1 255\n10 20 30\n");
    std::string shape = R"({"type": "sphere", "center": [0, 0, 3], "radius": 0.5, "material": {"texture": "tex.ppm"}})";
    std::string other = R"({"type": "sphere", "center": [1, 0, 3], "radius": 0.5, "material": {"texture": "./tex.ppm", "kd": 0.5}})";
    Scene scene = load(std::string("{") + kCamera + R"(, "scene": {"shapes": [)" + shape + "," + shape + "," + other + "]}}");
    EXPECT_EQ(scene.textures.size(), 1u);
    EXPECT_EQ(scene.materials.size(), 3u);
}

TEST_F(MeshSceneTest, MeshErrorsNameTheFileAndLine) {
    write("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n");
    std::string scene = std::string("{") + kCamera + R"(, "scene": {"shapes": [{"type": "mesh", "filename": "bad.obj"}]}})";
    try {
        load(scene);
        FAIL() << "no error";
    } catch (const InputError &e) {
        std::string message = e.what();
        EXPECT_NE(message.find("bad.obj:4"), std::string::npos) << message;
        EXPECT_NE(message.find("scene.shapes[0].filename"), std::string::npos) << message;
    }
    write("tex.obj", "mtllib tex.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    write("tex.mtl", "newmtl m\nmap_Kd missing_texture.png\n");
    scene = std::string("{") + kCamera + R"(, "scene": {"shapes": [{"type": "mesh", "filename": "tex.obj"}]}})";
    try {
        load(scene);
        FAIL() << "no error";
    } catch (const InputError &e) {
        EXPECT_NE(std::string(e.what()).find("missing_texture.png"), std::string::npos) << e.what();
    }
}

// A closed sphere mesh seen and lit from inside, against its winding
// normals. Shadow rays from a smooth mesh start at the point lifted along
// the shading normals (Hanika 2021), which lies on the winding normal's
// side: from there a ray toward a light on the other side hit the surface
// itself, and the smooth sphere came out black in both modes.
TEST_F(MeshSceneTest, SmoothMeshLitFromInsideIsNotSelfShadowed) {
    auto sphereObj = [](bool smooth) {
        const int rings = 12, segments = 24;
        std::string obj;
        for (int i = 0; i <= rings; ++i) {
            for (int j = 0; j < segments; ++j) {
                double theta = kPi * i / rings, phi = 2 * kPi * j / segments;
                std::string d = std::to_string(std::sin(theta) * std::cos(phi)) + " " + std::to_string(std::cos(theta)) +
                                " " + std::to_string(std::sin(theta) * std::sin(phi));
                obj += "v " + d + "\n";
                if (smooth) obj += "vn " + d + "\n";
            }
        }
        auto corner = [&](int i, int j) {
            std::string k = std::to_string(i * segments + j % segments + 1);
            return smooth ? k + "//" + k : k;
        };
        // Wound so that the winding normals point out.
        for (int i = 0; i < rings; ++i)
            for (int j = 0; j < segments; ++j)
                obj += "f " + corner(i, j) + " " + corner(i, j + 1) + " " + corner(i + 1, j + 1) + " " +
                       corner(i + 1, j) + "\n";
        return obj;
    };
    write("flat.obj", sphereObj(false));
    write("smooth.obj", sphereObj(true));
    for (const char *mode : {"phong", "pathtracing"}) {
        double mean[2] = {};
        for (int smooth = 0; smooth < 2; ++smooth) {
            Scene scene = load(std::string(R"({"rendermode": ")") + mode + R"(", "nbounces": 1,
                "camera": {"width": 24, "height": 24, "position": [0, 0, -0.3], "lookAt": [0, 0, 1], "upVector": [0, 1, 0], "fov": 60},
                "scene": {"backgroundcolor": [0, 0, 0], "ambientlight": [0, 0, 0],
                  "lightsources": [{"type": "pointlight", "position": [0, 0.3, 0], "intensity": [1, 1, 1]}],
                  "shapes": [{"type": "mesh", "filename": ")" +
                                     (smooth ? "smooth.obj" : "flat.obj") +
                                     R"(", "material": {"kd": 0.8, "ks": 0, "diffusecolor": [1, 1, 1]}}]}})");
            ASSERT_EQ(scene.triangleShading[0].hasVertexNormals, smooth == 1);
            for (const TriangleGeometry &t : scene.triangles)  // winding normals out (poles: degenerate)
                ASSERT_GE(dot(cross(t.e1, t.e2), t.v0 + (t.e1 + t.e2) / 3), -1e-6);
            auto integrator = makeIntegrator(scene);
            RenderOptions options;
            options.samplesPerPixel = 16;
            RgbImage image = rt::render(scene, *integrator, options, nullptr);
            for (float v : image.pixels) mean[smooth] += v;
            mean[smooth] /= double(image.pixels.size());
        }
        ASSERT_GT(mean[0], 0.05) << mode;
        // Only the shading normals differ (the mesh is fine enough for 1%).
        EXPECT_NEAR(mean[1] / mean[0], 1, 0.02) << mode << ": flat " << mean[0] << ", smooth " << mean[1];
    }
}

}  // namespace
}  // namespace rt
