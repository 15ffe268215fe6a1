// The ray_bench ray sets through Embree 3 (rtcIntersect1 / rtcOccluded1,
// single rays, RTC_BUILD_QUALITY_MEDIUM), printing the same name=value
// lines, so the two can be compared on one machine in one run. Built only
// when CMake finds Embree 3. The ray sets come from our BVH's primary hits
// (ray_sets.h), so both libraries trace the same rays.
//   embree_bench MESH.obj
#include <embree3/rtcore.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>
#include <vector>

#include "ray_sets.h"

using namespace rt;
using namespace rt::bench;

namespace {

std::atomic<long long> gEmbreeBytes{0};

bool countBytes(void *, ssize_t bytes, bool) {
    gEmbreeBytes += bytes;
    return true;
}

RTCScene buildEmbreeScene(RTCDevice device, const Scene &mesh) {
    RTCScene scene = rtcNewScene(device);
    rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_MEDIUM);
    RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetGeometryBuildQuality(geometry, RTC_BUILD_QUALITY_MEDIUM);
    size_t n = mesh.triangles.size();
    // Shared buffers: Embree does not count them, as we do not count the
    // scene's own triangle array.
    static std::vector<float> vertices;
    static std::vector<unsigned> indices;
    vertices.assign(9 * n + 3, 0.0f);  // + 3: Embree reads 16 bytes at the last vertex
    indices.resize(3 * n);
    for (size_t i = 0; i < n; ++i) {
        const TriangleGeometry &g = mesh.triangles[i];
        Vec3 v[3] = {g.v0, g.v0 + g.e1, g.v0 + g.e2};
        for (int c = 0; c < 3; ++c) {
            for (int a = 0; a < 3; ++a) vertices[9 * i + 3 * size_t(c) + size_t(a)] = float(v[c][a]);
            indices[3 * i + size_t(c)] = unsigned(3 * i + size_t(c));
        }
    }
    rtcSetSharedGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, vertices.data(), 0,
                               3 * sizeof(float), 3 * n);
    rtcSetSharedGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, indices.data(), 0,
                               3 * sizeof(unsigned), n);
    rtcCommitGeometry(geometry);
    rtcAttachGeometry(scene, geometry);
    rtcReleaseGeometry(geometry);
    return scene;
}

}  // namespace

int main(int argc, char **argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: %s MESH.obj\n", argv[0]);
        return 2;
    }
    try {
        Scene mesh = loadMeshScene(argv[1]);
        mesh.build();
        RaySets sets = makeRaySets(mesh);

        RTCDevice device = rtcNewDevice(nullptr);
        if (!device) {
            std::fprintf(stderr, "embree_bench: rtcNewDevice failed\n");
            return 1;
        }
        rtcSetDeviceMemoryMonitorFunction(device, countBytes, nullptr);
        std::vector<double> buildMs;
        RTCScene scene = nullptr;
        long long sceneBytes = 0;
        for (int i = 0; i < 3; ++i) {
            if (scene) rtcReleaseScene(scene);
            long long before = gEmbreeBytes.load();
            scene = buildEmbreeScene(device, mesh);
            auto start = std::chrono::steady_clock::now();
            rtcCommitScene(scene);
            std::chrono::duration<double, std::milli> elapsed = std::chrono::steady_clock::now() - start;
            buildMs.push_back(elapsed.count());
            sceneBytes = gEmbreeBytes.load() - before;
        }
        std::sort(buildMs.begin(), buildMs.end());

        std::atomic<size_t> sink{0};
        auto closest = [&](const std::vector<BenchRay> &set) {
            const std::vector<BenchRay> *rays = &set;
            return [rays, scene, &sink](size_t begin, size_t end) {
                RTCIntersectContext context;
                rtcInitIntersectContext(&context);
                size_t hits = 0;
                for (size_t i = begin; i < end; ++i) {
                    const BenchRay &r = (*rays)[i];
                    RTCRayHit rh;
                    rh.ray.org_x = r.ray.o.x;
                    rh.ray.org_y = r.ray.o.y;
                    rh.ray.org_z = r.ray.o.z;
                    rh.ray.dir_x = r.ray.d.x;
                    rh.ray.dir_y = r.ray.d.y;
                    rh.ray.dir_z = r.ray.d.z;
                    rh.ray.tnear = 0;
                    rh.ray.tfar = float(r.tMax);
                    rh.ray.time = 0;
                    rh.ray.mask = ~0u;
                    rh.ray.id = 0;
                    rh.ray.flags = 0;
                    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
                    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
                    rtcIntersect1(scene, &context, &rh);
                    hits += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
                }
                sink += hits;
            };
        };
        auto shadow = [&](size_t begin, size_t end) {
            RTCIntersectContext context;
            rtcInitIntersectContext(&context);
            size_t hits = 0;
            for (size_t i = begin; i < end; ++i) {
                const BenchRay &r = sets.shadow[i];
                RTCRay ray;
                ray.org_x = r.ray.o.x;
                ray.org_y = r.ray.o.y;
                ray.org_z = r.ray.o.z;
                ray.dir_x = r.ray.d.x;
                ray.dir_y = r.ray.d.y;
                ray.dir_z = r.ray.d.z;
                ray.tnear = 0;
                ray.tfar = float(r.tMax);
                ray.time = 0;
                ray.mask = ~0u;
                ray.id = 0;
                ray.flags = 0;
                rtcOccluded1(scene, &context, &ray);
                hits += ray.tfar < 0;
            }
            sink += hits;
        };

        std::printf("triangles=%zu\n", mesh.triangles.size());
        std::printf("build_ms=%.1f\n", buildMs[1]);
        std::printf("bytes_per_triangle=%.1f\n", double(sceneBytes) / double(mesh.triangles.size()));
        for (int threads : {1, 2}) {
            std::printf("primary_mrays_%dt=%.2f\n", threads,
                        measureMrays(sets.primary.size(), threads, closest(sets.primary)));
            std::printf("bounce_mrays_%dt=%.2f\n", threads,
                        measureMrays(sets.bounce.size(), threads, closest(sets.bounce)));
            std::printf("shadow_mrays_%dt=%.2f\n", threads, measureMrays(sets.shadow.size(), threads, shadow));
            std::fflush(stdout);
        }
        rtcReleaseScene(scene);
        rtcReleaseDevice(device);
        if (sink.load() == 0) std::fprintf(stderr, "embree_bench: no ray hit anything\n");
        return 0;
    } catch (const std::exception &e) {
        std::fprintf(stderr, "embree_bench: %s\n", e.what());
        return 1;
    }
}
