// Whole renders: analytic pixels, the coursework references, our TestSuite,
// tone mapping, determinism across thread counts, and the CLI's failure rules.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "raytracer/core/error.h"
#include "raytracer/image/image.h"
#include "raytracer/image/image_compare.h"
#include "raytracer/io/scene_loader.h"
#include "raytracer/render/renderer.h"
#include "raytracer/render/tonemap.h"
#include "temp_dir_test.h"

namespace rt {
namespace {

namespace fs = std::filesystem;

const fs::path kSourceDir = RAYTRACER_SOURCE_DIR;
// The coursework scenes and their expected images, copied from ../shared (see
// the README there).
const fs::path kCourseworkDir = kSourceDir / "tests" / "references" / "coursework";

RgbImage toUnitImage(const Rgb8Image &image) {
    RgbImage out(image.width, image.height);
    for (size_t i = 0; i < image.pixels.size(); ++i) out.pixels[i] = float(image.pixels[i]) / 255.0f;
    return out;
}

// Renders a scene file as `raytracer SCENE SAMPLES` would, to 8 bits.
Rgb8Image renderFile(const fs::path &scenePath, int samples) {
    Scene scene = loadScene(scenePath.string());
    auto integrator = makeIntegrator(scene);
    RenderOptions options;
    options.samplesPerPixel = samples;
    RgbImage radiance = render(scene, *integrator, options, nullptr);
    return toDisplayImage(radiance, scene.settings, integrator->toneMapped());
}

Rgb8Image renderText(const std::string &text, int samples) {
    Scene scene = loadSceneFromString(text, "inline.json", ".");
    auto integrator = makeIntegrator(scene);
    RenderOptions options;
    options.samplesPerPixel = samples;
    RgbImage radiance = render(scene, *integrator, options, nullptr);
    return toDisplayImage(radiance, scene.settings, integrator->toneMapped());
}

int pixel(const Rgb8Image &image, int x, int y, int c) {
    return image.pixels[(size_t(y) * size_t(image.width) + size_t(x)) * 3 + size_t(c)];
}

// --- analytic scenes ---------------------------------------------------------

// A sphere of radius 1 at distance 3 seen through the image centre; the light
// sits at the camera, so at the centre pixel N = L = V = H = -z:
// value = kd*C*(ambient + I*1) + ks*specular*I*1.
TEST(AnalyticRender, PhongCentrePixelMatchesHandComputation) {
    const char *scene = R"({
      "rendermode": "phong",
      "camera": {"width": 21, "height": 21, "position": [0, 0, 0], "lookAt": [0, 0, 1],
                 "upVector": [0, 1, 0], "fov": 30},
      "scene": {"backgroundcolor": [0, 0, 0], "ambientlight": [0.1, 0.1, 0.1],
                "lightsources": [{"type": "pointlight", "position": [0, 0, 0], "intensity": [0.5, 0.5, 0.5]}],
                "shapes": [{"type": "sphere", "center": [0, 0, 3], "radius": 1,
                            "material": {"kd": 0.8, "ks": 0.2, "specularexponent": 10,
                                         "diffusecolor": [1, 0.5, 0.25], "specularcolor": [1, 1, 1]}}]}})";
    Rgb8Image image = renderText(scene, 1);
    // red: 0.8*1*(0.1 + 0.5) + 0.2*0.5 = 0.58; green: 0.8*0.5*0.6 + 0.1 = 0.34;
    // blue: 0.8*0.25*0.6 + 0.1 = 0.22; written as floor(255.999 v).
    EXPECT_EQ(pixel(image, 10, 10, 0), int(255.999 * 0.58));
    EXPECT_EQ(pixel(image, 10, 10, 1), int(255.999 * 0.34));
    EXPECT_EQ(pixel(image, 10, 10, 2), int(255.999 * 0.22));
    // Corner pixels miss: background.
    EXPECT_EQ(pixel(image, 0, 0, 0), 0);
}

// A point behind an opaque occluder is lit by the ambient term only.
TEST(AnalyticRender, ShadowLeavesOnlyAmbient) {
    const char *scene = R"({
      "camera": {"width": 9, "height": 9, "position": [0, 0, 0], "lookAt": [0, 0, 1],
                 "upVector": [0, 1, 0], "fov": 10},
      "scene": {"ambientlight": [0.2, 0.2, 0.2],
                "lightsources": [{"type": "pointlight", "position": [0, 0, -1], "intensity": [1, 1, 1]}],
                "shapes": [{"type": "triangle", "v0": [-5, -5, 4], "v1": [5, -5, 4], "v2": [0, 5, 4],
                            "material": {"kd": 1, "diffusecolor": [1, 1, 1]}},
                           {"type": "sphere", "center": [0, 0, -0.5], "radius": 0.1,
                            "material": {"kd": 1}}]}})";
    // The light at z = -1 is behind the camera; the small sphere at z = -0.5
    // (also behind the camera, so not seen) blocks the shadow ray from the
    // triangle's centre: only kd*C*ambient = 0.2 remains.
    Rgb8Image image = renderText(scene, 1);
    EXPECT_EQ(pixel(image, 4, 4, 0), int(255.999 * 0.2));
}

// Looking straight through a glass slab at normal incidence: the slab's two
// faces each pass 1 - F with F = ((n-1)/(n+1))^2 = 0.04; the reflections see
// a black background. Expected 0.96^2 * 1 (white wall, unlit, emission 1).
TEST(AnalyticRender, GlassSlabTransmitsFresnelFraction) {
    const char *scene = R"({
      "nbounces": 8,
      "camera": {"width": 5, "height": 5, "position": [0, 0, 0], "lookAt": [0, 0, 1],
                 "upVector": [0, 1, 0], "fov": 5},
      "scene": {"shapes": [
        {"type": "triangle", "v0": [-9, -9, 1], "v1": [0, 9, 1], "v2": [9, -9, 1],
         "material": {"kd": 0, "isrefractive": true, "refractiveindex": 1.5}},
        {"type": "triangle", "v0": [-9, -9, 1.5], "v1": [9, -9, 1.5], "v2": [0, 9, 1.5],
         "material": {"kd": 0, "isrefractive": true, "refractiveindex": 1.5}},
        {"type": "triangle", "v0": [-9, -9, 3], "v1": [9, -9, 3], "v2": [0, 9, 3],
         "material": {"kd": 0, "emission": [1, 1, 1]}}]}})";
    Rgb8Image image = renderText(scene, 1);
    // Front face wound to face the camera (-z), back face +z: the ray enters,
    // then leaves; F = 0.04 both ways at normal incidence. Light bouncing
    // twice inside adds (1-F)^2 F^2 ~ 0.0015.
    double expected = 0.96 * 0.96 + 0.96 * 0.96 * 0.04 * 0.04;
    EXPECT_NEAR(pixel(image, 2, 2, 0), 255.999 * expected, 1.0);
}

// Two facing mirrors (reflectivity r, emission E, no lights): the ray through
// the centre bounces between them at normal incidence. Each hit of depth d
// adds (1-r) E r^d; a ray of depth d is traced only while d <= nbounces, so
// the pixel is (1-r) E (1 + r + ... + r^N) = E (1 - r^(N+1)).
TEST(AnalyticRender, MirrorCorridorCountsBounces) {
    std::string scene = R"({
      "nbounces": NB,
      "camera": {"width": 3, "height": 3, "position": [0, 0, 0], "lookAt": [0, 0, 1],
                 "upVector": [0, 1, 0], "fov": 1},
      "scene": {"shapes": [
        {"type": "triangle", "v0": [-9, -9, 1], "v1": [9, -9, 1], "v2": [0, 9, 1],
         "material": {"kd": 0, "emission": [1, 1, 1], "isreflective": true, "reflectivity": 0.8}},
        {"type": "triangle", "v0": [-9, -9, -1], "v1": [9, -9, -1], "v2": [0, 9, -1],
         "material": {"kd": 0, "emission": [1, 1, 1], "isreflective": true, "reflectivity": 0.8}}]}})";
    for (int bounces : {0, 1, 3, 8}) {
        std::string text = scene;
        text.replace(text.find("NB"), 2, std::to_string(bounces));
        Rgb8Image image = renderText(text, 1);
        double expected = 1 - std::pow(0.8, bounces + 1);
        EXPECT_EQ(pixel(image, 1, 1, 0), int(255.999 * expected)) << "nbounces " << bounces;
    }
}

TEST(ToneMapping, CurvesMatchTheirFormulas) {
    EXPECT_FLOAT_EQ(toneMap(0.5f, ToneMapping::Linear), 0.5f);
    EXPECT_FLOAT_EQ(toneMap(1.0f, ToneMapping::Reinhard), 0.5f);
    EXPECT_NEAR(toneMap(1.0f, ToneMapping::Exponential), 1.0 - std::exp(-1.0), 1e-6);
    // Narkowicz ACES at 1: (2.51 + 0.03) / (2.43 + 0.59 + 0.14) = 0.80379.
    EXPECT_NEAR(toneMap(1.0f, ToneMapping::Aces), 2.54 / 3.16, 1e-5);
    RenderSettings s;
    s.gamma = 2;
    EXPECT_NEAR(applyGamma(0.25f, s), 0.5, 1e-6);
    s.srgb = true;
    EXPECT_NEAR(applyGamma(0.001f, s), 0.01292, 1e-6);
    EXPECT_NEAR(applyGamma(0.5f, s), 1.055 * std::pow(0.5, 1 / 2.4) - 0.055, 1e-6);
    EXPECT_EQ(quantize(1.0f), 255);
    EXPECT_EQ(quantize(0.5f), 127);  // floor(127.9995)
    EXPECT_EQ(quantize(2.0f), 255);
    EXPECT_EQ(quantize(-1.0f), 0);
}

// The film's bytes, four at a time or one by one, are quantize()'s: the
// ends of [0, 1], NaN, infinities, both zeros and values a hair off a level.
TEST(ToneMapping, DisplayBytesMatchQuantize) {
    const float nan = std::nanf(""), inf = HUGE_VALF;
    std::vector<float> values = {nan, -1.0f, -0.0f, 0.0f, 1e-30f, 0.5f, 1.0f, 2.0f, inf, -inf,
                                 1.0f / 255.999f, std::nextafter(1.0f / 255.999f, 0.0f), 0.999999f};
    for (int i = 0; i < 200; ++i) values.push_back(float(i) / 199.0f * 1.2f - 0.1f);
    for (float exposure : {1.0f, 0.7f, 3.0f}) {
        RenderSettings settings;
        settings.exposure = exposure;
        std::vector<uint8_t> bytes(values.size());
        DisplayMapping(settings, true).apply(values.data(), values.size(), bytes.data());
        for (size_t i = 0; i < values.size(); ++i)
            ASSERT_EQ(int(bytes[i]), int(quantize(exposure * values[i]))) << "value " << values[i] << " x " << exposure;
    }
}

// An integrator that returns NaN for every other sample of the left half of
// the image: those samples are dropped, counted, and add nothing.
class PoisonedIntegrator final : public Integrator {
public:
    Color radiance(const Scene &, const Ray &ray, SampleContext &context) const override {
        ++context.rays;
        bool left = ray.d.x < 0;
        bool poison = left && (context.rng().next() & 1);
        return poison ? Color(std::nan(""), 0, 0) : Color(1, 1, 1);
    }
};

TEST(RenderLoop, NaNSamplesAreDroppedAndCounted) {
    Scene scene = loadSceneFromString(R"({"camera": {"width": 8, "height": 4, "position": [0, 0, 0],
        "lookAt": [0, 0, 1], "upVector": [0, 1, 0], "fov": 40}, "scene": {"shapes": []}})", "nan.json", ".");
    PoisonedIntegrator integrator;
    RenderOptions options;
    options.samplesPerPixel = 64;
    options.threads = 3;
    RenderStatistics stats;
    RgbImage image = render(scene, integrator, options, &stats);
    EXPECT_GT(stats.badSamples, 0u);
    EXPECT_LT(stats.badSamples, 16u * 64u);  // about half of the left half's samples
    EXPECT_EQ(stats.rays, 8u * 4u * 64u);
    uint64_t dropped = 0;
    for (int y = 0; y < 4; ++y) {
        for (int x = 0; x < 8; ++x) {
            float v = image.at(x, y, 0);
            EXPECT_TRUE(std::isfinite(v));
            // Each pixel is the mean with dropped samples counting zero.
            dropped += uint64_t(std::lround((1.0f - v) * 64));
            if (x >= 4) {
                EXPECT_FLOAT_EQ(v, 1.0f);
            }
        }
    }
    EXPECT_EQ(dropped, stats.badSamples);
}

// Tracing the camera rays of a 4x2 block together must give each ray what
// tracing it alone gives, bit for bit: point and area lights, mirrors,
// glass, meshes and, in binary mode, plain hits.
TEST(RenderLoop, BatchedRaysMatchSingleRays) {
    for (const char *name : {"jsons/tabletop_phong.json", "jsons/area_light.json", "jsons/refraction.json",
                             "jsons/tabletop.json", "jsons/binary_shapes.json", "TestSuite/mirror_chain.json",
                             "jsons/pt_materials.json", "jsons/pt_subsurface.json", "jsons/pt_tabletop.json"}) {
        SCOPED_TRACE(name);
        Scene scene = loadScene((kSourceDir / name).string());
        auto integrator = makeIntegrator(scene);
        const Camera &camera = scene.camera;
        int compared = 0, hit = 0;
        for (int y = 0; y + 1 < camera.height(); y += 6) {
            for (int x = 0; x + 3 < camera.width(); x += 12) {
                Ray rays[kRayBatch];
                SampleContext batch[kRayBatch], single[kRayBatch];
                for (int k = 0; k < kRayBatch; ++k) {
                    rays[k] = camera.generateRay(Float(x + k % 4) + Float(0.5), Float(y + k / 4) + Float(0.5),
                                                 Vec2(Float(0.5), Float(0.5)));
                    batch[k] = single[k] = SampleContext(Rng(uint64_t(x * 7919 + y), uint64_t(k)));
                }
                // Lanes 2 and 5 left out of every other block.
                uint32_t active = (x / 12) % 2 ? 0xFFu : 0xDBu;
                Color values[kRayBatch];
                integrator->radianceBatch(scene, rays, active, batch, values);
                for (int k = 0; k < kRayBatch; ++k) {
                    if (!(active >> k & 1)) continue;
                    Color expected = integrator->radiance(scene, rays[k], single[k]);
                    ASSERT_EQ(values[k].x, expected.x) << "pixel " << x + k % 4 << "," << y + k / 4;
                    ASSERT_EQ(values[k].y, expected.y) << "pixel " << x + k % 4 << "," << y + k / 4;
                    ASSERT_EQ(values[k].z, expected.z) << "pixel " << x + k % 4 << "," << y + k / 4;
                    ASSERT_EQ(batch[k].rays, single[k].rays);
                    ++compared;
                    hit += !(expected == scene.settings.background);
                }
            }
        }
        EXPECT_GT(compared, 500);
        EXPECT_GT(hit, compared / 10);
    }
}

// A pinhole's blocks whose camera rays provably all miss are not traced: the
// image must be the one tracing every ray gives, bit for bit, and the blocks
// must really be skipped where the scenes leave background.
TEST(RenderLoop, SkippedMissingBlocksGiveTheSameImage) {
    const std::string coursework = (fs::path("tests") / "references" / "coursework").string();
    for (const std::string &name :
         {coursework + "/simple_phong.json", coursework + "/binary_primitives.json",
          std::string("TestSuite/mesh_tabletop.json"), std::string("TestSuite/mirror_chain.json"),
          std::string("TestSuite/opacity_and_filter.json"), std::string("TestSuite/refraction_spheres.json"),
          std::string("jsons/pt_materials.json"), std::string("tests/references/pathtracing/furnace.json")}) {
        SCOPED_TRACE(name);
        Scene scene = loadScene((kSourceDir / name).string());
        auto integrator = makeIntegrator(scene);
        const bool pathTraced = scene.settings.mode == RenderMode::PathTracing;
        for (int samples : {1, 3, 4}) {
            if (pathTraced && samples > 1) break;
            SCOPED_TRACE(samples);
            RenderOptions options;
            options.samplesPerPixel = samples;
            options.tileSize = 8 + samples;  // blocks cut by tile edges too
            RenderStatistics culled, traced;
            RgbImage fast = render(scene, *integrator, options, &culled);
            options.cullMissingBlocks = false;
            RgbImage slow = render(scene, *integrator, options, &traced);
            ASSERT_EQ(fast.pixels.size(), slow.pixels.size());
            size_t differing = 0;
            for (size_t i = 0; i < fast.pixels.size(); ++i) differing += fast.pixels[i] != slow.pixels[i];
            EXPECT_EQ(differing, 0u);
            EXPECT_EQ(culled.rays, traced.rays);
            EXPECT_EQ(traced.missedBlocks, 0u);
            const uint64_t blocks = uint64_t(scene.camera.width() / 4) * uint64_t(scene.camera.height() / 2);
            if (name.find("simple_phong") != std::string::npos ||
                name.find("binary_primitives") != std::string::npos) {
                // A third of these images, or more, is background (the
                // others see their mirrors, or meshes, almost everywhere).
                EXPECT_GT(culled.missedBlocks, blocks / 4);
            } else if (name.find("furnace") != std::string::npos) {
                // The sphere covers 37% of the image (its box 84%).
                EXPECT_GT(culled.missedBlocks, blocks / 2);
            }
        }
    }
}

// --- reference images ---------------------------------------------------------

void expectMatchesReference(const fs::path &scenePath, const fs::path &referencePath) {
    Rgb8Image rendered = renderFile(scenePath, 1);
    RgbImage reference = readImage(referencePath.string());
    CourseworkComparison result = compareCoursework(toUnitImage(rendered), reference);
    EXPECT_TRUE(result.pass) << scenePath << ": within 2/255 " << 100 * result.fractionWithinTolerance
                             << "%, outside 3x3 range " << 100 * result.fractionOutsideNeighbourhood << "%";
}

class CourseworkReference : public ::testing::TestWithParam<std::string> {};

TEST_P(CourseworkReference, MatchesAtOneSample) {
    // The PNGs hold the same pixels as ../shared's PPMs, at 1/50 of the size.
    fs::path scene = kCourseworkDir / (GetParam() + ".json");
    fs::path reference = kCourseworkDir / (GetParam() + ".png");
    ASSERT_TRUE(fs::exists(scene) && fs::exists(reference)) << scene << ", " << reference;
    expectMatchesReference(scene, reference);
}

INSTANTIATE_TEST_SUITE_P(Coursework, CourseworkReference,
                         ::testing::Values("binary_primitives", "scene", "simple_phong", "mirror_image"));

std::vector<std::string> testSuiteScenes() {
    std::vector<std::string> names;
    std::error_code ec;
    for (const auto &entry : fs::directory_iterator(kSourceDir / "TestSuite", ec)) {
        if (entry.path().extension() != ".json") continue;
        fs::path reference = entry.path();
        reference.replace_extension(".ppm");
        if (fs::exists(reference)) names.push_back(entry.path().stem().string());
    }
    std::sort(names.begin(), names.end());
    if (names.empty()) names.push_back("none");
    return names;
}

class TestSuiteReference : public ::testing::TestWithParam<std::string> {};

TEST_P(TestSuiteReference, MatchesCommittedReference) {
    fs::path scene = kSourceDir / "TestSuite" / (GetParam() + ".json");
    ASSERT_TRUE(fs::exists(scene)) << "TestSuite/ has no scene with a .ppm reference";
    fs::path reference = scene;
    reference.replace_extension(".ppm");
    expectMatchesReference(scene, reference);
}

INSTANTIATE_TEST_SUITE_P(TestSuite, TestSuiteReference, ::testing::ValuesIn(testSuiteScenes()));

// --- the binary: determinism and failure rules --------------------------------

struct RunResult {
    int status;
    std::string stderrText;
};

RunResult runBinary(const std::string &arguments) {
    fs::path errFile = fs::temp_directory_path() / ("rt_test_stderr_" + std::to_string(::getpid()));
    std::string command = std::string(RT_BINARY_PATH) + " " + arguments + " 2>" + errFile.string();
    int status = std::system(command.c_str());
    std::ifstream in(errFile);
    std::stringstream text;
    text << in.rdbuf();
    fs::remove(errFile);
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, text.str()};
}

class BinaryTest : public rt_test::TempDirTest {};

TEST_F(BinaryTest, OutputIsIdenticalForAnyThreadCount) {
    fs::path scene = kSourceDir / "jsons" / "area_light.json";
    ASSERT_TRUE(fs::exists(scene));
    fs::path one = dir_ / "one.ppm", three = dir_ / "three.ppm";
    ASSERT_EQ(runBinary(scene.string() + " 4 " + one.string() + " --threads 1 --quiet").status, 0);
    ASSERT_EQ(runBinary(scene.string() + " 4 " + three.string() + " --threads 3 --quiet").status, 0);
    std::string a = readBytes(one), b = readBytes(three);
    ASSERT_GT(a.size(), 1000u);
    EXPECT_TRUE(a == b) << "--threads 1 and --threads 3 differ";
    // A different seed gives a different (jittered) image.
    fs::path seeded = dir_ / "seeded.ppm";
    ASSERT_EQ(runBinary(scene.string() + " 4 " + seeded.string() + " --seed 7 --quiet").status, 0);
    EXPECT_FALSE(readBytes(seeded) == a);
}

TEST_F(BinaryTest, BadSceneFailsWithOneLineAndNoOutput) {
    fs::path scene = write("bad.json", R"({"camera": {"width": 4}, "scene": {"shapes": []}})");
    fs::path output = dir_ / "out.ppm";
    RunResult r = runBinary(scene.string() + " 1 " + output.string());
    EXPECT_NE(r.status, 0);
    EXPECT_EQ(r.stderrText, "raytracer: " + scene.string() + ": camera.height: missing required key\n");
    EXPECT_FALSE(fs::exists(output));
    // No temporary file is left in the folder either.
    size_t files = 0;
    for (const auto &entry : fs::directory_iterator(dir_)) files += entry.path() != scene;
    EXPECT_EQ(files, 0u);
}

TEST_F(BinaryTest, FailureNeverOverwritesAnExistingOutput) {
    fs::path output = write("keep.ppm", "precious");
    fs::path scene = write("bad.json", "{ not json");
    RunResult r = runBinary(scene.string() + " 1 " + output.string());
    EXPECT_NE(r.status, 0);
    EXPECT_EQ(readBytes(output), "precious");
}

TEST_F(BinaryTest, UnwritableOutputIsAnError) {
    fs::path scene = kSourceDir / "jsons" / "area_light.json";
    RunResult r = runBinary(scene.string() + " 1 " + (dir_ / "no" / "such" / "dir" / "x.png").string());
    EXPECT_NE(r.status, 0);
    EXPECT_NE(r.stderrText.find("cannot write output"), std::string::npos) << r.stderrText;
}

TEST_F(BinaryTest, BadCommandLinesAreErrors) {
    fs::path scene = kSourceDir / "jsons" / "area_light.json";
    EXPECT_NE(runBinary("").status, 0);
    EXPECT_NE(runBinary(scene.string() + " abc").status, 0);
    EXPECT_NE(runBinary(scene.string() + " 0").status, 0);
    EXPECT_NE(runBinary(scene.string() + " 1 out.jpg2").status, 0);
    EXPECT_NE(runBinary(scene.string() + " --threads").status, 0);
    EXPECT_NE(runBinary(scene.string() + " --bogus").status, 0);
    EXPECT_EQ(runBinary("--help").status, 0);
    EXPECT_EQ(runBinary("--version").status, 0);
}

TEST_F(BinaryTest, ExtensionPicksFormat) {
    fs::path scene = kSourceDir / "jsons" / "area_light.json";
    ASSERT_EQ(runBinary(scene.string() + " 1 " + (dir_ / "a").string() + " --quiet").status, 0);
    EXPECT_EQ(readBytes(dir_ / "a.ppm").substr(0, 2), "P6");
    ASSERT_EQ(runBinary(scene.string() + " 1 " + (dir_ / "b.ppm").string() + " --ascii --quiet").status, 0);
    EXPECT_EQ(readBytes(dir_ / "b.ppm").substr(0, 2), "P3");
    ASSERT_EQ(runBinary(scene.string() + " 1 " + (dir_ / "c.png").string() + " --quiet").status, 0);
    EXPECT_EQ(readBytes(dir_ / "c.png").substr(1, 3), "PNG");
    ASSERT_EQ(runBinary(scene.string() + " 1 " + (dir_ / "d.pfm").string() + " --quiet").status, 0);
    EXPECT_EQ(readBytes(dir_ / "d.pfm").substr(0, 2), "PF");
    // P3 and P6 hold the same pixels.
    RgbImage p6 = readImage((dir_ / "a.ppm").string()), p3 = readImage((dir_ / "b.ppm").string());
    EXPECT_EQ(p6.pixels, p3.pixels);
}

}  // namespace
}  // namespace rt
