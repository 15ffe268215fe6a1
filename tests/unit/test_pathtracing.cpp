// The path tracer against Mitsuba 3 references (tests/references/pathtracing,
// copied from ../shared/references plus our own scenes), with the three pass
// thresholds of its README read from its manifest.json, plus the analytic
// furnace and BSDF checks.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "raytracer/image/image_compare.h"
#include "raytracer/io/scene_loader.h"
#include "raytracer/render/bsdf.h"
#include "raytracer/render/renderer.h"

namespace rt {
namespace {

namespace fs = std::filesystem;

// Scenes, reference PFMs and manifest.json, committed with the tests (see the
// README there for where each file came from).
const fs::path kReferences = fs::path(RAYTRACER_SOURCE_DIR) / "tests" / "references" / "pathtracing";

RgbImage renderScene(const Scene &scene, int spp, uint64_t seed = 0) {
    auto integrator = makeIntegrator(scene);
    RenderOptions options;
    options.samplesPerPixel = spp;
    options.seed = seed;
    return render(scene, *integrator, options, nullptr);
}

RgbImage renderScene(const fs::path &scene, int spp) { return renderScene(loadScene(scene.string()), spp, 1); }

class MitsubaReference : public ::testing::TestWithParam<std::string> {};

// 256 spp: the README's stronger test (block-8 and mean checks bite there).
TEST_P(MitsubaReference, ConvergesAt256Samples) {
    fs::path manifestPath = kReferences / "manifest.json";
    ASSERT_TRUE(fs::exists(manifestPath)) << manifestPath;
    nlohmann::json manifest = nlohmann::json::parse(std::ifstream(manifestPath));
    const nlohmann::json &entry = manifest["scenes"][GetParam()];
    ASSERT_TRUE(entry.is_object()) << GetParam() << " not in manifest.json";
    RgbImage test = renderScene(kReferences / entry["scene"].get<std::string>(), 256);
    RgbImage reference = readImage((kReferences / entry["reference"].get<std::string>()).string());
    ConvergenceComparison c = compareConvergence(test, reference, 8);
    const nlohmann::json &limits = entry["thresholds_256spp"];
    EXPECT_LE(c.relMSE, limits["relmse_max"].get<double>()) << GetParam();
    EXPECT_LE(c.blockRelMSE, limits["relmse_block8_max"].get<double>()) << GetParam();
    EXPECT_LE(c.meanError, limits["mean_ratio_err_max"].get<double>()) << GetParam();
}

INSTANTIATE_TEST_SUITE_P(PathTracing, MitsubaReference,
                         ::testing::Values("furnace", "cornell_diffuse", "cornell_nbounces2", "cornell_specular",
                                           "roughness_sweep", "pointlight_falloff", "emissive_mesh", "thinlens"));

// Our own reference scenes (tests/references/make_scenes.py): a room lit
// only by emissive spheres, many small lights (48 spheres, a bulb in a
// lampshade and an arealight), a desk lamp of 80 emissive triangles in a
// shade with three arealights (the coursework's final scene rebuilt), rough
// glass, and a rough-glass furnace.
INSTANTIATE_TEST_SUITE_P(OurScenes, MitsubaReference,
                         ::testing::Values("emissive_spheres", "many_lights", "lamp_room", "rough_glass",
                                           "rough_glass_furnace"));

// An arealight is a one-sided, black, emitting parallelogram
// (SCENE_FORMAT.md), so cornell_diffuse with its light rebuilt as two
// emissive triangles is the same picture: it must meet cornell_diffuse's
// own reference and thresholds. The triangles take the other light
// samplers (the light BVH's choice between two lights, spherical triangles
// near the light, area sampling farther away).
TEST(EmissiveTriangles, MatchTheArealightsReference) {
    nlohmann::json manifest = nlohmann::json::parse(std::ifstream(kReferences / "manifest.json"));
    const nlohmann::json &entry = manifest["scenes"]["cornell_diffuse"];
    nlohmann::json scene = nlohmann::json::parse(std::ifstream(kReferences / "cornell_diffuse.json"));
    const nlohmann::json light = scene["scene"]["lightsources"].at(0);
    ASSERT_EQ(light["type"], "arealight");
    auto corner = [&](double su, double sv) {
        nlohmann::json p = nlohmann::json::array();
        for (int a = 0; a < 3; ++a)
            p.push_back(light["position"][a].get<double>() + su * light["u"][a].get<double>() +
                        sv * light["v"][a].get<double>());
        return p;
    };
    nlohmann::json material = {{"kd", 0}, {"ks", 0}, {"diffusecolor", {0, 0, 0}}, {"emission", light["intensity"]}};
    // Winding (corner 0, +u, +u+v) keeps the geometric normal along u x v,
    // the side the arealight emits from.
    nlohmann::json c0 = corner(-1, -1), c1 = corner(1, -1), c2 = corner(1, 1), c3 = corner(-1, 1);
    scene["scene"]["lightsources"] = nlohmann::json::array();
    auto triangle = [&](const nlohmann::json &a, const nlohmann::json &b, const nlohmann::json &c) {
        return nlohmann::json{{"type", "triangle"}, {"v0", a}, {"v1", b}, {"v2", c}, {"material", material}};
    };
    scene["scene"]["shapes"].push_back(triangle(c0, c1, c2));
    scene["scene"]["shapes"].push_back(triangle(c0, c2, c3));
    Scene loaded = loadSceneFromString(scene.dump(), "cornell_triangles.json", kReferences.string());
    RgbImage test = renderScene(loaded, 256, 1);
    RgbImage reference = readImage((kReferences / entry["reference"].get<std::string>()).string());
    ConvergenceComparison c = compareConvergence(test, reference, 8);
    const nlohmann::json &limits = entry["thresholds_256spp"];
    EXPECT_LE(c.relMSE, limits["relmse_max"].get<double>());
    EXPECT_LE(c.blockRelMSE, limits["relmse_block8_max"].get<double>());
    EXPECT_LE(c.meanError, limits["mean_ratio_err_max"].get<double>());
}

// White furnace, analytic (no reference image): a diffuse sphere of albedo 0.8
// under a uniform white environment is exactly 0.8 everywhere; the background 1.
TEST(PathTracing, FurnaceIsAnalytic) {
    Scene scene = loadSceneFromString(R"({"rendermode": "pathtracing", "nbounces": 50,
      "camera": {"width": 16, "height": 16, "position": [0, 0, -3], "lookAt": [0, 0, 0], "upVector": [0, 1, 0], "fov": 40},
      "scene": {"backgroundcolor": [1, 1, 1], "shapes": [
        {"type": "sphere", "center": [0, 0, 0], "radius": 0.8, "material": {"kd": 1, "ks": 0, "diffusecolor": [0.8, 0.8, 0.8]}}]}})",
                                      "furnace.json", ".");
    RgbImage image = renderScene(scene, 64);
    // Centre pixels see the sphere, corners the background. With RR the
    // estimate is noisy: 64 samples of a value in [0, ~1.25] -> ~2% error.
    double sphere = 0;
    for (int y = 6; y < 10; ++y)
        for (int x = 6; x < 10; ++x) sphere += image.at(x, y, 1);
    EXPECT_NEAR(sphere / 16, 0.8, 0.02);
    EXPECT_FLOAT_EQ(image.at(0, 0, 0), 1.0f);
}

// The rough lobe's sample() must agree with eval()/pdf(): the sample weight
// is eval/pdf, a Monte Carlo estimate of the integral of pdf over the sphere
// equals the acceptance rate, and the albedo is at most 1.
TEST(PathTracing, RoughBsdfSamplingMatchesPdfAndConservesEnergy) {
    for (Float roughness : {Float(0.1), Float(0.4), Float(0.9)}) {
        for (Float metallic : {Float(0), Float(1)}) {
            Material m;
            m.kd = Float(0.6);
            m.ks = Float(0.4);
            m.roughness = roughness;
            m.metallic = metallic;
            Vec3 n(0, 0, 1);
            Vec3 wo = normalize(Vec3(0.5f, 0.2f, 0.8f));
            SurfaceBsdf bsdf(m, Color(0.9f, 0.7f, 0.5f), n, wo, true);
            Rng rng(7, 3);
            double albedo = 0, pdfIntegral = 0, accepted = 0;
            const int count = 200000;
            for (int i = 0; i < count; ++i) {
                BsdfSample s;
                if (bsdf.sample(rng.uniform(), rng.uniform(), rng.uniform(), &s)) {
                    albedo += s.weight.y;
                    accepted += 1;
                    Color f = bsdf.eval(s.wi);
                    EXPECT_NEAR(f.y / bsdf.pdf(s.wi), s.weight.y, 1e-3 * (1 + s.weight.y));
                }
                // Uniform sphere direction: integral of pdf = 4 pi E[pdf].
                Float z = 1 - 2 * rng.uniform(), phi = 2 * kPi * rng.uniform();
                Float r = std::sqrt(std::max(Float(0), 1 - z * z));
                pdfIntegral += bsdf.pdf(Vec3(r * std::cos(phi), r * std::sin(phi), z)) * 4 * kPi;
            }
            EXPECT_LE(albedo / count, 1.0) << "roughness " << roughness << " metallic " << metallic;
            EXPECT_GT(albedo / count, 0.2);
            // Microfacet samples that reflect below the surface are rejected:
            // the density over the sphere integrates to the fraction of
            // sample() calls that return a direction.
            EXPECT_NEAR(pdfIntegral / count, accepted / count, 0.03) << "roughness " << roughness << " metallic " << metallic;
        }
    }
}

// Subsurface random walk, index-matched boundary (IOR 1: no Fresnel):
// (a) a purely absorbing sphere seen through its centre transmits
//     exp(-sigma_a * 2r) of the white background;
// (b) a purely scattering sphere (albedo 1) in a white furnace is white:
//     every path leaves it eventually.
RgbImage renderMedium(const std::string &sigmaA, const std::string &sigmaS, int spp) {
    Scene scene = loadSceneFromString(R"({"rendermode": "pathtracing", "nbounces": 400,
      "camera": {"width": 9, "height": 9, "position": [0, 0, -4], "lookAt": [0, 0, 0], "upVector": [0, 1, 0], "fov": 2},
      "scene": {"backgroundcolor": [1, 1, 1], "shapes": [
        {"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": {"kd": 0, "refractiveindex": 1,
          "sigma_a": )" + sigmaA + R"(, "sigma_s": )" + sigmaS + R"(, "g": 0.3}}]}})",
                                      "medium.json", ".");
    return renderScene(scene, spp);
}

// Mean of the 3x3 pixels around the centre (all see the sphere's middle).
Color centreMean(const RgbImage &image) {
    Color mean(0);
    for (int y = 3; y < 6; ++y)
        for (int x = 3; x < 6; ++x)
            for (int c = 0; c < 3; ++c) mean[c] += image.at(x, y, c) / 9;
    return mean;
}

// Free-flight sampling makes each path pass or not: with 9 x 4096 paths the
// standard error is about 0.002, so 0.01 is five of them.
TEST(PathTracing, AbsorbingMediumFollowsBeerLambert) {
    Color mean = centreMean(renderMedium("[1, 0.5, 0.25]", "1e-5", 4096));
    EXPECT_NEAR(mean.x, std::exp(-2.0), 0.01);
    EXPECT_NEAR(mean.y, std::exp(-1.0), 0.01);
    EXPECT_NEAR(mean.z, std::exp(-0.5), 0.01);
}

TEST(PathTracing, ScatteringMediumConservesEnergy) {
    Color mean = centreMean(renderMedium("0", "[2, 1, 0.5]", 4096));
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(mean[c], 1.0, 0.03) << "channel " << c;
    // With absorption the sphere must be darker than the background.
    Color absorbing = centreMean(renderMedium("0.5", "[2, 1, 0.5]", 1024));
    for (int c = 0; c < 3; ++c) EXPECT_LT(absorbing[c], 0.9) << "channel " << c;
}

TEST(PathTracing, GgxDistributionIsNormalised) {
    // integral of D(h) cos(theta_h) over the hemisphere = 1.
    for (Float alpha : {Float(0.05), Float(0.3), Float(0.8)}) {
        double sum = 0;
        const int steps = 200000;
        for (int i = 0; i < steps; ++i) {
            double cosTheta = (i + 0.5) / steps;
            sum += ggx::distribution(Float(cosTheta), alpha) * cosTheta * 2 * M_PI / steps;
        }
        EXPECT_NEAR(sum, 1.0, 2e-3) << alpha;
    }
    EXPECT_FLOAT_EQ(ggx::smithG1(1.0f, 0.5f), 1.0f);
    EXPECT_LT(ggx::smithG1(0.1f, 0.5f), 1.0f);
}

// A floor lit by an area light through a black veil of opacity 0.6 receives
// 0.4 of the unveiled light, whatever nbounces, and seen through the veil it
// is 0.4 x 0.4 = 0.16 as bright. A pass-through used to start a new MIS
// vertex, so a BSDF path floor -> veil -> light took full weight on top of
// the floor's light sample through the veil: 1.55x too bright at nbounces
// >= 2 (found by the Blender round trip against Cycles, issue 10). It also
// used to count as a bounce: at nbounces 1 the floor's light sample through
// the veil kept its MIS weight while the BSDF paths it was weighed against
// were cut at the veil (0.255 instead of 0.4 under a 6 m light), and the
// floor seen through the veil had no bounce left for its light sample (0).
// Two veils: 0.16 and 0.0256 (MIS across two passes).
TEST(PathTracing, PartialOpacityPassesLightOnceAndIsNoBounce) {
    // veils black veils of opacity 0.6, at heights 1 and 1.2.
    auto floorMean = [](int veils, int bounces, double lightHalfSize, double cameraHeight) {
        std::string veil;
        for (int k = 0; k < veils; ++k) {
            std::string y = k == 0 ? "1" : "1.2";
            veil += R"(,
          {"type": "triangle", "v0": [-4, Y, -4], "v1": [4, Y, 4], "v2": [4, Y, -4], "material": {"kd": 1, "diffusecolor": [0, 0, 0], "opacity": 0.6}},
          {"type": "triangle", "v0": [-4, Y, -4], "v1": [-4, Y, 4], "v2": [4, Y, 4], "material": {"kd": 1, "diffusecolor": [0, 0, 0], "opacity": 0.6}})";
            for (size_t at; (at = veil.find('Y')) != std::string::npos;) veil.replace(at, 1, y);
        }
        std::string half = std::to_string(lightHalfSize), height = std::to_string(cameraHeight);
        Scene scene = loadSceneFromString(
            R"({"rendermode": "pathtracing", "nbounces": )" + std::to_string(bounces) + R"(,
          "camera": {"width": 24, "height": 24, "position": [0, )" + height + R"(, -0.01], "lookAt": [0, 0, 0], "upVector": [0, 0, 1], "fov": 60},
          "scene": {"backgroundcolor": [0, 0, 0],
            "lightsources": [{"type": "arealight", "position": [0, 2, 0], "u": [)" + half + R"(, 0, 0], "v": [0, 0, )" + half + R"(], "intensity": [4, 4, 4]}],
            "shapes": [
          {"type": "triangle", "v0": [-4, 0, -4], "v1": [4, 0, 4], "v2": [4, 0, -4], "material": {"kd": 1, "diffusecolor": [0.5, 0.5, 0.5]}},
          {"type": "triangle", "v0": [-4, 0, -4], "v1": [-4, 0, 4], "v2": [4, 0, 4], "material": {"kd": 1, "diffusecolor": [0.5, 0.5, 0.5]}})" +
                veil + "]}}",
            "veil.json", ".");
        RgbImage image = renderScene(scene, 256);
        double sum = 0;
        for (float v : image.pixels) sum += v;
        return sum / double(image.pixels.size());
    };
    for (double lightHalfSize : {0.5, 3.0}) {
        // The camera under the veils, then above them looking through.
        for (double cameraHeight : {0.6, 1.5}) {
            const double open = floorMean(0, 8, lightHalfSize, cameraHeight);
            ASSERT_GT(open, 0.05);
            for (int veils : {1, 2}) {
                // 0.4 per veil crossed by the light, and again by the view.
                const double expected = std::pow(0.4, cameraHeight < 1 ? veils : 2 * veils);
                for (int bounces : {1, 2, 8})
                    EXPECT_NEAR(floorMean(veils, bounces, lightHalfSize, cameraHeight) / open, expected,
                                0.03 * expected)
                        << veils << " veils, nbounces " << bounces << ", light " << 2 * lightHalfSize
                        << " m, camera " << (cameraHeight < 1 ? "under" : "above") << " them";
            }
        }
    }
}

// An index-matched (refractiveindex 1) absorbing sphere lets the same light
// through whatever its opacity: the opaque part refracts straight on, the
// rest passes straight on, and both then cross the medium. So the floor in
// its shadow must be as bright at opacity 0.5 as at opacity 1, where only
// BSDF paths through it can reach the light. Light samples through the
// sphere used to skip the medium's absorption (exp(-sigma_t d)) while the
// BSDF paths they are weighed against paid it: the shadow came out bright.
TEST(PathTracing, PartlyOpaqueSubsurfaceAbsorbsLightSamplesToo) {
    auto shadowMean = [](double opacity) {
        Scene scene = loadSceneFromString(
            R"({"rendermode": "pathtracing", "nbounces": 8,
          "camera": {"width": 16, "height": 16, "position": [0, 0.5, -0.01], "lookAt": [0, 0, 0], "upVector": [0, 0, 1], "fov": 40},
          "scene": {"backgroundcolor": [0, 0, 0],
            "lightsources": [{"type": "arealight", "position": [0, 3, 0], "u": [0.6, 0, 0], "v": [0, 0, 0.6], "intensity": [4, 4, 4]}],
            "shapes": [
          {"type": "triangle", "v0": [-4, 0, -4], "v1": [4, 0, 4], "v2": [4, 0, -4], "material": {"kd": 1, "diffusecolor": [0.5, 0.5, 0.5]}},
          {"type": "triangle", "v0": [-4, 0, -4], "v1": [-4, 0, 4], "v2": [4, 0, 4], "material": {"kd": 1, "diffusecolor": [0.5, 0.5, 0.5]}},
          {"type": "sphere", "center": [0, 1.5, 0], "radius": 0.7, "material": {"refractiveindex": 1, "sigma_a": 1, "sigma_s": 0.001, "opacity": )" +
                std::to_string(opacity) + R"(}}]}})",
            "absorber.json", ".");
        RgbImage image = renderScene(scene, 1024);
        double sum = 0;
        for (float v : image.pixels) sum += v;
        return sum / double(image.pixels.size());
    };
    const double solid = shadowMean(1), partly = shadowMean(0.5);
    EXPECT_NEAR(partly / solid, 1.0, 0.03) << "opacity 1: " << solid << ", opacity 0.5: " << partly;
    // The direct light alone, integrated numerically over the pixels' floor
    // and the light (2M point pairs, each attenuated by exp(-chord)):
    // 0.02617 (the open floor's is about 0.1).
    EXPECT_NEAR(solid, 0.02617, 0.03 * 0.02617);
    EXPECT_NEAR(partly, 0.02617, 0.03 * 0.02617);
}

// A light sample from a point of a rough subsurface material's surface
// that refracts inward crosses its medium from the start: the shadow ray
// begins inside it. It used to pass unabsorbed, so a sphere whose medium
// absorbs all light (exp(-50 d)) glowed with a light inside it (0.26 at its
// centre) or, at opacity 0.5, with one hidden behind it (0.38); and in a
// furnace its light-sampled box gave 6% more than the same box as a
// background, which only BSDF paths reach. The same holds for light samples
// from a surface inside the medium.
TEST(PathTracing, LightSamplesIntoASubsurfaceSurfaceCrossItsMedium) {
    auto centreMean = [](const std::string &sphereMedium, const std::string &lights, const std::string &background,
                         const std::string &opacity = "0.5") {
        Scene scene = loadSceneFromString(
            R"({"rendermode": "pathtracing", "nbounces": 8,
          "camera": {"width": 16, "height": 16, "position": [0, 0, -3], "lookAt": [0, 0, 0], "upVector": [0, 1, 0], "fov": 30},
          "scene": {"backgroundcolor": )" + background + R"(, "shapes": [
          {"type": "sphere", "center": [0, 0, 0], "radius": 0.6, "material": {"refractiveindex": 1.5, "roughness": 0.3, )" +
                sphereMedium + R"(, "opacity": )" + opacity + "}}" + lights + "]}}",
            "subsurface.json", ".");
        RgbImage image = renderScene(scene, 1024);
        double sum = 0;
        int count = 0;
        for (int y = 6; y < 10; ++y)
            for (int x = 6; x < 10; ++x)
                for (int c = 0; c < 3; ++c, ++count) sum += image.pixels[size_t((y * image.width + x) * 3 + c)];
        return sum / count;
    };
    // Only the light behind the sphere, which nothing crosses the medium to reach.
    const std::string behind =
        R"(, {"type": "sphere", "center": [0, 0, 2], "radius": 0.3, "material": {"kd": 0, "emission": [10, 10, 10]}})";
    EXPECT_LT(centreMean(R"("sigma_a": 50, "sigma_s": 0.001)", behind, "[0, 0, 0]"), 1e-4);
    // A bulb inside an opaque one (no surface of the scene is translucent).
    const std::string inside =
        R"(, {"type": "sphere", "center": [0, 0, 0], "radius": 0.3, "material": {"kd": 0, "emission": [10, 10, 10]}})";
    EXPECT_LT(centreMean(R"("sigma_a": 50, "sigma_s": 0.001)", inside, "[0, 0, 0]", "1"), 1e-4);

    // A closed box of emissive triangles facing in, radiance 1, against a
    // background of radiance 1 and no lights: the same light field.
    std::string box;
    const Float h = 5;
    for (int axis = 0; axis < 3; ++axis) {
        for (Float side : {-h, h}) {
            int a = (axis + 1) % 3, b = (axis + 2) % 3;
            auto corner = [&](Float u, Float v) {
                Vec3 p;
                p[axis] = side;
                p[a] = u;
                p[b] = v;
                return "[" + std::to_string(p.x) + ", " + std::to_string(p.y) + ", " + std::to_string(p.z) + "]";
            };
            // Counter-clockwise seen from inside.
            std::string q[4] = {corner(-h, -h), corner(h, -h), corner(h, h), corner(-h, h)};
            if (side > 0) std::swap(q[1], q[3]);
            for (int t = 0; t < 2; ++t)
                box += R"(, {"type": "triangle", "v0": )" + q[0] + R"(, "v1": )" + q[1 + t] + R"(, "v2": )" + q[2 + t] +
                       R"(, "material": {"kd": 0, "emission": [1, 1, 1]}})";
        }
    }
    const std::string medium = R"("sigma_a": 4, "sigma_s": 0.5)";
    const double background = centreMean(medium, "", "[1, 1, 1]");
    const double lit = centreMean(medium, box, "[0, 0, 0]");
    ASSERT_GT(background, 0.02);
    EXPECT_NEAR(lit / background, 1, 0.02) << "box of lights " << lit << ", background " << background;

    // A diffuse ball inside the medium: its light samples start in the
    // medium the path is walking in (they gave 1.06x).
    const std::string ball =
        R"(, {"type": "sphere", "center": [0, 0, 0], "radius": 0.3, "material": {"kd": 1, "diffusecolor": [0.8, 0.8, 0.8]}})";
    const std::string thinner = R"("sigma_a": 2, "sigma_s": 0.5)";
    const double ballBackground = centreMean(thinner, ball, "[1, 1, 1]");
    const double ballLit = centreMean(thinner, ball + box, "[0, 0, 0]");
    ASSERT_GT(ballBackground, 0.02);
    EXPECT_NEAR(ballLit / ballBackground, 1, 0.02) << "box of lights " << ballLit << ", background " << ballBackground;
}

}  // namespace
}  // namespace rt
