#include "raytracer/render/renderer.h"

#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <new>
#include <thread>
#include <vector>

#include "raytracer/core/uninitialized.h"
#include "raytracer/render/tonemap.h"

namespace rt {

namespace {

using Tile = TileBounds;

// Rays cast and NaN/Inf samples dropped, per worker.
struct TileCounts {
    uint64_t rays = 0, bad = 0, missedBlocks = 0;
};

// What a pixel has gathered so far. The odd-numbered samples are summed
// apart too: adaptive sampling compares the two interleaved halves.
struct PixelAccumulator {
    Color sum{0}, oddSum{0};
    int samples = 0;
    Float error = 0;  // the last estimate of the relative error
    bool done = false;
};

// Relative error of a pixel's mean from its two interleaved halves (Dammertz
// et al. 2010, "A Hierarchical Automatic Stopping Condition for Monte Carlo
// Global Illumination"; Cycles' adaptive sampling): with A and
// B the means of the even and odd samples, |A - B| / 2 estimates the
// standard error of the whole mean, here over the sum of the channels. The
// floor keeps black pixels from dividing by zero.
Float relativeError(const PixelAccumulator &p) {
    const int odd = p.samples / 2, even = p.samples - odd;
    if (odd == 0) return kInfinity;
    Color a = (p.sum - p.oddSum) / Float(even), b = p.oddSum / Float(odd);
    Color difference(std::abs(a.x - b.x), std::abs(a.y - b.y), std::abs(a.z - b.z));
    Color mean = p.sum / Float(p.samples);
    return (difference.x + difference.y + difference.z) / (2 * (Float(1e-3) + mean.x + mean.y + mean.z));
}

}  // namespace

size_t renderAccumulatorBytesPerPixel() { return sizeof(PixelAccumulator); }

namespace {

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
          noiseThreshold_(Float(options.noiseThreshold)),
          pattern_(spp_),
          progressive_(options.noiseThreshold > 0 || options.timeBudgetSeconds > 0),
          thinLens_(camera_.isThinLens()),
          hashPixels_(pattern_.usesPixelHash() || progressive_) {
        SamplerKind kind = options.sampler;
        if (kind == SamplerKind::Automatic)
            kind = scene.settings.mode == RenderMode::PathTracing ? SamplerKind::ZSobol : SamplerKind::Stratified;
        if (kind == SamplerKind::ZSobol)
            sobol_ = std::make_unique<ZSobolSampler>(camera_.width(), camera_.height(), spp_, seed_);
        cullMisses_ = options.cullMissingBlocks && !thinLens_ && integrator.missColor(scene, &missColor_);
        missFinite_ = isFinite(missColor_);
    }

    bool adaptive() const { return noiseThreshold_ > 0; }

    // Takes samples [first, last) of every pixel of the tile that has not
    // stopped, into `pixels` (one per pixel of the tile, rows of the tile's
    // width). With adaptive sampling it decides at every checkpoint of
    // nextCheckpoint() from kFirstAdaptiveCheckpoint on within (first, last].
    // Returns false, with the tile unfinished, when `cancel` is set.
    bool render(const Tile &tile, int first, int last, PixelAccumulator *pixels, TileCounts *counts,
                const std::atomic<bool> *cancel) const {
        for (int s = first; s < last;) {
            int end = last;
            if (adaptive()) end = std::min(last, std::max(nextCheckpoint(s, spp_), kFirstAdaptiveCheckpoint));
            for (int y = tile.y0; y < tile.y1; y += 2) {
                if (cancel && cancel->load(std::memory_order_relaxed)) return false;
                for (int x = tile.x0; x < tile.x1; x += 4) renderBlock(tile, x, y, s, end, pixels, counts);
            }
            if (adaptive() && end >= kFirstAdaptiveCheckpoint && end < spp_) stopConverged(tile, pixels);
            s = end;
        }
        return true;
    }

private:
    void renderBlock(const Tile &tile, int x, int y, int first, int last, PixelAccumulator *pixels,
                     TileCounts *counts) const {
        const size_t tileWidth = size_t(tile.x1 - tile.x0);
        uint32_t active = 0;
        uint64_t pixelHash[kRayBatch], pixelSeeds[kRayBatch];
        PixelAccumulator *accumulator[kRayBatch];
        for (int k = 0; k < kRayBatch; ++k) {
            int px = x + k % 4, py = y + k / 4;
            if (px >= tile.x1 || py >= tile.y1) continue;
            accumulator[k] = &pixels[size_t(py - tile.y0) * tileWidth + size_t(px - tile.x0)];
            if (accumulator[k]->done) continue;
            active |= 1u << k;
            uint64_t pixelIndex = uint64_t(py) * uint64_t(camera_.width()) + uint64_t(px);
            pixelHash[k] = hashPixels_ ? mix64(seed_ ^ mix64(pixelIndex + 1)) : 0;
            pixelSeeds[k] = pixelSeed(seed_, pixelIndex);
        }
        if (cullMisses_ && active && blockMissesAll(x, y)) {
            // Every camera ray of the block misses: each sample is the miss
            // colour, as radianceBatch would give it, added one by one.
            const uint64_t samples = uint64_t(popCount(active)) * uint64_t(last - first);
            if (missFinite_) {
                for (int s = first; s < last; ++s) {
                    for (uint32_t m = active; m; m &= m - 1) {
                        PixelAccumulator &p = *accumulator[countTrailingZeros(m)];
                        p.sum += missColor_;
                        if (s & 1) p.oddSum += missColor_;
                    }
                }
            } else {
                counts->bad += samples;
            }
            counts->rays += samples;
            ++counts->missedBlocks;
        } else {
            renderSamples(x, y, first, last, active, pixelHash, pixelSeeds, accumulator, counts);
        }
        for (uint32_t m = active; m; m &= m - 1) accumulator[countTrailingZeros(m)]->samples += last - first;
    }

    // Samples [first, last) of the block's active lanes through the
    // integrator, each into its lane's accumulator (NaN and Inf dropped and
    // counted).
    void renderSamples(int x, int y, int first, int last, uint32_t active, const uint64_t *pixelHash,
                       const uint64_t *pixelSeeds, PixelAccumulator *const *accumulator, TileCounts *counts) const {
        for (int s = first; s < last; ++s) {
            // Only the active lanes are built.
            UninitializedArray<SampleContext, kRayBatch> contexts;
            UninitializedArray<Ray, kRayBatch> cameraRays;
            UninitializedArray<Color, kRayBatch> values;
            Float filmX[kRayBatch], filmY[kRayBatch];
            Vec2 lens[kRayBatch];
            for (uint32_t m = active; m; m &= m - 1) {
                int k = countTrailingZeros(m);
                int px = x + k % 4, py = y + k / 4;
                Vec2 offset(Float(0.5), Float(0.5));
                lens[k] = Vec2(Float(0.5), Float(0.5));
                cameraSample(px, py, s, {pixelSeeds[k], uint64_t(s)}, pixelHash[k], &contexts[k], &offset, &lens[k]);
                filmX[k] = Float(px) + offset.x;
                filmY[k] = Float(py) + offset.y;
            }
            camera_.generateRays(filmX, filmY, lens, active, cameraRays.data());
            integrator_.radianceBatch(scene_, cameraRays.data(), active, contexts.data(), values.data());
            for (uint32_t m = active; m; m &= m - 1) {
                int k = countTrailingZeros(m);
                counts->rays += contexts[k].rays;
                if (isFinite(values[k])) {
                    accumulator[k]->sum += values[k];
                    if (s & 1) accumulator[k]->oddSum += values[k];
                } else {
                    ++counts->bad;
                }
            }
        }
    }

    // Whether every camera ray of the 4x2 block at (x, y) is known to miss
    // every primitive: the pyramid from the pinhole through the block's
    // film rectangle, widened by a twentieth of a pixel on each side (far
    // more than the rounding of a ray's direction), meets no leaf's box.
    bool blockMissesAll(int x, int y) const {
        constexpr double kMargin = 0.05;
        const double x0 = x - kMargin, x1 = x + 4 + kMargin, y0 = y - kMargin, y1 = y + 2 + kMargin;
        double corners[4][3], centre[3], normals[4][3];
        camera_.filmDirection(x0, y0, corners[0]);
        camera_.filmDirection(x1, y0, corners[1]);
        camera_.filmDirection(x1, y1, corners[2]);
        camera_.filmDirection(x0, y1, corners[3]);
        camera_.filmDirection(x + 2, y + 1, centre);
        for (int i = 0; i < 4; ++i) {
            const double *a = corners[i], *b = corners[(i + 1) % 4];
            double *n = normals[i];
            n[0] = a[1] * b[2] - a[2] * b[1];
            n[1] = a[2] * b[0] - a[0] * b[2];
            n[2] = a[0] * b[1] - a[1] * b[0];
            // Facing into the pyramid.
            if (n[0] * centre[0] + n[1] * centre[1] + n[2] * centre[2] < 0)
                for (int c = 0; c < 3; ++c) n[c] = -n[c];
        }
        const Vec3 &o = camera_.position();
        const double apex[3] = {double(o.x), double(o.y), double(o.z)};
        return scene_.coneMissesAll(apex, normals, 4);
    }

    // The sample's context, built in *context, and where in the pixel and
    // on the lens its camera ray starts. One sample in all goes through the
    // pixel centre.
    void cameraSample(int px, int py, int s, SampleContext::PixelStream stream, uint64_t pixelHash,
                      SampleContext *context, Vec2 *offset, Vec2 *lens) const {
        if (sobol_) {
            ::new (context) SampleContext(*sobol_, sobol_->sampleKey(px, py, s), stream);
            Vec2 position = context->get2D();
            if (spp_ > 1) *offset = position;
            if (thinLens_) *lens = context->get2D();
            return;
        }
        if (progressive_ || spp_ == 1) {
            ::new (context) SampleContext(stream);  // seeded only if drawn from
            if (progressive_) *offset = PixelSamplePattern::progressivePosition(s, pixelHash);
        } else {
            // The jitter is the stream's first draws; the context goes on
            // with the stream from there.
            Rng rng = sampleRng(stream.pixelSeed, stream.sample);
            *offset = pattern_.position(s, pixelHash, rng);
            ::new (context) SampleContext(rng);
        }
        // A pinhole has no lens to sample (and its streams stay shorter).
        if (thinLens_) *lens = Vec2(context->rng().uniform(), context->rng().uniform());
    }

    // Stops the pixels of the tile whose error, and that of every pixel of
    // their 3x3 neighbourhood within the tile, is below the threshold: a
    // pixel whose few samples happened to agree is kept going by noisier
    // neighbours. Reads only the tile, so the thread count never matters.
    void stopConverged(const Tile &tile, PixelAccumulator *pixels) const {
        const int width = tile.x1 - tile.x0, height = tile.y1 - tile.y0;
        for (int i = 0; i < width * height; ++i)
            if (!pixels[i].done) pixels[i].error = relativeError(pixels[i]);
        for (int y = 0; y < height; ++y) {
            for (int x = 0; x < width; ++x) {
                PixelAccumulator &p = pixels[y * width + x];
                if (p.done) continue;
                Float worst = 0;
                for (int ny = std::max(y - 1, 0); ny <= std::min(y + 1, height - 1); ++ny)
                    for (int nx = std::max(x - 1, 0); nx <= std::min(x + 1, width - 1); ++nx)
                        worst = std::max(worst, pixels[ny * width + nx].error);
                p.done = worst < noiseThreshold_;
            }
        }
    }

    const Scene &scene_;
    const Integrator &integrator_;
    const Camera &camera_;
    uint64_t seed_;
    int spp_;
    Float noiseThreshold_;
    PixelSamplePattern pattern_;
    std::unique_ptr<ZSobolSampler> sobol_;
    bool progressive_;  // the number of samples a pixel takes is not known up front
    bool thinLens_, hashPixels_;
    // Blocks whose camera rays all miss take missColor_ without tracing.
    bool cullMisses_ = false, missFinite_ = true;
    Color missColor_;
};

// Runs work() on threadCount threads, the calling one among them. With
// `report`, a helper thread works in the calling thread's place while the
// calling thread calls report() about every 100 ms, and once at the end.
void runWorkers(int threadCount, const std::function<void()> &work, const std::function<void()> &report) {
    std::vector<std::thread> pool;
    for (int i = 1; i < threadCount; ++i) pool.emplace_back(work);
    if (report) {
        std::mutex mutex;
        std::condition_variable finished;
        bool done = false;
        std::thread helper([&]() {
            work();
            for (std::thread &t : pool) t.join();
            std::lock_guard<std::mutex> lock(mutex);
            done = true;
            finished.notify_one();
        });
        std::unique_lock<std::mutex> lock(mutex);
        while (!done) {
            report();
            finished.wait_for(lock, std::chrono::milliseconds(100), [&]() { return done; });
        }
        lock.unlock();
        helper.join();
        report();
        return;
    }
    work();
    for (std::thread &t : pool) t.join();
}

}  // namespace

int nextCheckpoint(int samples, int maxSamples) {
    int next;
    if (samples < 16) {
        next = 1;
        while (next <= samples) next *= 2;
    } else {
        int step = 16;
        while (step * 32 <= samples) step *= 2;
        next = (samples / step + 1) * step;
    }
    return std::min(next, maxSamples);
}

void renderTiles(const Scene &scene, const Integrator &integrator, const RenderOptions &options,
                 const TileSink &sink, RenderStatistics *statistics) {
    const int tileSize = std::max(options.tileSize, 1);
    const Camera &camera = scene.camera;
    const TileGrid grid(camera.width(), camera.height(), tileSize);
    const size_t tileCount = size_t(grid.tileCount());
    const TileRenderer renderer(scene, integrator, options);
    const int spp = std::max(options.samplesPerPixel, 1);
    const bool timed = options.timeBudgetSeconds > 0;

    int threadCount = options.threads > 0 ? options.threads : int(std::thread::hardware_concurrency());
    threadCount = std::max(1, std::min(threadCount, int(tileCount)));
    if (timed && options.nextTile) throw std::logic_error("renderTiles: a time budget renders every tile");
    const std::atomic<bool> *cancel = options.cancel;
    auto cancelled = [cancel]() { return cancel && cancel->load(std::memory_order_relaxed); };

    std::atomic<size_t> nextTile{0};
    std::atomic<size_t> tilesDone{0};
    std::atomic<uint64_t> totalRays{0}, totalBad{0}, totalSamples{0}, totalMissedBlocks{0};
    std::atomic<int> mostSamples{0};
    auto start = std::chrono::steady_clock::now();
    auto elapsed = [&]() { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
    const size_t largestTile = size_t(std::min(tileSize, camera.width())) * size_t(std::min(tileSize, camera.height()));

    // Hands out every tile once to task(tile, t, a worker's scratch);
    // progress by whole tiles, or by time with a budget.
    struct Scratch {
        std::vector<PixelAccumulator> pixels;
        std::vector<float> rgb;
        std::vector<uint32_t> samples;
    };
    auto forEachTile = [&](const std::function<void(const Tile &, size_t, Scratch &, TileCounts *)> &task,
                           const std::function<int()> &source) {
        nextTile = 0;
        tilesDone = 0;
        auto work = [&]() {
            Scratch scratch;
            scratch.rgb.resize(largestTile * 3);
            scratch.samples.resize(largestTile);
            TileCounts counts;
            while (!cancelled()) {
                size_t t = source ? size_t(std::max(source(), -1)) : nextTile.fetch_add(1, std::memory_order_relaxed);
                if (t >= tileCount) break;
                TileCounts tileCounts;
                task(grid.tile(int(t)), t, scratch, &tileCounts);
                tilesDone.fetch_add(1, std::memory_order_release);
                totalRays.fetch_add(tileCounts.rays, std::memory_order_relaxed);
                counts.bad += tileCounts.bad;
                counts.missedBlocks += tileCounts.missedBlocks;
            }
            totalBad.fetch_add(counts.bad, std::memory_order_relaxed);
            totalMissedBlocks.fetch_add(counts.missedBlocks, std::memory_order_relaxed);
        };
        std::function<void()> report;
        if (options.progress) {
            report = [&]() {
                double fraction = timed ? std::min(elapsed() / options.timeBudgetSeconds, 1.0)
                                        : double(size_t(options.tilesDoneBefore) + tilesDone.load()) /
                                              double(options.tileTotal > 0 ? size_t(options.tileTotal) : tileCount);
                options.progress(fraction, totalRays.load());
            };
        }
        runWorkers(threadCount, work, report);
    };
    // The mean of each pixel of a finished tile to the sink.
    auto finishTile = [&](const Tile &tile, size_t t, const PixelAccumulator *pixels, Scratch &scratch) {
        size_t count = size_t(tile.pixelCount());
        uint64_t samples = 0;
        int most = 0;
        for (size_t i = 0; i < count; ++i) {
            Color mean = pixels[i].sum / Float(std::max(pixels[i].samples, 1));
            for (int c = 0; c < 3; ++c) scratch.rgb[i * 3 + size_t(c)] = float(mean[c]);
            scratch.samples[i] = uint32_t(pixels[i].samples);
            samples += uint64_t(pixels[i].samples);
            most = std::max(most, pixels[i].samples);
        }
        sink(int(t), tile, scratch.rgb.data(), scratch.samples.data());
        totalSamples.fetch_add(samples, std::memory_order_relaxed);
        int seen = mostSamples.load(std::memory_order_relaxed);
        while (most > seen && !mostSamples.compare_exchange_weak(seen, most, std::memory_order_relaxed)) {
        }
    };

    int passes = 1;
    if (!timed) {
        // One sweep: each worker keeps one tile's accumulators.
        forEachTile(
            [&](const Tile &tile, size_t t, Scratch &scratch, TileCounts *counts) {
                scratch.pixels.assign(largestTile, PixelAccumulator());
                if (renderer.render(tile, 0, spp, scratch.pixels.data(), counts, cancel))
                    finishTile(tile, t, scratch.pixels.data(), scratch);
            },
            options.nextTile);
    } else {
        // The whole image's accumulators, tile after tile, kept from pass to
        // pass. A pass ends at a checkpoint, so adaptive sampling decides
        // as it would in one sweep.
        std::vector<PixelAccumulator> pixels(tileCount * largestTile);
        int done = 0;
        passes = 0;
        for (;;) {
            const int end = nextCheckpoint(done, spp);
            const double passStart = elapsed();
            forEachTile(
                [&](const Tile &tile, size_t t, Scratch &, TileCounts *counts) {
                    renderer.render(tile, done, end, &pixels[t * largestTile], counts, cancel);
                },
                nullptr);
            if (cancelled()) break;
            ++passes;
            const double passSeconds = elapsed() - passStart;
            const int previous = done;
            done = end;
            if (done >= spp) break;
            // The next pass costs about as much per sample as this one.
            const int following = nextCheckpoint(done, spp);
            double expected = passSeconds * double(following - done) / double(done - previous);
            if (elapsed() + expected > options.timeBudgetSeconds) break;
        }
        if (!cancelled()) {
            forEachTile([&](const Tile &tile, size_t t, Scratch &scratch,
                            TileCounts *) { finishTile(tile, t, &pixels[t * largestTile], scratch); },
                        nullptr);
        }
    }

    if (statistics) {
        statistics->rays = totalRays.load();
        statistics->badSamples = totalBad.load();
        statistics->missedBlocks = totalMissedBlocks.load();
        statistics->threads = threadCount;
        statistics->seconds = elapsed();
        statistics->maxSamplesPerPixel = mostSamples.load();
        statistics->meanSamplesPerPixel =
            double(totalSamples.load()) / (double(camera.width()) * double(camera.height()));
        statistics->passes = passes;
    }
}

Film renderFilm(const Scene &scene, const Integrator &integrator, const RenderOptions &options,
                RenderStatistics *statistics) {
    Film film(TileGrid(scene.camera.width(), scene.camera.height(), options.tileSize));
    renderTiles(
        scene, integrator, options,
        [&](int index, const TileBounds &, const float *rgb, const uint32_t *samples) {
            film.setTile(index, rgb, samples);
        },
        statistics);
    return film;
}

RgbImage render(const Scene &scene, const Integrator &integrator, const RenderOptions &options,
                RenderStatistics *statistics) {
    RgbImage image(scene.camera.width(), scene.camera.height());
    renderTiles(
        scene, integrator, options,
        [&](int, const TileBounds &b, const float *rgb, const uint32_t *) {
            size_t row = size_t(b.x1 - b.x0) * 3;
            for (int y = b.y0; y < b.y1; ++y, rgb += row) std::copy(rgb, rgb + row, &image.at(b.x0, y, 0));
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
        [&](int, const TileBounds &b, const float *rgb, const uint32_t *) {
            size_t row = size_t(b.x1 - b.x0) * 3;
            for (int y = b.y0; y < b.y1; ++y, rgb += row)
                mapping.apply(rgb, row, &image.pixels[(size_t(y) * size_t(image.width) + size_t(b.x0)) * 3]);
        },
        statistics);
    return image;
}

}  // namespace rt
