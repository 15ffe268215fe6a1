// Adaptive sampling (--noise-threshold) and time budgets (--time): flat
// pixels stop early, noisy ones go on, the image stays independent of the
// thread count and unbiased; a timed render is whole passes.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "raytracer/io/scene_loader.h"
#include "raytracer/render/renderer.h"
#include "test_helpers.h"

namespace rt {
namespace {

// Flat (0.5) on the left half of the image, noisy on the right: uniform in
// [0, 2) from the independent stream, which no sampler smooths. Counts the
// samples each half takes.
class HalfNoisyIntegrator final : public Integrator {
public:
    Color radiance(const Scene &, const Ray &ray, SampleContext &context) const override {
        ++context.rays;
        if (ray.d.x < 0) {
            ++left;
            return Color(Float(0.5));
        }
        ++right;
        return Color(2 * context.rng().uniform());
    }
    mutable std::atomic<uint64_t> left{0}, right{0};
};

// 36 x 8 pixels, tiles of 8: the flat half is columns 0..17, and the tile of
// columns 16..23 straddles the edge, so column 17 has noisy neighbours.
const char *kFlatScene = R"({"camera": {"width": 36, "height": 8, "position": [0, 0, 0],
    "lookAt": [0, 0, 1], "upVector": [0, 1, 0], "fov": 40}, "scene": {"shapes": []}})";

TEST(AdaptiveSampling, FlatPixelsStopAtTheFirstCheckpointNoisyOnesGoOn) {
    Scene scene = loadSceneFromString(kFlatScene, "flat.json", ".");
    RgbImage images[2];
    for (int run = 0; run < 2; ++run) {
        HalfNoisyIntegrator integrator;
        RenderOptions options;
        options.samplesPerPixel = 256;
        options.noiseThreshold = 0.005;
        options.tileSize = 8;
        options.threads = run == 0 ? 1 : 3;
        RenderStatistics stats;
        images[run] = render(scene, integrator, options, &stats);
        const uint64_t flatPixels = 18 * 8, besideNoise = 8;
        // Every flat pixel away from the noise takes exactly 16 samples.
        EXPECT_GE(integrator.left.load(), flatPixels * 16);
        EXPECT_LE(integrator.left.load(), (flatPixels - besideNoise) * 16 + besideNoise * 256);
        // The noise (relative error ~0.58 / sqrt(n)) never gets below 0.005.
        EXPECT_GE(integrator.right.load(), uint64_t(0.95 * 18 * 8 * 256));
        EXPECT_EQ(stats.maxSamplesPerPixel, 256);
        EXPECT_LT(stats.meanSamplesPerPixel, 150);
        EXPECT_NEAR(stats.meanSamplesPerPixel, double(integrator.left + integrator.right) / (36 * 8), 1e-9);
        for (int y = 0; y < 8; ++y) {
            for (int x = 0; x < 18; ++x) ASSERT_EQ(images[run].at(x, y, 0), 0.5f) << x << "," << y;
            for (int x = 18; x < 36; ++x) ASSERT_NEAR(images[run].at(x, y, 0), 1.0f, 0.25f) << x << "," << y;
        }
    }
    EXPECT_TRUE(images[0].pixels == images[1].pixels) << "1 and 3 threads differ";
}

// A path-traced scene: the sky is flat and stops early, the lit floor goes
// on; the lit region's mean agrees with the full render within noise, and
// the image is the same for any thread count.
const std::string kLitScene = rt_test::litFloorScene(48, 32, 0.3, 10);

TEST(AdaptiveSampling, PathTracedImageStaysUnbiasedAndThreadIndependent) {
    Scene scene = loadSceneFromString(kLitScene, "lit.json", ".");
    auto integrator = makeIntegrator(scene);
    RenderOptions options;
    options.samplesPerPixel = 256;
    options.tileSize = 8;
    options.seed = 5;
    RgbImage full = render(scene, *integrator, options, nullptr);
    options.noiseThreshold = 0.03;
    RenderStatistics stats;
    options.threads = 1;
    RgbImage one = render(scene, *integrator, options, &stats);
    options.threads = 3;
    RgbImage three = render(scene, *integrator, options, nullptr);
    EXPECT_TRUE(one.pixels == three.pixels) << "1 and 3 threads differ";
    EXPECT_LT(stats.meanSamplesPerPixel, 0.8 * 256);
    EXPECT_EQ(stats.maxSamplesPerPixel, 256);
    // The sky (top rows) is exactly the background; the lit floor (bottom
    // rows) has the same mean as the full render.
    for (int x = 0; x < 48; ++x) EXPECT_EQ(one.at(x, 0, 2), 0.3f);
    double adaptiveSum = 0, fullSum = 0;
    for (int y = 22; y < 32; ++y) {
        for (int x = 0; x < 48; ++x) {
            for (int c = 0; c < 3; ++c) {
                adaptiveSum += one.at(x, y, c);
                fullSum += full.at(x, y, c);
            }
        }
    }
    ASSERT_GT(fullSum, 0);
    EXPECT_NEAR(adaptiveSum / fullSum, 1.0, 0.01);
}

// Constant radiance: every pass adds exactly 1 to each pixel's mean.
class ConstantIntegrator final : public Integrator {
public:
    Color radiance(const Scene &, const Ray &, SampleContext &context) const override {
        ++context.rays;
        return Color(1);
    }
};

TEST(TimeBudget, RendersWholePassesWithinTheBudget) {
    Scene scene = loadSceneFromString(kFlatScene, "flat.json", ".");
    ConstantIntegrator integrator;
    RenderOptions options;
    options.samplesPerPixel = 1 << 20;
    options.timeBudgetSeconds = 0.3;
    RenderStatistics stats;
    RgbImage image = render(scene, integrator, options, &stats);
    EXPECT_GE(stats.passes, 5);
    EXPECT_LT(stats.maxSamplesPerPixel, 1 << 20);
    // Every pixel took the same whole passes, ending at a checkpoint.
    EXPECT_DOUBLE_EQ(stats.meanSamplesPerPixel, stats.maxSamplesPerPixel);
    int checkpoint = 0;
    for (int pass = 0; pass < stats.passes; ++pass) checkpoint = nextCheckpoint(checkpoint, 1 << 20);
    EXPECT_EQ(stats.maxSamplesPerPixel, checkpoint);
    EXPECT_EQ(stats.rays, uint64_t(checkpoint) * 36 * 8);
    for (float v : image.pixels) ASSERT_EQ(v, 1.0f);
    // The pass that would overrun is not started (with slack for a loaded
    // machine).
    EXPECT_LT(stats.seconds, 1.5);
    // A budget larger than the samples need stops at SAMPLES.
    options.samplesPerPixel = 40;
    options.timeBudgetSeconds = 60;
    render(scene, integrator, options, &stats);
    EXPECT_EQ(stats.maxSamplesPerPixel, 40);
    EXPECT_EQ(stats.passes, 7);  // 1, 2, 4, 8, 16, 32, 40
}

std::string runAndCaptureStderr(const std::string &arguments) {
    std::string command = std::string(RT_BINARY_PATH) + " " + arguments + " 2>&1";
    FILE *pipe = ::popen(command.c_str(), "r");
    std::string out;
    char buffer[512];
    while (pipe && std::fgets(buffer, sizeof(buffer), pipe)) out += buffer;
    if (pipe) ::pclose(pipe);
    return out;
}

TEST(SamplerCommandLine, SummaryReportsTheSamplesTaken) {
    namespace fs = std::filesystem;
    const fs::path dir = fs::temp_directory_path() / ("rt_sampler_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    const fs::path scene = dir / "lit.json", out = dir / "out.png";
    {
        std::ofstream(scene) << rt_test::litFloorScene(24, 16, 0.3, 10);
    }
    std::string adaptive = runAndCaptureStderr(scene.string() + " 64 " + out.string() + " --noise-threshold 0.05");
    EXPECT_NE(adaptive.find("spp mean (at most 64, noise threshold 0.05)"), std::string::npos) << adaptive;
    std::string timed = runAndCaptureStderr(scene.string() + " 100000 " + out.string() + " --time 0.2");
    EXPECT_NE(timed.find(" passes (time budget 0.2 s)"), std::string::npos) << timed;
    std::string bad = runAndCaptureStderr(scene.string() + " 4 " + out.string() + " --sampler sobol");
    EXPECT_EQ(bad, "raytracer: --sampler must be zsobol or stratified, got \"sobol\"\n");
    fs::remove_all(dir);
}

}  // namespace
}  // namespace rt
