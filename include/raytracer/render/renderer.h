// The parallel pixel loop: tiles handed out by an atomic counter, every
// pixel written once, random numbers a pure function of (seed, pixel, sample).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>

#include "raytracer/io/image.h"
#include "raytracer/render/integrator.h"

namespace rt {

struct RenderOptions {
    int samplesPerPixel = 1;
    int threads = 0;  // 0: all hardware threads
    uint64_t seed = 0;
    int tileSize = 16;
    // Called from the rendering thread that owns progress reporting, roughly
    // every 100 ms, with the fraction done; may be empty.
    std::function<void(double fraction, uint64_t rays)> progress;
};

struct RenderStatistics {
    uint64_t rays = 0;
    uint64_t badSamples = 0;  // NaN or Inf samples dropped
    int threads = 0;
    double seconds = 0;
};

// Renders the scene's camera view. Returns linear radiance per pixel (the
// mean of its samples; a dropped NaN/Inf sample contributes nothing).
RgbImage render(const Scene &scene, const Integrator &integrator, const RenderOptions &options,
                RenderStatistics *statistics);

}  // namespace rt
