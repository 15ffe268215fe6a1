#include "ray_sets.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>

#include "raytracer/io/obj_loader.h"

namespace rt::bench {

Scene loadMeshScene(const std::string &objPath) {
    ObjMesh mesh = loadObj(objPath);
    Scene scene;
    scene.materials.emplace_back();
    scene.triangles.reserve(mesh.triangles.size());
    for (const ObjMesh::Triangle &t : mesh.triangles) {
        const Vec3 &v0 = mesh.positions[t.position[0]];
        const Vec3 &v1 = mesh.positions[t.position[1]];
        const Vec3 &v2 = mesh.positions[t.position[2]];
        if (isDegenerateTriangle(v0, v1, v2)) continue;
        scene.triangles.push_back(TriangleGeometry::fromVertices(v0, v1, v2));
    }
    scene.triangleShading.resize(scene.triangles.size());
    return scene;
}

Aabb meshBounds(const Scene &scene) {
    Aabb b;
    for (const TriangleGeometry &t : scene.triangles) b.extend(t.bounds());
    return b;
}

std::vector<BenchRay> primaryRays(const Aabb &bounds) {
    const Vec3 centre = bounds.centroid();
    const Vec3 toEye = normalize(Vec3(Float(0.55), Float(0.45), 1));
    const Vec3 forward = -toEye;
    const Vec3 right = normalize(cross(forward, Vec3(0, 1, 0)));
    const Vec3 up = cross(right, forward);
    const double tanY = std::tan(22.5 * 3.14159265358979323846 / 180);
    const double tanX = tanY * kWidth / kHeight;
    // A corner at (x, y) across and z along the view, seen from distance D,
    // is inside the shrunk frustum when |x| <= 0.97 tanX (D + z), likewise y.
    double distance = 0;
    for (int i = 0; i < 8; ++i) {
        Vec3 corner((i & 1) ? bounds.hi.x : bounds.lo.x, (i & 2) ? bounds.hi.y : bounds.lo.y,
                    (i & 4) ? bounds.hi.z : bounds.lo.z);
        Vec3 q = corner - centre;
        double x = dot(q, right), y = dot(q, up), z = dot(q, forward);
        distance = std::max(distance, std::abs(x) / (0.97 * tanX) - z);
        distance = std::max(distance, std::abs(y) / (0.97 * tanY) - z);
    }
    const Vec3 eye = centre + toEye * Float(distance);
    std::vector<BenchRay> rays;
    rays.reserve(size_t(kWidth) * kHeight);
    for (int py = 0; py < kHeight; ++py)
        for (int px = 0; px < kWidth; ++px) {
            double sx = (2 * (px + 0.5) / kWidth - 1) * tanX;
            double sy = (1 - 2 * (py + 0.5) / kHeight) * tanY;
            Vec3 d = normalize(forward + right * Float(sx) + up * Float(sy));
            rays.push_back({Ray{eye, d}, kInfinity});
        }
    return rays;
}

namespace {

// SplitMix64's finaliser: two uniform numbers per pixel, independent of
// thread count and order.
uint64_t mix(uint64_t z) {
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}
double uniform(uint64_t bits) { return double(bits >> 11) * (1.0 / 9007199254740992.0); }

}  // namespace

RaySets makeRaySets(const Scene &scene) {
    RaySets sets;
    const Aabb bounds = meshBounds(scene);
    const Float diagonal = length(bounds.diagonal());
    const Vec3 light = bounds.centroid() + normalize(Vec3(Float(-0.45), 1, Float(0.55))) * (Float(0.9) * diagonal);
    sets.primary = primaryRays(bounds);
    for (size_t i = 0; i < sets.primary.size(); ++i) {
        const Ray &ray = sets.primary[i].ray;
        Hit hit;
        if (!scene.intersect(ray, kInfinity, &hit)) continue;
        const TriangleGeometry &g = scene.triangles[primitiveIndex(hit.primitive)];
        Vec3 n = g.geometricNormal();
        if (dot(n, ray.d) > 0) n = -n;  // toward the camera
        Vec3 p = g.v0 + g.e1 * hit.b1 + g.e2 * hit.b2;
        Vec3 origin = p + n * (Float(1e-4) * diagonal);
        // Cosine-distributed about n (Malley's method, pbrt-v4 13.6.3).
        uint64_t h = mix(i * 2 + 0x9e3779b97f4a7c15ull);
        double u1 = uniform(h), u2 = uniform(mix(h + 1));
        double r = std::sqrt(u1), phi = 2 * 3.14159265358979323846 * u2;
        Vec3 a = std::abs(n.x) > Float(0.9) ? Vec3(0, 1, 0) : Vec3(1, 0, 0);
        Vec3 tangent = normalize(cross(a, n)), bitangent = cross(n, tangent);
        Vec3 d = tangent * Float(r * std::cos(phi)) + bitangent * Float(r * std::sin(phi)) +
                 n * Float(std::sqrt(std::max(0.0, 1 - u1)));
        sets.bounce.push_back({Ray{origin, normalize(d)}, kInfinity});
        Vec3 toLight = light - origin;
        Float distance = length(toLight);
        sets.shadow.push_back({Ray{origin, toLight / distance}, distance});
    }
    return sets;
}

double measureMrays(size_t count, int threads, const std::function<void(size_t, size_t)> &trace) {
    constexpr size_t kChunk = 1024;
    auto runOnce = [&] {
        std::atomic<size_t> next{0};
        auto worker = [&] {
            for (;;) {
                size_t begin = next.fetch_add(kChunk);
                if (begin >= count) return;
                trace(begin, std::min(count, begin + kChunk));
            }
        };
        auto start = std::chrono::steady_clock::now();
        std::vector<std::thread> pool;
        for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
        worker();
        for (std::thread &t : pool) t.join();
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    };
    runOnce();  // warm-up: caches, page faults, frequency
    std::vector<double> seconds;
    for (int run = 0; run < kTimedRuns; ++run) seconds.push_back(runOnce());
    std::sort(seconds.begin(), seconds.end());
    return double(count) / seconds[seconds.size() / 2] / 1e6;
}

}  // namespace rt::bench
