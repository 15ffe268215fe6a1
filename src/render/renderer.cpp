#include "raytracer/render/renderer.h"

#include <chrono>
#include <thread>
#include <vector>

namespace rt {

namespace {

struct Tile {
    int x0, y0, x1, y1;
};

std::vector<Tile> makeTiles(int width, int height, int size) {
    std::vector<Tile> tiles;
    for (int y = 0; y < height; y += size)
        for (int x = 0; x < width; x += size)
            tiles.push_back({x, y, std::min(x + size, width), std::min(y + size, height)});
    return tiles;
}

}  // namespace

RgbImage render(const Scene &scene, const Integrator &integrator, const RenderOptions &options,
                RenderStatistics *statistics) {
    const Camera &camera = scene.camera;
    const int width = camera.width(), height = camera.height();
    const int spp = std::max(options.samplesPerPixel, 1);
    const PixelSamplePattern pattern(spp);
    const bool thinLens = camera.isThinLens();
    RgbImage image(width, height);
    std::vector<Tile> tiles = makeTiles(width, height, std::max(options.tileSize, 1));

    int threadCount = options.threads > 0 ? options.threads : int(std::thread::hardware_concurrency());
    threadCount = std::max(1, std::min(threadCount, int(tiles.size())));

    std::atomic<size_t> nextTile{0};
    std::atomic<size_t> tilesDone{0};
    std::atomic<uint64_t> totalRays{0};
    std::atomic<uint64_t> totalBad{0};
    auto start = std::chrono::steady_clock::now();

    auto worker = [&]() {
        uint64_t rays = 0, bad = 0;
        for (;;) {
            size_t t = nextTile.fetch_add(1, std::memory_order_relaxed);
            if (t >= tiles.size()) break;
            const Tile &tile = tiles[t];
            for (int y = tile.y0; y < tile.y1; ++y) {
                for (int x = tile.x0; x < tile.x1; ++x) {
                    uint64_t pixelIndex = uint64_t(y) * uint64_t(width) + uint64_t(x);
                    uint64_t pixelHash = mix64(options.seed ^ mix64(pixelIndex + 1));
                    uint64_t seedOfPixel = pixelSeed(options.seed, pixelIndex);
                    Color sum(0);
                    for (int s = 0; s < spp; ++s) {
                        SampleContext context{sampleRng(seedOfPixel, uint64_t(s))};
                        Vec2 offset = pattern.position(s, pixelHash, context.rng);
                        // A pinhole has no lens to sample (and its streams stay shorter).
                        Vec2 lens(Float(0.5), Float(0.5));
                        if (thinLens) lens = Vec2(context.rng.uniform(), context.rng.uniform());
                        Ray ray = camera.generateRay(Float(x) + offset.x, Float(y) + offset.y, lens);
                        Color value = integrator.radiance(scene, ray, context);
                        rays += context.rays;
                        if (isFinite(value)) sum += value;
                        else ++bad;
                    }
                    Color mean = sum / Float(spp);
                    for (int c = 0; c < 3; ++c) image.at(x, y, c) = float(mean[c]);
                }
            }
            tilesDone.fetch_add(1, std::memory_order_release);
            totalRays.fetch_add(rays, std::memory_order_relaxed);
            rays = 0;
        }
        totalBad.fetch_add(bad, std::memory_order_relaxed);
    };

    std::vector<std::thread> pool;
    for (int i = 1; i < threadCount; ++i) pool.emplace_back(worker);
    if (options.progress) {
        // This thread reports progress while the pool works, then joins in.
        std::thread reporterHelper(worker);
        while (tilesDone.load(std::memory_order_acquire) < tiles.size()) {
            options.progress(double(tilesDone.load()) / double(tiles.size()), totalRays.load());
            std::this_thread::sleep_for(std::chrono::milliseconds(100));
        }
        reporterHelper.join();
        options.progress(1.0, totalRays.load());
    } else {
        worker();
    }
    for (std::thread &t : pool) t.join();

    if (statistics) {
        statistics->rays = totalRays.load();
        statistics->badSamples = totalBad.load();
        statistics->threads = threadCount;
        statistics->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
    return image;
}

}  // namespace rt
