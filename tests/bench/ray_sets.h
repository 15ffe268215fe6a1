// The ray sets of the throughput benchmark (issue "ray-throughput
// benchmark"), shared by ray_bench and embree_bench so both trace exactly
// the same rays, and the timing harness they both use.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "raytracer/scene/scene.h"

namespace rt::bench {

constexpr int kWidth = 1920;
constexpr int kHeight = 1080;
constexpr int kTimedRuns = 9;  // medians steadier than 5 on a shared VM

struct BenchRay {
    Ray ray;
    Float tMax;
};

struct RaySets {
    std::vector<BenchRay> primary;  // one per pixel, scanline order
    std::vector<BenchRay> bounce;   // one per primary hit
    std::vector<BenchRay> shadow;   // one per primary hit, toward the light
};

// The mesh's triangles as a scene (degenerate ones dropped, as the scene
// loader does), with one material. Throws InputError for a bad file.
Scene loadMeshScene(const std::string &objPath);

// The pinhole camera rays: vertical fov 45 degrees, up +y, looking at the
// box centre from direction normalize(0.55, 0.45, 1), at the smallest
// distance where the 8 box corners fit in the frustum shrunk to 97%.
std::vector<BenchRay> primaryRays(const Aabb &bounds);

// Bounce and shadow rays from the primary hits found with `scene` (built).
RaySets makeRaySets(const Scene &scene);

// Runs `trace(begin, end)` over [0, count) on `threads` threads, chunks
// handed out by an atomic counter; returns the median Mrays/s of
// kTimedRuns runs after one warm-up run.
double measureMrays(size_t count, int threads, const std::function<void(size_t, size_t)> &trace);

Aabb meshBounds(const Scene &scene);

}  // namespace rt::bench
