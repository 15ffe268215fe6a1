// The BVH against brute force: every primitive tested with its own scalar
// intersector, on random rays over triangle soups, a tessellated sphere, a
// grid of coplanar shared-edge triangles and mixed scenes of spheres,
// cylinders and triangles. Closest hit and shadow (any-hit) answers must
// agree; rays start inside and outside the boxes, run parallel to the axes,
// and have very long and very short tMax. The batch walk (eight rays
// together) must give every ray the same answers, on random and on
// renderer-like coherent batches.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "raytracer/accel/bvh.h"
#include "raytracer/scene/scene.h"

namespace rt {
namespace {

// What the BVH must reproduce: the first of the closest hits in array order.
struct BruteForce {
    const Scene &scene;

    bool intersect(const Ray &ray, Float tMax, Hit *hit) const {
        bool found = false;
        auto consider = [&](bool hitIt, const Hit &candidate, uint32_t id) {
            if (!hitIt) return;
            *hit = candidate;
            hit->primitive = id;
            tMax = candidate.t;
            found = true;
        };
        for (size_t i = 0; i < scene.triangles.size(); ++i) {
            Hit c;
            bool h = scene.triangles[i].intersect(ray, tMax, &c.t, &c.b1, &c.b2);
            consider(h, c, makePrimitiveId(PrimitiveKind::Triangle, uint32_t(i)));
        }
        for (size_t i = 0; i < scene.spheres.size(); ++i) {
            Hit c;
            bool h = scene.spheres[i].intersect(ray, tMax, &c.t);
            consider(h, c, makePrimitiveId(PrimitiveKind::Sphere, uint32_t(i)));
        }
        for (size_t i = 0; i < scene.cylinders.size(); ++i) {
            Hit c;
            bool h = scene.cylinders[i].intersect(ray, tMax, &c.t, &c.b1);
            consider(h, c, makePrimitiveId(PrimitiveKind::Cylinder, uint32_t(i)));
        }
        return found;
    }
};

Aabb sceneBounds(const Scene &scene) {
    Aabb b;
    for (const TriangleGeometry &t : scene.triangles) b.extend(t.bounds());
    for (const Sphere &s : scene.spheres) b.extend(s.bounds());
    for (const Cylinder &c : scene.cylinders) b.extend(c.bounds());
    return b;
}

struct RayCase {
    Ray ray;
    Float tMax;
};

// Origins in (and a little around) the scene's box; directions uniform,
// one in five with one or two components exactly zero (either sign); tMax
// infinite, huge, moderate or very short.
std::vector<RayCase> randomRays(const Aabb &bounds, int count, uint32_t seed, Float planeY = kInfinity) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> unit(0, 1);
    Vec3 lo = bounds.lo - bounds.diagonal() * Float(0.25), extent = bounds.diagonal() * Float(1.5);
    Float diagonal = length(bounds.diagonal());
    std::vector<RayCase> rays;
    rays.reserve(size_t(count));
    for (int i = 0; i < count; ++i) {
        RayCase c;
        c.ray.o = lo + extent * Vec3(Float(unit(rng)), Float(unit(rng)), Float(unit(rng)));
        Vec3 d;
        do {
            d = Vec3(Float(unit(rng) * 2 - 1), Float(unit(rng) * 2 - 1), Float(unit(rng) * 2 - 1));
        } while (lengthSquared(d) > 1 || lengthSquared(d) < Float(1e-4));
        int kind = i % 10;
        if (kind == 0) d[int(unit(rng) * 3) % 3] = unit(rng) < 0.5 ? Float(0) : Float(-0.0);
        if (kind == 1) {
            int keep = int(unit(rng) * 3) % 3;
            for (int a = 0; a < 3; ++a)
                if (a != keep) d[a] = unit(rng) < 0.5 ? Float(0) : Float(-0.0);
        }
        // Rays in the plane of a flat grid, and rays along its axes.
        if (kind == 2 && std::isfinite(planeY)) {
            c.ray.o.y = planeY;
            d.y = 0;
            if (lengthSquared(d) == 0) d.x = 1;
        }
        c.ray.d = normalize(d);
        int range = (i / 10) % 4;
        c.tMax = range == 0 ? kInfinity
                 : range == 1 ? Float(1e30)
                 : range == 2 ? diagonal * Float(unit(rng))
                              : diagonal * Float(1e-3 * unit(rng));
        rays.push_back(c);
    }
    return rays;
}

// Checks one BVH answer (closest hit `a` with `actual`, and `occluded`)
// against brute force's for the same ray; returns whether all agree.
bool agreesWithBruteForce(bool e, const Hit &expected, bool a, const Hit &actual, bool occluded) {
    bool ok = true;
    EXPECT_EQ(a, e) << (ok = false, "closest-hit hit/miss differs");
    EXPECT_EQ(occluded, e) << (ok = false, "occluded differs");
    if (a && e) {
        double scale = std::max(1.0, double(std::abs(expected.t)));
        EXPECT_NEAR(actual.t, expected.t, 1e-5 * scale) << (ok = false, "t differs");
        // The same primitive, unless two primitives are hit at the same t.
        // Barycentrics: grazing hits (small det) lose a few bits more than t
        // between the packet and the scalar test (measured up to 1.4e-4).
        if (actual.primitive == expected.primitive) {
            if (primitiveKind(actual.primitive) == PrimitiveKind::Triangle) {
                EXPECT_NEAR(actual.b1, expected.b1, 3e-4) << (ok = false, "b1 differs");
                EXPECT_NEAR(actual.b2, expected.b2, 3e-4) << (ok = false, "b2 differs");
            }
            if (primitiveKind(actual.primitive) == PrimitiveKind::Cylinder) {
                EXPECT_EQ(actual.b1, expected.b1) << (ok = false, "cylinder part differs");
            }
        }
        // Otherwise two primitives tie at this t, which the check of t covers.
    }
    return ok;
}

::testing::Message describe(size_t i, const RayCase &c) {
    return ::testing::Message() << "ray " << i << " o=(" << c.ray.o.x << ", " << c.ray.o.y << ", " << c.ray.o.z
                                << ") d=(" << c.ray.d.x << ", " << c.ray.d.y << ", " << c.ray.d.z
                                << ") tMax=" << c.tMax;
}

// Runs every ray through the scene's BVH, one by one and in batches of up
// to kRayBatch (consecutive rays; some batches with lanes left out), and
// through brute force; returns the number of closest hits, so a test can
// check that it exercised hits.
int compareWithBruteForce(const Scene &scene, const std::vector<RayCase> &rays) {
    BruteForce brute{scene};
    std::vector<Hit> expected(rays.size());
    std::vector<char> expectedHit(rays.size());
    for (size_t i = 0; i < rays.size(); ++i) expectedHit[i] = brute.intersect(rays[i].ray, rays[i].tMax, &expected[i]);

    int hits = 0, mismatches = 0;
    for (size_t i = 0; i < rays.size() && mismatches < 10; ++i) {
        const RayCase &c = rays[i];
        Hit actual;
        bool a = scene.intersect(c.ray, c.tMax, &actual);
        bool occluded = scene.occluded(c.ray, c.tMax);
        SCOPED_TRACE(describe(i, c));
        if (!agreesWithBruteForce(expectedHit[i], expected[i], a, actual, occluded)) ++mismatches;
        hits += a && expectedHit[i];
    }
    EXPECT_EQ(mismatches, 0);

    mismatches = 0;
    for (size_t first = 0; first < rays.size() && mismatches < 10; first += kRayBatch) {
        size_t count = std::min(rays.size() - first, size_t(kRayBatch));
        Ray batch[kRayBatch];
        Float tMax[kRayBatch];
        Hit batchHits[kRayBatch];
        uint32_t active = (1u << count) - 1;
        // Every third batch leaves some lanes out (never all of them).
        if ((first / kRayBatch) % 3 == 1) active &= uint32_t(first * 2654435761u >> 7) | 1u;
        for (size_t k = 0; k < count; ++k) {
            batch[k] = rays[first + k].ray;
            tMax[k] = rays[first + k].tMax;
        }
        uint32_t hitMask = scene.intersectBatch(batch, tMax, active, batchHits);
        uint32_t blockedMask = scene.occludedBatch(batch, tMax, active);
        EXPECT_EQ(hitMask & ~active, 0u) << "a lane left out reports a hit";
        EXPECT_EQ(blockedMask & ~active, 0u) << "a lane left out reports a blocker";
        for (size_t k = 0; k < count; ++k) {
            if (!(active >> k & 1)) continue;
            size_t i = first + k;
            SCOPED_TRACE(describe(i, rays[i]) << " (batch lane " << k << ")");
            if (!agreesWithBruteForce(expectedHit[i], expected[i], hitMask >> k & 1, batchHits[k], blockedMask >> k & 1))
                ++mismatches;
        }
    }
    EXPECT_EQ(mismatches, 0) << "in batches";
    return hits;
}

// Batches as the renderer makes them: the camera rays of 4x2 pixel blocks
// (one origin, nearly equal directions) and shadow rays from nearby points
// to one light, over a grid that covers the scene's box.
std::vector<RayCase> coherentRays(const Aabb &bounds, int blocks, uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> unit(0, 1);
    Vec3 centre = (bounds.lo + bounds.hi) * Float(0.5);
    Float diagonal = length(bounds.diagonal());
    Vec3 eye = centre + normalize(Vec3(Float(0.55), Float(0.45), 1)) * (diagonal * Float(1.2));
    Vec3 light = centre + normalize(Vec3(Float(-0.45), 1, Float(0.55))) * (diagonal * Float(0.9));
    std::vector<RayCase> rays;
    for (int b = 0; b < blocks; ++b) {
        Vec3 target = bounds.lo + bounds.diagonal() * Vec3(Float(unit(rng)), Float(unit(rng)), Float(unit(rng)));
        Float pixel = diagonal * Float(0.002);
        bool shadow = b % 2 == 1;
        for (int k = 0; k < kRayBatch; ++k) {
            Vec3 p = target + Vec3(Float(k % 4), Float(k / 4), 0) * pixel;
            RayCase c;
            c.ray.o = shadow ? p : eye;
            Vec3 d = shadow ? light - p : p - eye;
            c.ray.d = normalize(d);
            c.tMax = shadow ? length(d) : kInfinity;
            rays.push_back(c);
        }
    }
    return rays;
}

TriangleGeometry randomTriangle(std::mt19937 &rng, Float size) {
    std::uniform_real_distribution<Float> unit(0, 1), offset(-size, size);
    for (;;) {
        Vec3 v0(unit(rng), unit(rng), unit(rng));
        Vec3 v1 = v0 + Vec3(offset(rng), offset(rng), offset(rng));
        Vec3 v2 = v0 + Vec3(offset(rng), offset(rng), offset(rng));
        if (!isDegenerateTriangle(v0, v1, v2)) return TriangleGeometry::fromVertices(v0, v1, v2);
    }
}

void addTriangle(Scene *scene, const TriangleGeometry &g) {
    scene->triangles.push_back(g);
    scene->triangleShading.emplace_back();
}

Scene sceneWithMaterial() {
    Scene scene;
    scene.materials.emplace_back();
    return scene;
}

void addSphereMesh(Scene *scene, Vec3 center, Float radius, int rings, int segments) {
    auto point = [&](int ring, int segment) {
        Float theta = kPi * Float(ring) / Float(rings), phi = 2 * kPi * Float(segment) / Float(segments);
        Vec3 unit(std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi));
        return center + unit * radius;
    };
    for (int r = 0; r < rings; ++r)
        for (int s = 0; s < segments; ++s) {
            Vec3 a = point(r, s), b = point(r + 1, s), c = point(r + 1, s + 1), d = point(r, s + 1);
            if (r != rings - 1) addTriangle(scene, TriangleGeometry::fromVertices(a, b, c));
            if (r != 0) addTriangle(scene, TriangleGeometry::fromVertices(a, c, d));
        }
}

TEST(BvhVsBruteForce, RandomTriangleSoup) {
    Scene scene = sceneWithMaterial();
    std::mt19937 rng(11);
    for (int i = 0; i < 3000; ++i) addTriangle(&scene, randomTriangle(rng, Float(0.08)));
    // A few long slivers across the whole volume.
    for (int i = 0; i < 50; ++i) addTriangle(&scene, randomTriangle(rng, Float(0.8)));
    scene.build();
    EXPECT_EQ(scene.primitiveCount(), 3050u);
    EXPECT_GT(compareWithBruteForce(scene, randomRays(sceneBounds(scene), 30000, 1)), 2000);
}

TEST(BvhVsBruteForce, TessellatedSphere) {
    Scene scene = sceneWithMaterial();
    addSphereMesh(&scene, Vec3(1, -2, 3), 2, 48, 96);
    scene.build();
    EXPECT_GT(compareWithBruteForce(scene, randomRays(sceneBounds(scene), 25000, 2)), 3000);
}

TEST(BvhVsBruteForce, CoplanarGridWithSharedEdges) {
    Scene scene = sceneWithMaterial();
    const int n = 48;
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
            Vec3 a(Float(i), 0, Float(j)), b(Float(i + 1), 0, Float(j)), c(Float(i + 1), 0, Float(j + 1)),
                d(Float(i), 0, Float(j + 1));
            addTriangle(&scene, TriangleGeometry::fromVertices(a, b, c));
            addTriangle(&scene, TriangleGeometry::fromVertices(a, c, d));
        }
    // A second, smaller grid standing upright through the first.
    for (int i = 0; i < 16; ++i)
        for (int j = 0; j < 16; ++j) {
            Vec3 a(Float(8 + i), Float(j) - 8, 20), b(Float(9 + i), Float(j) - 8, 20);
            Vec3 c(Float(9 + i), Float(j) - 7, 20);
            addTriangle(&scene, TriangleGeometry::fromVertices(a, b, c));
        }
    scene.build();
    Aabb bounds = sceneBounds(scene);
    EXPECT_GT(compareWithBruteForce(scene, randomRays(bounds, 25000, 3, 0)), 1500);
}

// Spheres, cylinders (one in five upright) and small triangles in [0, 4]^3.
Scene mixedScene(int spheres, int cylinders, int triangles, unsigned seed) {
    Scene scene = sceneWithMaterial();
    std::mt19937 rng(seed);
    std::uniform_real_distribution<Float> unit(0, 1);
    for (int i = 0; i < spheres; ++i) {
        Sphere s;
        s.center = Vec3(unit(rng), unit(rng), unit(rng)) * Float(4);
        s.radius = Float(0.02) + Float(0.2) * unit(rng);
        scene.spheres.push_back(s);
    }
    for (int i = 0; i < cylinders; ++i) {
        Cylinder c;
        c.center = Vec3(unit(rng), unit(rng), unit(rng)) * Float(4);
        c.axis = normalize(Vec3(unit(rng) - Float(0.5), unit(rng) - Float(0.5), unit(rng) - Float(0.5)));
        if (i % 5 == 0) c.axis = Vec3(0, 1, 0);  // axis-aligned, as scenes usually have them
        c.radius = Float(0.03) + Float(0.15) * unit(rng);
        c.halfHeight = Float(0.05) + Float(0.3) * unit(rng);
        scene.cylinders.push_back(c);
    }
    for (int i = 0; i < triangles; ++i) {
        TriangleGeometry g = randomTriangle(rng, Float(0.05));
        addTriangle(&scene, {g.v0 * Float(4), g.e1 * Float(4), g.e2 * Float(4)});
    }
    return scene;
}

TEST(BvhVsBruteForce, MixedSpheresCylindersTriangles) {
    Scene scene = mixedScene(150, 100, 1500, 5);
    addSphereMesh(&scene, Vec3(2, 2, 2), Float(0.7), 16, 32);
    scene.build();
    EXPECT_GT(compareWithBruteForce(scene, randomRays(sceneBounds(scene), 25000, 4)), 3000);
}

TEST(BvhVsBruteForce, CoherentBatches) {
    Scene scene = sceneWithMaterial();
    addSphereMesh(&scene, Vec3(0, 0, 0), 1, 40, 80);
    for (int i = 0; i < 30; ++i) {
        Sphere s;
        s.center = Vec3(Float(i % 6) - Float(2.5), Float(i / 6) * Float(0.3) - Float(0.6), Float(1.3));
        s.radius = Float(0.12);
        scene.spheres.push_back(s);
    }
    Cylinder c;
    c.center = Vec3(0, Float(-1.2), 0);
    c.axis = Vec3(0, 1, 0);
    c.radius = Float(1.5);
    c.halfHeight = Float(0.05);
    scene.cylinders.push_back(c);
    scene.build();
    EXPECT_GT(compareWithBruteForce(scene, coherentRays(sceneBounds(scene), 4000, 8)), 8000);
}

TEST(BvhBuild, NextFloatMatchesNextafter) {
    std::mt19937 rng(9);
    std::vector<float> values = {0.0f, -0.0f, 1.0f, -1.0f, std::numeric_limits<float>::denorm_min(),
                                 -std::numeric_limits<float>::denorm_min(), std::numeric_limits<float>::max(),
                                 -std::numeric_limits<float>::max(), std::numeric_limits<float>::min(),
                                 HUGE_VALF, -HUGE_VALF};
    for (int i = 0; i < 10000; ++i) {
        uint32_t bits = rng();
        float v;
        std::memcpy(&v, &bits, sizeof v);
        if (std::isfinite(v)) values.push_back(v);
    }
    for (float v : values) {
        float up = nextFloatUp(v), down = nextFloatDown(v);
        float expectedUp = std::nextafter(v, HUGE_VALF), expectedDown = std::nextafter(v, -HUGE_VALF);
        // Bit for bit (so +0 and -0 count as different).
        ASSERT_EQ(std::memcmp(&up, &expectedUp, sizeof up), 0) << v;
        ASSERT_EQ(std::memcmp(&down, &expectedDown, sizeof down), 0) << v;
    }
}

// Rays aimed exactly at the shared vertices and edges of a heightfield hit
// two to six triangles at the same t. Hits are ordered by (t, id), so a ray
// traced in a batch must get bit for bit what it gets alone, although its
// leaves are visited in another order there. (Brute force is no referee
// here: on an exact edge the scalar and the four-wide test may round the
// inside test differently.)
TEST(BvhVsBruteForce, TiesAtSharedEdgesAreBrokenByPrimitiveId) {
    Scene scene = sceneWithMaterial();
    const int n = 40;
    auto height = [](int i, int j) { return Float(0.15) * std::sin(Float(i) * Float(0.7)) * std::cos(Float(j) * Float(0.5)); };
    auto vertex = [&](int i, int j) { return Vec3(Float(i), height(i, j), Float(j)); };
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
            Vec3 a = vertex(i, j), b = vertex(i + 1, j), c = vertex(i + 1, j + 1), d = vertex(i, j + 1);
            addTriangle(&scene, TriangleGeometry::fromVertices(a, b, c));
            addTriangle(&scene, TriangleGeometry::fromVertices(a, c, d));
        }
    scene.build();
    std::mt19937 rng(21);
    std::uniform_real_distribution<double> unit(0, 1);
    int ties = 0, compared = 0;
    for (int batchIndex = 0; batchIndex < 4000; ++batchIndex) {
        Vec3 eye(Float(unit(rng) * n), Float(5 + 10 * unit(rng)), Float(unit(rng) * n));
        Ray rays[kRayBatch];
        Float tMax[kRayBatch];
        Hit batchHits[kRayBatch];
        // Odd batches aim at one 4x2 patch of vertices, so their rays share
        // leaves (and take the eight-rays-at-once triangle test).
        int i0 = 1 + int(unit(rng) * (n - 6)), j0 = 1 + int(unit(rng) * (n - 4));
        for (int k = 0; k < kRayBatch; ++k) {
            int i = 1 + int(unit(rng) * (n - 2)), j = 1 + int(unit(rng) * (n - 2));
            if (batchIndex % 2) i = i0 + k % 4, j = j0 + k / 4;
            // A vertex, or the midpoint of an edge or of a quad's diagonal.
            Vec3 target = vertex(i, j);
            int kind = int(unit(rng) * 4);
            if (kind == 1) target = (vertex(i, j) + vertex(i + 1, j)) * Float(0.5);
            if (kind == 2) target = (vertex(i, j) + vertex(i, j + 1)) * Float(0.5);
            if (kind == 3) target = (vertex(i, j) + vertex(i + 1, j + 1)) * Float(0.5);
            rays[k] = Ray{eye, normalize(target - eye)};
            tMax[k] = kInfinity;
        }
        uint32_t hitMask = scene.intersectBatch(rays, tMax, 0xFFu, batchHits);
        for (int k = 0; k < kRayBatch; ++k) {
            Hit single;
            bool a = scene.intersect(rays[k], kInfinity, &single);
            ASSERT_EQ(bool(hitMask >> k & 1), a);
            if (!a) continue;
            ++compared;
            ASSERT_EQ(batchHits[k].primitive, single.primitive) << "t " << batchHits[k].t << " vs " << single.t;
            ASSERT_EQ(std::memcmp(&batchHits[k].t, &single.t, sizeof(Float)), 0);
            ASSERT_EQ(std::memcmp(&batchHits[k].b1, &single.b1, sizeof(Float)), 0);
            ASSERT_EQ(std::memcmp(&batchHits[k].b2, &single.b2, sizeof(Float)), 0);
            // How many other triangles the ray meets at this very t.
            for (size_t p = 0; p < scene.triangles.size(); ++p) {
                Float t, b1, b2;
                if (uint32_t(p) != primitiveIndex(single.primitive) &&
                    scene.triangles[p].intersect(rays[k], kInfinity, &t, &b1, &b2) && t == single.t) {
                    ++ties;
                    break;
                }
            }
        }
    }
    EXPECT_GT(compared, 20000);  // some slip between triangles at a vertex (Moller-Trumbore is not watertight)
    EXPECT_GT(ties, 1000) << "the rays should meet shared edges at exactly equal t";
}

TEST(BvhBatch, TransposeBits) {
    std::mt19937_64 rng(3);
    for (int trial = 0; trial < 200; ++trial) {
        uint64_t m = rng(), t = transposeBits8x8(m);
        for (int r = 0; r < 8; ++r)
            for (int c = 0; c < 8; ++c) ASSERT_EQ(m >> (8 * r + c) & 1, t >> (8 * c + r) & 1) << r << "," << c;
    }
}

TEST(BvhVsBruteForce, SinglePrimitivesAndEmptyScene) {
    Scene empty = sceneWithMaterial();
    empty.build();
    Hit hit;
    EXPECT_FALSE(empty.intersect(Ray{Vec3(0), Vec3(0, 0, 1)}, kInfinity, &hit));
    EXPECT_FALSE(empty.occluded(Ray{Vec3(0), Vec3(0, 0, 1)}, kInfinity));

    Scene one = sceneWithMaterial();
    Sphere s;
    s.center = Vec3(0, 0, 5);
    one.spheres.push_back(s);
    one.build();
    ASSERT_TRUE(one.intersect(Ray{Vec3(0), Vec3(0, 0, 1)}, kInfinity, &hit));
    EXPECT_NEAR(hit.t, 4, 1e-5);
    EXPECT_EQ(hit.primitive, makePrimitiveId(PrimitiveKind::Sphere, 0));
    EXPECT_TRUE(one.occluded(Ray{Vec3(0), Vec3(0, 0, 1)}, 4.5));
    EXPECT_FALSE(one.occluded(Ray{Vec3(0), Vec3(0, 0, 1)}, 3.5));

    Scene tri = sceneWithMaterial();
    addTriangle(&tri, TriangleGeometry::fromVertices(Vec3(-1, -1, 2), Vec3(1, -1, 2), Vec3(0, 1, 2)));
    tri.build();
    ASSERT_TRUE(tri.intersect(Ray{Vec3(0), Vec3(0, 0, 1)}, kInfinity, &hit));
    EXPECT_NEAR(hit.t, 2, 1e-6);
    // (0, 0) = v0 + 0.25 e1 + 0.5 e2: b1 = 0.25, b2 = 0.5.
    EXPECT_NEAR(hit.b1, 0.25, 1e-6);
    EXPECT_NEAR(hit.b2, 0.5, 1e-6);
    EXPECT_EQ(hit.primitive, makePrimitiveId(PrimitiveKind::Triangle, 0));
    // t < tMax is strict, t > 0 too: a ray starting on the triangle misses it.
    EXPECT_FALSE(tri.intersect(Ray{Vec3(0), Vec3(0, 0, 1)}, 2, &hit));
    EXPECT_FALSE(tri.intersect(Ray{Vec3(0, 0, 2), Vec3(0, 0, 1)}, kInfinity, &hit));
}

// A closed room of five walls (two triangles each) and two spheres: the
// build leaves the root's slots for halves of its leaves, so that no leaf
// holds two walls (whose box would be the whole room, entered by every
// ray), and the answers stay those of brute force. Also a room of nine
// triangles alone, whose whole tree is at first one leaf.
void addRoom(Scene *scene) {
    auto wall = [&](Vec3 a, Vec3 b, Vec3 c, Vec3 d) {
        addTriangle(scene, TriangleGeometry::fromVertices(a, b, c));
        addTriangle(scene, TriangleGeometry::fromVertices(a, c, d));
    };
    wall(Vec3(-1, 0, -1), Vec3(1, 0, -1), Vec3(1, 0, 1), Vec3(-1, 0, 1));  // floor
    wall(Vec3(-1, 2, -1), Vec3(-1, 2, 1), Vec3(1, 2, 1), Vec3(1, 2, -1));  // ceiling
    wall(Vec3(-1, 0, 1), Vec3(1, 0, 1), Vec3(1, 2, 1), Vec3(-1, 2, 1));    // back
    wall(Vec3(-1, 0, -1), Vec3(-1, 0, 1), Vec3(-1, 2, 1), Vec3(-1, 2, -1));  // left
    wall(Vec3(1, 0, -1), Vec3(1, 2, -1), Vec3(1, 2, 1), Vec3(1, 0, 1));    // right
}

TEST(BvhBuild, EmptySlotsTakeHalvesOfLeaves) {
    Scene scene = sceneWithMaterial();
    addRoom(&scene);
    for (Vec3 c : {Vec3(-0.4f, 0.4f, 0.3f), Vec3(0.5f, 0.3f, -0.3f)}) {
        Sphere s;
        s.center = c;
        s.radius = Float(0.3);
        scene.spheres.push_back(s);
    }
    scene.build();
    const Bvh &bvh = scene.bvh();
    ASSERT_EQ(bvh.nodes().size(), 1u);
    int leaves = 0;
    for (int c = 0; c < kBranching; ++c) {
        const WideNode &root = bvh.nodes()[0];
        if (root.child[c] == kEmptyLeaf || isOtherLeaf(root.child[c])) continue;
        ++leaves;
        // One wall: flat along one axis.
        float flattest = HUGE_VALF;
        for (int a = 0; a < 3; ++a) flattest = std::min(flattest, root.bounds[2 * a + 1][c] - root.bounds[2 * a][c]);
        EXPECT_LT(flattest, 1e-5f) << "leaf " << c;
    }
    EXPECT_EQ(leaves, 5);
    EXPECT_GT(compareWithBruteForce(scene, randomRays(sceneBounds(scene), 20000, 8)), 5000);

    Scene alone = sceneWithMaterial();
    addRoom(&alone);
    alone.triangles.pop_back();
    alone.build();
    EXPECT_GT(compareWithBruteForce(alone, randomRays(sceneBounds(alone), 20000, 9)), 5000);
}

// Many primitives with one centroid (a stack of identical triangles) must
// still build a shallow tree and find the first of them.
TEST(BvhVsBruteForce, CoincidentPrimitives) {
    Scene scene = sceneWithMaterial();
    for (int i = 0; i < 1000; ++i)
        addTriangle(&scene, TriangleGeometry::fromVertices(Vec3(-1, -1, 3), Vec3(1, -1, 3), Vec3(0, 1, 3)));
    scene.build();
    Hit hit;
    ASSERT_TRUE(scene.intersect(Ray{Vec3(0), Vec3(0, 0, 1)}, kInfinity, &hit));
    EXPECT_NEAR(hit.t, 3, 1e-6);
    EXPECT_TRUE(scene.occluded(Ray{Vec3(0), Vec3(0, 0, 1)}, kInfinity));
}

// The any-hit query's filter (transmittance uses it to skip translucent
// surfaces): only accepted triangles block.
TEST(BvhVsBruteForce, OccludedWithFilter) {
    Scene scene = sceneWithMaterial();
    std::mt19937 rng(9);
    for (int i = 0; i < 2000; ++i) addTriangle(&scene, randomTriangle(rng, Float(0.1)));
    scene.build();
    auto accept = [](uint32_t id) { return primitiveIndex(id) % 3 == 0; };
    int blocked = 0;
    for (const RayCase &c : randomRays(sceneBounds(scene), 20000, 6)) {
        bool expected = false;
        for (size_t i = 0; i < scene.triangles.size() && !expected; ++i) {
            Float t, b1, b2;
            expected = i % 3 == 0 && scene.triangles[i].intersect(c.ray, c.tMax, &t, &b1, &b2);
        }
        bool actual = scene.bvh().occluded(
            c.ray, c.tMax, [](uint32_t, const Ray &, Float) { return false; }, accept);
        ASSERT_EQ(actual, expected);
        blocked += expected;
    }
    EXPECT_GT(blocked, 1000);
}


// Bvh::coneMissesAll, which lets the renderer skip a pinhole's blocks: when
// it says a pyramid from an apex meets no leaf's box, no ray from the apex
// inside the pyramid may hit anything. Random narrow and wide pyramids over
// spheres, cylinders and triangles; both answers must occur.
TEST(BvhCone, RuledOutPyramidsHoldNoHits) {
    Scene scene = mixedScene(40, 20, 300, 21);
    scene.build();
    std::mt19937 rng(22);
    std::uniform_real_distribution<Float> unit(0, 1);
    int ruledOut = 0, kept = 0;
    for (int trial = 0; trial < 400; ++trial) {
        // Apex around the scene, a random axis and a square pyramid about it.
        double apex[3], axis[3], u[3], v[3];
        for (int a = 0; a < 3; ++a) apex[a] = -2 + 8 * double(unit(rng));
        Vec3 w = normalize(Vec3(unit(rng) - Float(0.5), unit(rng) - Float(0.5), unit(rng) - Float(0.5)));
        Vec3 side = normalize(cross(w, std::abs(w.x) < Float(0.9) ? Vec3(1, 0, 0) : Vec3(0, 1, 0)));
        Vec3 up = cross(w, side);
        double halfWidth = trial % 2 ? 0.002 : 0.2 * double(unit(rng));
        for (int a = 0; a < 3; ++a) {
            axis[a] = double(w[a]);
            u[a] = double(side[a]) * halfWidth;
            v[a] = double(up[a]) * halfWidth;
        }
        double corners[4][3], normals[4][3];
        const int su[4] = {-1, 1, 1, -1}, sv[4] = {-1, -1, 1, 1};
        for (int k = 0; k < 4; ++k)
            for (int a = 0; a < 3; ++a) corners[k][a] = axis[a] + su[k] * u[a] + sv[k] * v[a];
        for (int k = 0; k < 4; ++k) {
            const double *p = corners[k], *q = corners[(k + 1) % 4];
            double n[3] = {p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0]};
            double facing = n[0] * axis[0] + n[1] * axis[1] + n[2] * axis[2];
            for (int a = 0; a < 3; ++a) normals[k][a] = facing < 0 ? -n[a] : n[a];
        }
        if (!scene.bvh().coneMissesAll(apex, normals, 4)) {
            ++kept;
            continue;
        }
        ++ruledOut;
        // Rays through the pyramid, its edges included.
        for (int r = 0; r < 300; ++r) {
            double s = 2 * double(unit(rng)) - 1, t = 2 * double(unit(rng)) - 1;
            if (r < 4) s = su[r], t = sv[r];
            Vec3 d(Float(axis[0] + s * u[0] + t * v[0]), Float(axis[1] + s * u[1] + t * v[1]),
                   Float(axis[2] + s * u[2] + t * v[2]));
            Hit hit;
            ASSERT_FALSE(scene.intersect(Ray{Vec3(Float(apex[0]), Float(apex[1]), Float(apex[2])), normalize(d)},
                                         kInfinity, &hit))
                << "trial " << trial << " ray " << r;
        }
    }
    EXPECT_GT(ruledOut, 40);
    EXPECT_GT(kept, 40);
}

}  // namespace
}  // namespace rt
