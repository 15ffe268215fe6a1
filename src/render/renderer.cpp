#include "raytracer/render/renderer.h"

#include <chrono>
#include <thread>
#include <vector>

#include "raytracer/render/tonemap.h"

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

// Rays cast and NaN/Inf samples dropped, per worker.
struct TileCounts {
    uint64_t rays = 0, bad = 0;
};

// Renders tiles in 4x2 pixel blocks: the camera rays of a block (and their
// shadow rays) stay coherent enough to be traced together. Lane k of a
// block at (x, y) is pixel (x + k % 4, y + k / 4).
class TileRenderer {
public:
    TileRenderer(const Scene &scene, const Integrator &integrator, const RenderOptions &options)
        : scene_(scene),
          integrator_(integrator),
          camera_(scene.camera),
          seed_(options.seed),
          spp_(std::max(options.samplesPerPixel, 1)),
          pattern_(spp_),
          thinLens_(camera_.isThinLens()),
          hashPixels_(pattern_.usesPixelHash()) {}

    // Mean radiance of each pixel of the tile into rgb (3 floats a pixel,
    // rows of the tile's width).
    void render(const Tile &tile, float *rgb, TileCounts *counts) const {
        for (int y = tile.y0; y < tile.y1; y += 2)
            for (int x = tile.x0; x < tile.x1; x += 4) renderBlock(tile, x, y, rgb, counts);
    }

private:
    void renderBlock(const Tile &tile, int x, int y, float *rgb, TileCounts *counts) const {
        uint32_t active = 0;
        uint64_t pixelHash[kRayBatch], pixelIndex[kRayBatch];
        Color sum[kRayBatch];
        for (int k = 0; k < kRayBatch; ++k) {
            int px = x + k % 4, py = y + k / 4;
            if (px >= tile.x1 || py >= tile.y1) continue;
            active |= 1u << k;
            pixelIndex[k] = uint64_t(py) * uint64_t(camera_.width()) + uint64_t(px);
            pixelHash[k] = hashPixels_ ? mix64(seed_ ^ mix64(pixelIndex[k] + 1)) : 0;
            sum[k] = Color(0);
        }
        for (int s = 0; s < spp_; ++s) {
            SampleContext contexts[kRayBatch];
            Ray cameraRays[kRayBatch];
            Color values[kRayBatch];
            for (uint32_t m = active; m; m &= m - 1) {
                int k = countTrailingZeros(m);
                SampleContext &context = contexts[k];
                context = SampleContext(seed_, pixelIndex[k], uint64_t(s));
                Vec2 offset(Float(0.5), Float(0.5));  // one sample: the pixel centre
                if (spp_ > 1) offset = pattern_.position(s, pixelHash[k], context.rng());
                // A pinhole has no lens to sample (and its streams stay shorter).
                Vec2 lens(Float(0.5), Float(0.5));
                if (thinLens_) lens = Vec2(context.rng().uniform(), context.rng().uniform());
                cameraRays[k] = camera_.generateRay(Float(x + k % 4) + offset.x, Float(y + k / 4) + offset.y, lens);
            }
            integrator_.radianceBatch(scene_, cameraRays, active, contexts, values);
            for (uint32_t m = active; m; m &= m - 1) {
                int k = countTrailingZeros(m);
                counts->rays += contexts[k].rays;
                if (isFinite(values[k])) sum[k] += values[k];
                else ++counts->bad;
            }
        }
        const size_t tileWidth = size_t(tile.x1 - tile.x0);
        for (uint32_t m = active; m; m &= m - 1) {
            int k = countTrailingZeros(m);
            Color mean = sum[k] / Float(spp_);
            float *out = &rgb[(size_t(y + k / 4 - tile.y0) * tileWidth + size_t(x + k % 4 - tile.x0)) * 3];
            for (int c = 0; c < 3; ++c) out[c] = float(mean[c]);
        }
    }

    const Scene &scene_;
    const Integrator &integrator_;
    const Camera &camera_;
    uint64_t seed_;
    int spp_;
    PixelSamplePattern pattern_;
    bool thinLens_, hashPixels_;
};

}  // namespace

void renderTiles(const Scene &scene, const Integrator &integrator, const RenderOptions &options,
                 const TileSink &sink, RenderStatistics *statistics) {
    const int tileSize = std::max(options.tileSize, 1);
    std::vector<Tile> tiles = makeTiles(scene.camera.width(), scene.camera.height(), tileSize);
    const TileRenderer renderer(scene, integrator, options);

    int threadCount = options.threads > 0 ? options.threads : int(std::thread::hardware_concurrency());
    threadCount = std::max(1, std::min(threadCount, int(tiles.size())));

    std::atomic<size_t> nextTile{0};
    std::atomic<size_t> tilesDone{0};
    std::atomic<uint64_t> totalRays{0};
    std::atomic<uint64_t> totalBad{0};
    auto start = std::chrono::steady_clock::now();

    auto worker = [&]() {
        const Camera &camera = scene.camera;
        size_t largestTile = size_t(std::min(tileSize, camera.width())) * size_t(std::min(tileSize, camera.height()));
        std::vector<float> tileRgb(largestTile * 3);
        uint64_t bad = 0;
        for (;;) {
            size_t t = nextTile.fetch_add(1, std::memory_order_relaxed);
            if (t >= tiles.size()) break;
            const Tile &tile = tiles[t];
            TileCounts counts;
            renderer.render(tile, tileRgb.data(), &counts);
            sink(tile.x0, tile.y0, tile.x1, tile.y1, tileRgb.data());
            tilesDone.fetch_add(1, std::memory_order_release);
            totalRays.fetch_add(counts.rays, std::memory_order_relaxed);
            bad += counts.bad;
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
}

RgbImage render(const Scene &scene, const Integrator &integrator, const RenderOptions &options,
                RenderStatistics *statistics) {
    RgbImage image(scene.camera.width(), scene.camera.height());
    renderTiles(
        scene, integrator, options,
        [&](int x0, int y0, int x1, int y1, const float *rgb) {
            size_t row = size_t(x1 - x0) * 3;
            for (int y = y0; y < y1; ++y, rgb += row) std::copy(rgb, rgb + row, &image.at(x0, y, 0));
        },
        statistics);
    return image;
}

Rgb8Image renderDisplay(const Scene &scene, const Integrator &integrator, const RenderOptions &options,
                        RenderStatistics *statistics) {
    Rgb8Image image;
    image.width = scene.camera.width();
    image.height = scene.camera.height();
    image.pixels.resize(size_t(image.width) * size_t(image.height) * 3);
    const DisplayMapping mapping(scene.settings, integrator.toneMapped());
    renderTiles(
        scene, integrator, options,
        [&](int x0, int y0, int x1, int y1, const float *rgb) {
            size_t row = size_t(x1 - x0) * 3;
            for (int y = y0; y < y1; ++y, rgb += row)
                mapping.apply(rgb, row, &image.pixels[(size_t(y) * size_t(image.width) + size_t(x0)) * 3]);
        },
        statistics);
    return image;
}

}  // namespace rt
