// The samplers: Sobol's first two dimensions against their direction
// numbers, the (0,2)-net structure of every draw of a pixel (and of a block
// of pixels), decorrelation between draws and pixels, values in [0,1),
// determinism, the checkpoint schedule, the command line, and whole
// path-traced images independent of the thread count.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>
#include <vector>

#include "raytracer/cli/options.h"
#include "raytracer/core/error.h"
#include "raytracer/io/scene_loader.h"
#include "raytracer/render/renderer.h"
#include "raytracer/render/zsobol_sampler.h"
#include "test_helpers.h"

namespace rt {
namespace {

TEST(Sobol, FirstTwoDimensionsMatchTheirDirectionNumbers) {
    uint32_t v[32];
    v[0] = 1u << 31;
    for (int j = 1; j < 32; ++j) v[j] = v[j - 1] ^ (v[j - 1] >> 1);
    for (uint64_t step = 0, i = 0; i < (1ull << 32); i += 1 + (step++ * 7919) % 100003) {
        uint32_t expected = 0;
        for (int j = 0; j < 32; ++j)
            if (i >> j & 1) expected ^= v[j];
        ASSERT_EQ(sobolDimension1(uint32_t(i)), expected) << "index " << i;
        uint32_t radicalInverse = 0;
        for (int j = 0; j < 32; ++j)
            if (i >> j & 1) radicalInverse |= 1u << (31 - j);
        ASSERT_EQ(sobolDimension0(uint32_t(i)), radicalInverse) << "index " << i;
    }
}

// Whether the points form a (0, m, 2)-net in base 2 for m = log2(count):
// every elementary interval [a/2^i, (a+1)/2^i) x [b/2^(m-i), (b+1)/2^(m-i))
// holds exactly one point. Reports the first shape that fails.
::testing::AssertionResult isNet(const std::vector<Vec2> &points) {
    int m = 0;
    while ((size_t(1) << m) < points.size()) ++m;
    if ((size_t(1) << m) != points.size()) return ::testing::AssertionFailure() << points.size() << " points";
    for (int i = 0; i <= m; ++i) {
        std::vector<int> count(points.size(), 0);
        for (const Vec2 &p : points) {
            if (!(p.x >= 0 && p.x < 1 && p.y >= 0 && p.y < 1))
                return ::testing::AssertionFailure() << "point (" << p.x << ", " << p.y << ") outside [0,1)^2";
            size_t column = size_t(std::floor(double(p.x) * double(1 << i)));
            size_t row = size_t(std::floor(double(p.y) * double(1 << (m - i))));
            if (++count[(column << (m - i)) | row] > 1)
                return ::testing::AssertionFailure() << "two points in one " << (1 << i) << " x " << (1 << (m - i))
                                                     << " cell (column " << column << ", row " << row << ")";
        }
    }
    return ::testing::AssertionSuccess();
}

TEST(ZSobolSampler, EveryPrefixOfAPixelsSamplesIsANetInEveryDraw) {
    // 37 x 23 pixels: not powers of two; 256 and 200 samples (the Morton
    // layout of 200 is that of 256).
    for (int spp : {256, 200}) {
        ZSobolSampler sampler(37, 23, spp, 5);
        for (auto [x, y] : {std::pair{0, 0}, {36, 22}, {17, 9}}) {
            for (uint32_t draw : {0u, 1u, 2u, 7u, 31u, 200u}) {
                for (int count = 1; count <= 128; count *= 2) {
                    std::vector<Vec2> points;
                    std::set<int> strata1D;
                    for (int s = 0; s < count; ++s) {
                        uint64_t key = sampler.sampleKey(x, y, s);
                        points.push_back(sampler.get2D(key, draw));
                        strata1D.insert(int(sampler.get1D(key, draw) * Float(count)));
                    }
                    EXPECT_TRUE(isNet(points)) << "pixel " << x << "," << y << " draw " << draw << ", " << count
                                               << " samples of " << spp;
                    EXPECT_EQ(strata1D.size(), size_t(count)) << "1D, draw " << draw << ", " << count << " samples";
                }
            }
        }
    }
}

// The pixels of an aligned 2x2 block (and 4x4) share one net: Morton order.
TEST(ZSobolSampler, AlignedPixelBlocksTogetherFormANet) {
    const int spp = 16;
    ZSobolSampler sampler(64, 64, spp, 3);
    for (int block : {2, 4}) {
        for (uint32_t draw : {0u, 3u, 10u}) {
            std::vector<Vec2> points;
            for (int y = 8; y < 8 + block; ++y)
                for (int x = 4 * block; x < 5 * block; ++x)
                    for (int s = 0; s < spp; ++s) points.push_back(sampler.get2D(sampler.sampleKey(x, y, s), draw));
            EXPECT_TRUE(isNet(points)) << block << "x" << block << " pixels, draw " << draw;
        }
    }
}

double correlation(const std::vector<double> &a, const std::vector<double> &b) {
    double n = double(a.size()), ma = 0, mb = 0;
    for (size_t i = 0; i < a.size(); ++i) ma += a[i] / n, mb += b[i] / n;
    double sab = 0, saa = 0, sbb = 0;
    for (size_t i = 0; i < a.size(); ++i) {
        sab += (a[i] - ma) * (b[i] - mb);
        saa += (a[i] - ma) * (a[i] - ma);
        sbb += (b[i] - mb) * (b[i] - mb);
    }
    return sab / std::sqrt(saa * sbb);
}

// Two different draws of one pixel, or one draw of two pixels, must look
// independent: with the same sample order in every draw the values of two
// draws would share their strata, and their correlation would be near +-1
// for most scrambles. 1024 samples: an independent pair's correlation has a
// standard deviation of 1/32.
TEST(ZSobolSampler, DrawsAndPixelsAreDecorrelated) {
    const int spp = 1024;
    ZSobolSampler sampler(16, 16, spp, 11);
    auto values = [&](int x, int y, uint32_t draw, int coordinate) {
        std::vector<double> out;
        for (int s = 0; s < spp; ++s) {
            uint64_t key = sampler.sampleKey(x, y, s);
            if (coordinate < 0) out.push_back(sampler.get1D(key, draw));
            else out.push_back(coordinate == 0 ? sampler.get2D(key, draw).x : sampler.get2D(key, draw).y);
        }
        return out;
    };
    double worst = 0;
    for (uint32_t a = 0; a < 8; ++a) {
        for (uint32_t b = a + 1; b < 8; ++b) {
            for (int coordinate : {-1, 0, 1}) {
                double r = correlation(values(3, 5, a, coordinate), values(3, 5, b, coordinate));
                EXPECT_LT(std::abs(r), 0.15) << "draws " << a << " and " << b << ", coordinate " << coordinate;
                worst = std::max(worst, std::abs(r));
            }
            // x of one pair against y of another.
            double r = correlation(values(3, 5, a, 0), values(3, 5, b, 1));
            EXPECT_LT(std::abs(r), 0.15) << "draws " << a << ".x and " << b << ".y";
        }
    }
    // The same draw of neighbouring and distant pixels.
    for (auto [x, y] : {std::pair{4, 5}, {3, 6}, {12, 14}}) {
        for (uint32_t draw : {0u, 4u}) {
            double r = correlation(values(3, 5, draw, -1), values(x, y, draw, -1));
            EXPECT_LT(std::abs(r), 0.15) << "pixel 3,5 against " << x << "," << y << ", draw " << draw;
        }
    }
    // Sanity of the measure: a draw against itself.
    EXPECT_GT(correlation(values(3, 5, 2, -1), values(3, 5, 2, -1)), 0.999);
    EXPECT_LT(worst, 0.15);
}

// The pairs (draw a, draw b) of one pixel fill the unit square evenly: chi-
// square over 16 x 16 cells, 4096 samples (255 degrees of freedom; 370 is
// beyond the 99.99th percentile).
TEST(ZSobolSampler, PairsOfDrawsAreJointlyUniform) {
    const int spp = 4096;
    ZSobolSampler sampler(8, 8, spp, 2);
    for (auto [a, b] : {std::pair{0u, 1u}, {1u, 2u}, {3u, 9u}}) {
        std::vector<int> cells(256, 0);
        for (int s = 0; s < spp; ++s) {
            uint64_t key = sampler.sampleKey(5, 2, s);
            int cx = int(sampler.get1D(key, a) * 16), cy = int(sampler.get1D(key, b) * 16);
            ++cells[size_t(cy * 16 + cx)];
        }
        double chi2 = 0, expected = spp / 256.0;
        for (int c : cells) chi2 += (c - expected) * (c - expected) / expected;
        EXPECT_LT(chi2, 370) << "draws " << a << " and " << b;
    }
}

TEST(ZSobolSampler, ValuesLieInTheUnitIntervalAndAreDeterministic) {
    ZSobolSampler sampler(1920, 1080, 1 << 14, 9);  // a key longer than 32 bits
    ZSobolSampler again(1920, 1080, 1 << 14, 9), otherSeed(1920, 1080, 1 << 14, 10);
    int differ = 0;
    for (int i = 0; i < 20000; ++i) {
        int x = (i * 7919) % 1920, y = (i * 104729) % 1080, s = (i * 31) % (1 << 14);
        uint64_t key = sampler.sampleKey(x, y, s);
        ASSERT_EQ(key, again.sampleKey(x, y, s));
        uint32_t draw = uint32_t(i % 300);
        Float v = sampler.get1D(key, draw);
        Vec2 p = sampler.get2D(key, draw);
        ASSERT_TRUE(v >= 0 && v < 1) << v;
        ASSERT_TRUE(p.x >= 0 && p.x < 1 && p.y >= 0 && p.y < 1) << p.x << ", " << p.y;
        ASSERT_EQ(v, again.get1D(key, draw));
        differ += otherSeed.get1D(otherSeed.sampleKey(x, y, s), draw) != v;
    }
    EXPECT_GT(differ, 19000);
    // The largest fraction still maps below 1.
    EXPECT_LT(unitFromFraction(0xffffffffu), Float(1));
}

// Keys more than 2^32 apart (a large image at many samples) share a Sobol
// index but not their values.
TEST(ZSobolSampler, LongKeysDoNotRepeatPoints) {
    ZSobolSampler sampler(4096, 4096, 1 << 12, 1);  // 24 + 12 = 36 key bits
    std::set<Float> seen;
    for (int y = 0; y < 4096; y += 1024)
        for (int x = 0; x < 4096; x += 1024) seen.insert(sampler.get1D(sampler.sampleKey(x, y, 0), 0));
    EXPECT_EQ(seen.size(), 16u);
}

// The vectorised batches that SampleContext uses give get2D's points, for
// short and long keys and past the table of per-draw seeds.
TEST(ZSobolSampler, BatchesAndContextsMatchSingleDraws) {
    for (auto size : {std::pair{40, 30}, {4096, 4096}}) {
        ZSobolSampler sampler(size.first, size.second, 1000, 6);
        for (int i = 0; i < 500; ++i) {
            int x = (i * 37) % size.first, y = (i * 11) % size.second, s = (i * 7) % 1000;
            uint64_t key = sampler.sampleKey(x, y, s);
            SampleContext context(sampler, key, {rt::pixelSeed(6, 0), uint64_t(s)});
            for (uint32_t draw = 0; draw < 300; ++draw) {
                Vec2 expected = sampler.get2D(key, draw);
                if (draw % 3 == 1) {
                    ASSERT_EQ(context.get1D(), expected.x) << "draw " << draw;
                } else {
                    Vec2 p = context.get2D();
                    ASSERT_EQ(p.x, expected.x) << "draw " << draw;
                    ASSERT_EQ(p.y, expected.y) << "draw " << draw;
                }
            }
        }
    }
}

TEST(Checkpoints, DoubleToSixteenThenStepEvenly) {
    std::vector<int> expected = {1, 2, 4, 8, 16, 32, 48, 64};
    int n = 0;
    for (int e : expected) EXPECT_EQ(n = nextCheckpoint(n, 1 << 20), e);
    EXPECT_EQ(nextCheckpoint(496, 1 << 20), 512);
    EXPECT_EQ(nextCheckpoint(512, 1 << 20), 544);
    EXPECT_EQ(nextCheckpoint(1024, 1 << 20), 1088);
    EXPECT_EQ(nextCheckpoint(64, 70), 70);
    EXPECT_EQ(nextCheckpoint(0, 1), 1);
    // Steps stay between 1/32 and 1/16 of the count beyond 512.
    for (int s = 512; s < (1 << 20); s = nextCheckpoint(s, 1 << 20)) {
        int step = nextCheckpoint(s, 1 << 20) - s;
        ASSERT_GE(step * 32, s);
        ASSERT_LE(step * 16, s);
    }
}

TEST(SamplerOptions, ParseAndRejectBadValues) {
    CommandLine cl = parseCommandLine({"s.json", "64", "--sampler", "stratified", "--noise-threshold", "0.02",
                                       "--time=1.5"});
    EXPECT_EQ(cl.sampler, SamplerKind::Stratified);
    EXPECT_DOUBLE_EQ(cl.noiseThreshold, 0.02);
    EXPECT_DOUBLE_EQ(cl.timeBudgetSeconds, 1.5);
    EXPECT_EQ(cl.samples, 64);
    EXPECT_EQ(parseCommandLine({"s.json", "--sampler=zsobol"}).sampler, SamplerKind::ZSobol);
    EXPECT_EQ(parseCommandLine({"s.json"}).sampler, SamplerKind::Automatic);
    // --time without SAMPLES: no practical limit on the samples.
    EXPECT_EQ(parseCommandLine({"s.json", "--time", "2"}).samples, 1 << 20);
    auto message = [](std::vector<std::string> arguments) -> std::string {
        try {
            parseCommandLine(arguments);
        } catch (const InputError &e) {
            return e.what();
        }
        return "accepted";
    };
    EXPECT_EQ(message({"s.json", "--sampler", "halton"}), "--sampler must be zsobol or stratified, got \"halton\"");
    EXPECT_EQ(message({"s.json", "--noise-threshold", "-1"}), "--noise-threshold must be a number >= 0, got -1");
    EXPECT_EQ(message({"s.json", "--noise-threshold", "abc"}),
              "--noise-threshold must be a number >= 0, got \"abc\"");
    EXPECT_EQ(message({"s.json", "--noise-threshold", "nan"}),
              "--noise-threshold must be a number >= 0, got \"nan\"");
    EXPECT_EQ(message({"s.json", "--time", "0"}), "--time must be a number > 0, got 0");
    EXPECT_EQ(message({"s.json", "--time", "1s"}), "--time must be a number > 0, got \"1s\"");
    EXPECT_EQ(message({"s.json", "--time"}), "--time needs a value");
}

// --- whole images --------------------------------------------------------------

// A thin-lens camera over a diffuse floor, a sphere and a glossy sphere lit
// by an area light and a dim sky: every draw of the path matters.
const char *kThinLensScene = R"({
  "rendermode": "pathtracing", "nbounces": 4,
  "camera": {"type": "thinlens", "width": 40, "height": 30, "position": [0, 1, -4], "lookAt": [0, 0.5, 0],
             "upVector": [0, 1, 0], "fov": 45, "aperture": 0.3, "focusdistance": 4},
  "scene": {"backgroundcolor": [0.1, 0.12, 0.15],
    "lightsources": [{"type": "arealight", "position": [0, 3, 0], "u": [0.5, 0, 0], "v": [0, 0, 0.5],
                      "intensity": [8, 8, 8]}],
    "shapes": [
      {"type": "triangle", "v0": [-5, 0, -5], "v1": [-5, 0, 5], "v2": [5, 0, 5],
       "material": {"kd": 0.8, "ks": 0, "diffusecolor": [0.8, 0.8, 0.8]}},
      {"type": "triangle", "v0": [-5, 0, -5], "v1": [5, 0, 5], "v2": [5, 0, -5],
       "material": {"kd": 0.8, "ks": 0, "diffusecolor": [0.8, 0.8, 0.8]}},
      {"type": "sphere", "center": [-0.8, 0.5, 0], "radius": 0.5,
       "material": {"kd": 0.9, "ks": 0, "diffusecolor": [0.9, 0.3, 0.2]}},
      {"type": "sphere", "center": [0.8, 0.5, 1.5], "radius": 0.5,
       "material": {"kd": 1, "ks": 0, "metallic": 1, "roughness": 0.3, "diffusecolor": [0.9, 0.8, 0.5]}}]}})";

RgbImage renderWith(const Scene &scene, RenderOptions options, int threads, RenderStatistics *stats = nullptr) {
    auto integrator = makeIntegrator(scene);
    options.threads = threads;
    options.tileSize = 8;  // several tiles even on this small image
    return render(scene, *integrator, options, stats);
}

TEST(ZSobolRender, PathTracedThinLensImageIsIdenticalForAnyThreadCount) {
    Scene scene = loadSceneFromString(kThinLensScene, "thinlens.json", ".");
    ASSERT_TRUE(scene.camera.isThinLens());
    RenderOptions options;
    options.samplesPerPixel = 16;
    options.seed = 3;
    RgbImage one = renderWith(scene, options, 1), three = renderWith(scene, options, 3);
    EXPECT_TRUE(one.pixels == three.pixels) << "--threads 1 and --threads 3 differ";
    // The default in pathtracing mode is the Sobol sampler...
    options.sampler = SamplerKind::ZSobol;
    EXPECT_TRUE(renderWith(scene, options, 2).pixels == one.pixels);
    // ...and the stratified one gives another image of the same scene.
    options.sampler = SamplerKind::Stratified;
    EXPECT_FALSE(renderWith(scene, options, 2).pixels == one.pixels);
    // Another seed, another image.
    options.sampler = SamplerKind::ZSobol;
    options.seed = 4;
    EXPECT_FALSE(renderWith(scene, options, 2).pixels == one.pixels);
}

// Diffuse surfaces under a large area light and a sky: no caustic or
// highlight whose few pixels would dominate the variance.
const std::string kDiffuseScene = rt_test::litFloorScene(32, 24, 1, 2);

// The Sobol points lower the error of the same path tracer: the mean squared
// difference between two seeds' renders (twice the variance) at 64 spp.
TEST(ZSobolRender, LowersTheVarianceOfAPathTracedImage) {
    Scene scene = loadSceneFromString(kDiffuseScene, "diffuse.json", ".");
    auto spread = [&](SamplerKind kind) {
        RenderOptions options;
        options.samplesPerPixel = 64;
        options.sampler = kind;
        options.seed = 1;
        RgbImage a = renderWith(scene, options, 2);
        options.seed = 2;
        RgbImage b = renderWith(scene, options, 2);
        double sum = 0;
        for (size_t i = 0; i < a.pixels.size(); ++i) sum += double(a.pixels[i] - b.pixels[i]) * (a.pixels[i] - b.pixels[i]);
        return sum / double(a.pixels.size());
    };
    double stratified = spread(SamplerKind::Stratified), sobol = spread(SamplerKind::ZSobol);
    EXPECT_LT(sobol, 0.7 * stratified) << "Sobol " << sobol << ", stratified " << stratified;
}

}  // namespace
}  // namespace rt
