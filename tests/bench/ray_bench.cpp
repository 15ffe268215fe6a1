// Ray throughput of our BVH on one OBJ mesh: primary, bounce and shadow
// rays (ray_sets.h), single rays, on 1 and 2 threads. Prints name=value
// lines; embree_bench prints the same lines for Embree.
//   ray_bench MESH.obj
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>
#include <vector>

#include "ray_sets.h"

using namespace rt;
using namespace rt::bench;

int main(int argc, char **argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: %s MESH.obj\n", argv[0]);
        return 2;
    }
    try {
        Scene scene = loadMeshScene(argv[1]);
        // Build three times; the median is the figure.
        std::vector<double> buildMs;
        for (int i = 0; i < 3; ++i) {
            auto start = std::chrono::steady_clock::now();
            scene.build();
            std::chrono::duration<double, std::milli> elapsed = std::chrono::steady_clock::now() - start;
            buildMs.push_back(elapsed.count());
        }
        std::sort(buildMs.begin(), buildMs.end());
        RaySets sets = makeRaySets(scene);

        std::atomic<size_t> sink{0};  // keeps the traversals from being optimised away
        // Closest-hit queries over one ray set.
        auto closest = [&](const auto &rays) {
            return [&](size_t begin, size_t end) {
                size_t hits = 0;
                for (size_t i = begin; i < end; ++i) {
                    Hit hit;
                    hits += scene.intersect(rays[i].ray, rays[i].tMax, &hit);
                }
                sink += hits;
            };
        };
        auto primary = closest(sets.primary);
        auto bounce = closest(sets.bounce);
        auto shadow = [&](size_t begin, size_t end) {
            size_t hits = 0;
            for (size_t i = begin; i < end; ++i) hits += scene.occluded(sets.shadow[i].ray, sets.shadow[i].tMax);
            sink += hits;
        };

        std::printf("triangles=%zu\n", scene.triangles.size());
        std::printf("build_ms=%.1f\n", buildMs[1]);
        std::printf("bytes_per_triangle=%.1f\n", double(scene.bvh().memoryBytes()) / double(scene.triangles.size()));
        for (int threads : {1, 2}) {
            std::printf("primary_mrays_%dt=%.2f\n", threads, measureMrays(sets.primary.size(), threads, primary));
            std::printf("bounce_mrays_%dt=%.2f\n", threads, measureMrays(sets.bounce.size(), threads, bounce));
            std::printf("shadow_mrays_%dt=%.2f\n", threads, measureMrays(sets.shadow.size(), threads, shadow));
            std::fflush(stdout);
        }
        if (sink.load() == 0) std::fprintf(stderr, "ray_bench: no ray hit anything\n");
        return 0;
    } catch (const std::exception &e) {
        std::fprintf(stderr, "ray_bench: %s\n", e.what());
        return 1;
    }
}
