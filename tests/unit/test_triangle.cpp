// Ray-triangle intersection, triangle normals and degeneracy, with
// expectations computed by hand (the arithmetic is in the comments), plus a
// randomised cross-check against a double-precision reference.
#include <gtest/gtest.h>

#include <cmath>

#include "raytracer/core/math.h"
#include "raytracer/core/ray.h"
#include "raytracer/geometry/aabb.h"
#include "raytracer/geometry/hit.h"
#include "raytracer/geometry/triangle.h"
#include "test_helpers.h"

using rt::Float;
using rt::Ray;
using rt::Vec2;
using rt::Vec3;
using rt_test::dcross;
using rt_test::ddot;
using rt_test::dv;
using rt_test::DVec;
using rt_test::expectVecNear;
using rt_test::kRandomRays;
using rt_test::kTol;
using rt_test::makeRay;
using rt_test::RandomRays;

namespace {

// v0 = (0,0,0), v1 = (1,0,0), v2 = (0,1,0): normal (0,0,1).
rt::TriangleGeometry unitTriangle() {
    return rt::TriangleGeometry::fromVertices(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0));
}

TEST(TriangleIntersect, HitInsideTAndBarycentrics) {
    // v0 = (1,0,5), v1 = (3,0,5), v2 = (1,4,5); P = v0 + 0.25 e1 + 0.5 e2
    // = (1 + 0.5, 0 + 2, 5) = (1.5, 2, 5). A ray from (1.5, 2, 0) along +z
    // reaches it at t = 5.
    auto tri = rt::TriangleGeometry::fromVertices(Vec3(1, 0, 5), Vec3(3, 0, 5), Vec3(1, 4, 5));
    Float t = -1, b1 = -1, b2 = -1;
    ASSERT_TRUE(tri.intersect(makeRay(Vec3(1.5, 2, 0), Vec3(0, 0, 1)), rt::kInfinity, &t, &b1, &b2));
    EXPECT_NEAR(t, 5, kTol);
    EXPECT_NEAR(b1, 0.25, kTol);
    EXPECT_NEAR(b2, 0.5, kTol);

    // Oblique: from the origin towards P, d = P (unnormalised) -> t = 1;
    // normalised d -> t = |P| = sqrt(1.5^2 + 2^2 + 5^2) = sqrt(31.25).
    ASSERT_TRUE(tri.intersect(makeRay(Vec3(0, 0, 0), Vec3(1.5, 2, 5)), rt::kInfinity, &t, &b1, &b2));
    EXPECT_NEAR(t, 1, kTol);
    EXPECT_NEAR(b1, 0.25, kTol);
    EXPECT_NEAR(b2, 0.5, kTol);
    ASSERT_TRUE(tri.intersect(makeRay(Vec3(0, 0, 0), rt::normalize(Vec3(1.5, 2, 5))), rt::kInfinity, &t, &b1,
                              &b2));
    EXPECT_NEAR(t, std::sqrt(31.25), 1e-5 * 6);
    EXPECT_NEAR(b1, 0.25, kTol);
    EXPECT_NEAR(b2, 0.5, kTol);
}

TEST(TriangleIntersect, EdgesAndVerticesCountAsHits) {
    auto tri = unitTriangle();
    Float t, b1, b2;
    struct Case {
        Float x, y, b1, b2;
    } cases[] = {
        {0.5, 0, 0.5, 0},      // edge v0-v1 (b2 = 0)
        {0, 0.5, 0, 0.5},      // edge v0-v2 (b1 = 0)
        {0.5, 0.5, 0.5, 0.5},  // edge v1-v2 (b1 + b2 = 1), exact in float
        {0.25, 0.75, 0.25, 0.75},
        {0, 0, 0, 0},  // vertex v0
        {1, 0, 1, 0},  // vertex v1
        {0, 1, 0, 1},  // vertex v2
    };
    for (const Case &c : cases) {
        SCOPED_TRACE(::testing::Message() << "point (" << c.x << ", " << c.y << ")");
        // From the front (above, travelling -z) ...
        t = b1 = b2 = -1;
        ASSERT_TRUE(tri.intersect(makeRay(Vec3(c.x, c.y, 2), Vec3(0, 0, -1)), rt::kInfinity, &t, &b1, &b2));
        EXPECT_NEAR(t, 2, kTol);
        EXPECT_NEAR(b1, c.b1, kTol);
        EXPECT_NEAR(b2, c.b2, kTol);
        // ... and from the back.
        ASSERT_TRUE(tri.intersect(makeRay(Vec3(c.x, c.y, -3), Vec3(0, 0, 1)), rt::kInfinity, &t, &b1, &b2));
        EXPECT_NEAR(t, 3, kTol);
    }
}

TEST(TriangleIntersect, JustOutsideEachEdgeMisses) {
    auto tri = unitTriangle();
    Float t, b1, b2;
    const Float e = Float(1e-4);
    // Outside v0-v1 (y < 0), v0-v2 (x < 0), v1-v2 (x + y > 1), and past v1.
    const Vec2 points[] = {Vec2(0.5, -e), Vec2(-e, 0.5), Vec2(0.5 + e, 0.5 + e), Vec2(1 + e, 0),
                           Vec2(-e, -e), Vec2(0, 1 + e)};
    for (const Vec2 &p : points) {
        SCOPED_TRACE(::testing::Message() << "point (" << p.x << ", " << p.y << ")");
        EXPECT_FALSE(tri.intersect(makeRay(Vec3(p.x, p.y, 2), Vec3(0, 0, -1)), rt::kInfinity, &t, &b1, &b2));
        EXPECT_FALSE(tri.intersect(makeRay(Vec3(p.x, p.y, -2), Vec3(0, 0, 1)), rt::kInfinity, &t, &b1, &b2));
    }
}

TEST(TriangleIntersect, ParallelRayMisses) {
    auto tri = unitTriangle();
    Float t, b1, b2;
    // In the plane z = 1 above the triangle, and in the triangle's own plane.
    EXPECT_FALSE(tri.intersect(makeRay(Vec3(-1, 0.25, 1), Vec3(1, 0, 0)), rt::kInfinity, &t, &b1, &b2));
    EXPECT_FALSE(tri.intersect(makeRay(Vec3(-1, 0.25, 0), Vec3(1, 0, 0)), rt::kInfinity, &t, &b1, &b2));
    EXPECT_FALSE(tri.intersect(makeRay(Vec3(0.2, 0.2, 1), rt::normalize(Vec3(1, 1, 0))), rt::kInfinity, &t, &b1,
                               &b2));
}

TEST(TriangleIntersect, BackFaceHitIsTwoSided) {
    // Normal (0,0,1). A ray from below travelling +z meets the back face.
    auto tri = unitTriangle();
    EXPECT_GT(rt::dot(tri.geometricNormal(), Vec3(0, 0, 1)), 0);
    Float t = -1, b1 = -1, b2 = -1;
    ASSERT_TRUE(tri.intersect(makeRay(Vec3(0.2, 0.3, -4), Vec3(0, 0, 1)), rt::kInfinity, &t, &b1, &b2));
    EXPECT_NEAR(t, 4, kTol);
    EXPECT_NEAR(b1, 0.2, kTol);
    EXPECT_NEAR(b2, 0.3, kTol);
    // Reversed winding gives the same hit and barycentrics swapped.
    auto flipped = rt::TriangleGeometry::fromVertices(Vec3(0, 0, 0), Vec3(0, 1, 0), Vec3(1, 0, 0));
    ASSERT_TRUE(flipped.intersect(makeRay(Vec3(0.2, 0.3, -4), Vec3(0, 0, 1)), rt::kInfinity, &t, &b1, &b2));
    EXPECT_NEAR(t, 4, kTol);
    EXPECT_NEAR(b1, 0.3, kTol);
    EXPECT_NEAR(b2, 0.2, kTol);
}

TEST(TriangleIntersect, BehindOriginMissesAndTMaxCuts) {
    auto tri = unitTriangle();
    Float t, b1, b2;
    // Triangle at z = 0 behind a ray starting at z = 1 going +z.
    EXPECT_FALSE(tri.intersect(makeRay(Vec3(0.2, 0.2, 1), Vec3(0, 0, 1)), rt::kInfinity, &t, &b1, &b2));
    // In front at t = 1, cut by tMax.
    EXPECT_FALSE(tri.intersect(makeRay(Vec3(0.2, 0.2, 1), Vec3(0, 0, -1)), Float(0.99), &t, &b1, &b2));
    EXPECT_TRUE(tri.intersect(makeRay(Vec3(0.2, 0.2, 1), Vec3(0, 0, -1)), Float(1.01), &t, &b1, &b2));
}

TEST(TriangleGeometry, GeometricNormalFollowsWinding) {
    // (v1 - v0) x (v2 - v0) = (1,0,0) x (0,1,0) = (0,0,1).
    expectVecNear(unitTriangle().geometricNormal(), Vec3(0, 0, 1));
    // v0 = (1,0,0), v1 = (0,1,0), v2 = (0,0,1): e1 = (-1,1,0), e2 = (-1,0,1),
    // e1 x e2 = (1*1 - 0*0, 0*(-1) - (-1)*1, (-1)*0 - 1*(-1)) = (1,1,1).
    auto tri = rt::TriangleGeometry::fromVertices(Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1));
    const Float k = 1 / std::sqrt(Float(3));
    expectVecNear(tri.geometricNormal(), Vec3(k, k, k));
    auto rev = rt::TriangleGeometry::fromVertices(Vec3(1, 0, 0), Vec3(0, 0, 1), Vec3(0, 1, 0));
    expectVecNear(rev.geometricNormal(), Vec3(-k, -k, -k));
    // Bounds hold the three vertices.
    rt::Aabb b = tri.bounds();
    expectVecNear(b.lo, Vec3(0, 0, 0));
    expectVecNear(b.hi, Vec3(1, 1, 1));
}

TEST(TriangleGeometry, DegenerateDetection) {
    // Repeated vertex.
    EXPECT_TRUE(rt::isDegenerateTriangle(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 0, 0)));
    EXPECT_TRUE(rt::isDegenerateTriangle(Vec3(2, 3, 4), Vec3(2, 3, 4), Vec3(2, 3, 4)));
    // Collinear.
    EXPECT_TRUE(rt::isDegenerateTriangle(Vec3(0, 0, 0), Vec3(1, 1, 1), Vec3(3, 3, 3)));
    EXPECT_TRUE(rt::isDegenerateTriangle(Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(1, 0, 0)));
    // Sliver: twice the area 1e-9 against a longest edge squared of 1.
    EXPECT_TRUE(rt::isDegenerateTriangle(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0.5f, 1e-9f, 0)));
    // Non-finite vertex.
    EXPECT_TRUE(rt::isDegenerateTriangle(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, std::nanf(""), 0)));
    // Normal triangles, including a thin but genuine one (height 1e-3) and a
    // tiny one (scale independence).
    EXPECT_FALSE(rt::isDegenerateTriangle(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)));
    EXPECT_FALSE(rt::isDegenerateTriangle(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0.5f, 1e-3f, 0)));
    EXPECT_FALSE(rt::isDegenerateTriangle(Vec3(0, 0, 0), Vec3(1e-4f, 0, 0), Vec3(0, 1e-4f, 0)));
}

// ------------------------------------------------ Randomised cross-check

TEST(RandomIntersect, TriangleHitsLieOnTriangleAndAgreeWithReference) {
    RandomRays rnd(91011);
    int hits = 0, checked = 0;
    for (int i = 0; i < kRandomRays; ++i) {
        Vec3 v0 = rnd.point(2), v1 = rnd.point(2), v2 = rnd.point(2);
        if (rt::isDegenerateTriangle(v0, v1, v2)) continue;
        auto tri = rt::TriangleGeometry::fromVertices(v0, v1, v2);
        Ray ray = rnd.aimedRay((v0 + v1 + v2) / 3, 1.5);
        Float t = -1, b1 = -1, b2 = -1;
        bool hit = tri.intersect(ray, rt::kInfinity, &t, &b1, &b2);
        if (hit) {
            EXPECT_GE(b1, 0);
            EXPECT_GE(b2, 0);
            EXPECT_LE(b1 + b2, 1 + 1e-6);
            // The hit point is the barycentric blend and lies in the plane.
            Vec3 p = ray.at(t);
            Vec3 blend = v0 + tri.e1 * b1 + tri.e2 * b2;
            EXPECT_LT(rt::length(p - blend), 1e-4) << "ray " << i;
            EXPECT_LT(std::abs(rt::dot(p - v0, tri.geometricNormal())), 1e-4) << "ray " << i;
        }
        // Reference: plane intersection and barycentrics in double.
        DVec e1 = dv(tri.e1), e2 = dv(tri.e2), n = dcross(e1, e2);
        DVec o = dv(ray.o) - dv(v0), d = dv(ray.d);
        double nd = ddot(n, d);
        double nLen = std::sqrt(ddot(n, n));
        if (std::abs(nd) < 1e-3 * nLen) continue;  // nearly parallel
        double refT = -ddot(n, o) / nd;
        DVec q = o + d * refT;
        // Solve q = u e1 + v e2 via the cross products with n.
        double u = ddot(dcross(q, e2), n) / ddot(n, n);
        double v = ddot(dcross(e1, q), n) / ddot(n, n);
        const double eps = 1e-4;
        if (std::abs(refT) < 1e-3 || std::abs(u) < eps || std::abs(v) < eps || std::abs(1 - u - v) < eps) continue;
        bool refHit = refT > 0 && u > 0 && v > 0 && u + v < 1;
        ++checked;
        ASSERT_EQ(hit, refHit) << "ray " << i;
        if (!hit) continue;
        ++hits;
        EXPECT_NEAR(t, refT, 1e-4 * (1 + refT)) << "ray " << i;
        EXPECT_NEAR(b1, u, 1e-4) << "ray " << i;
        EXPECT_NEAR(b2, v, 1e-4) << "ray " << i;
    }
    EXPECT_GT(checked, kRandomRays * 8 / 10);
    EXPECT_GT(hits, kRandomRays / 20);
    EXPECT_LT(hits, checked - kRandomRays / 10);
}

// A hit record starts empty.
TEST(HitRecord, DefaultIsNotFound) {
    rt::Hit h;
    EXPECT_FALSE(h.found());
    EXPECT_EQ(h.t, rt::kInfinity);
    h.primitive = 0;
    EXPECT_TRUE(h.found());
}

}  // namespace
