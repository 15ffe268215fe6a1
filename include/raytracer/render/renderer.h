// The parallel pixel loop: tiles handed out by an atomic counter, every
// pixel written once, random numbers a pure function of (seed, pixel, sample).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>

#include "raytracer/image/film.h"
#include "raytracer/image/image.h"
#include "raytracer/render/integrator.h"

namespace rt {

// Where the sample points come from. Stratified: the PixelSamplePattern for
// the pixel position, independent PCG numbers for the lens and every later
// draw. ZSobol: one ZSobolSampler point for every draw (first 2D: the pixel
// position, then the lens for a thin lens, then the integrator's draws).
// Automatic: ZSobol in pathtracing mode, Stratified otherwise (whose bytes
// the phong reference tests pin down).
enum class SamplerKind { Automatic, Stratified, ZSobol };

// The bytes per pixel a render with a time budget keeps for the whole
// image between passes (one render sweep keeps them per tile only).
size_t renderAccumulatorBytesPerPixel();

struct RenderOptions {
    // Samples per pixel; the most any pixel takes with adaptive sampling or
    // a time budget.
    int samplesPerPixel = 1;
    int threads = 0;  // 0: all hardware threads
    uint64_t seed = 0;
    int tileSize = 16;
    SamplerKind sampler = SamplerKind::Automatic;
    // Adaptive sampling when > 0: at the checkpoints of nextCheckpoint() from
    // kFirstAdaptiveCheckpoint on, a pixel stops once the estimated relative
    // error of its mean, and of every pixel of its 3x3 neighbourhood within
    // its tile, is below this.
    double noiseThreshold = 0;
    // When > 0: whole passes (all pixels, from one checkpoint to the next)
    // while the next one is expected to end within this many seconds.
    double timeBudgetSeconds = 0;
    // Called from the rendering thread that owns progress reporting, roughly
    // every 100 ms, with the fraction done; may be empty.
    std::function<void(double fraction, uint64_t rays)> progress;
    // Which tiles to render (of TileGrid(width, height, tileSize)): when set,
    // each worker calls it for its next tile index until it returns -1 (it
    // must be thread-safe); otherwise every tile once. Not with a time budget.
    std::function<int()> nextTile;
    // For progress with nextTile: of tileTotal tiles (0: the whole grid),
    // tilesDoneBefore were finished before this render started.
    int tileTotal = 0;
    int tilesDoneBefore = 0;
    // When set and true, workers take no new tile and drop the tile in hand:
    // an interrupted render's finished tiles are all whole.
    const std::atomic<bool> *cancel = nullptr;
    // A pinhole's 4x2 pixel blocks whose camera rays provably all miss take
    // the integrator's miss colour (Integrator::missColor) without tracing:
    // the same image, bit for bit. Off only to test that.
    bool cullMissingBlocks = true;
};

struct RenderStatistics {
    uint64_t rays = 0;
    uint64_t badSamples = 0;  // NaN or Inf samples dropped
    uint64_t missedBlocks = 0;  // blocks whose camera rays were known to miss (cullMissingBlocks)
    int threads = 0;
    double seconds = 0;
    int maxSamplesPerPixel = 0;  // the most samples any pixel took
    double meanSamplesPerPixel = 0;
    int passes = 1;
};

// The sample counts at which a timed render ends a pass and adaptive
// sampling decides: 1, 2, 4, 8, 16, then every 16 up to 512, then in steps
// of 1/32 to 1/16 of the count so far; never past maxSamples.
int nextCheckpoint(int samples, int maxSamples);
constexpr int kFirstAdaptiveCheckpoint = 16;

// A finished tile: its index in the TileGrid, its bounds, linear radiance
// per pixel (the mean of its samples; a dropped NaN/Inf sample contributes
// nothing), 3 floats a pixel, and each pixel's sample count, row-major
// within the tile. Called from the worker threads, each tile once.
using TileSink = std::function<void(int index, const TileBounds &bounds, const float *rgb, const uint32_t *samples)>;

// Renders the scene's camera view tile by tile into `sink`.
void renderTiles(const Scene &scene, const Integrator &integrator, const RenderOptions &options,
                 const TileSink &sink, RenderStatistics *statistics);

// The rendered tiles as a film (all of them unless options.nextTile says
// otherwise).
Film renderFilm(const Scene &scene, const Integrator &integrator, const RenderOptions &options,
                RenderStatistics *statistics);

// The whole view as linear radiance.
RgbImage render(const Scene &scene, const Integrator &integrator, const RenderOptions &options,
                RenderStatistics *statistics);

// The whole view as the 8-bit image of PPM/PNG output, tone mapped by the
// workers as tiles finish: no full-size float image is ever made (on a VM
// first touching 11 MB of it costs ~6 ms).
Rgb8Image renderDisplay(const Scene &scene, const Integrator &integrator, const RenderOptions &options,
                        RenderStatistics *statistics);

}  // namespace rt
