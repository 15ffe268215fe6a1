// Ray-primitive intersection: spheres, triangles and closed cylinders, with
// expectations computed by hand (the arithmetic is in the comments), plus a
// randomised cross-check against double-precision reference intersectors.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "raytracer/core/math.h"
#include "raytracer/core/ray.h"
#include "raytracer/geometry/aabb.h"
#include "raytracer/geometry/cylinder.h"
#include "raytracer/geometry/hit.h"
#include "raytracer/geometry/sphere.h"
#include "raytracer/geometry/triangle.h"

using rt::Float;
using rt::Ray;
using rt::Vec2;
using rt::Vec3;

namespace {

constexpr double kTol = 1e-5;

void expectVecNear(const Vec3 &actual, const Vec3 &expected, double tol = kTol) {
    EXPECT_NEAR(actual.x, expected.x, tol);
    EXPECT_NEAR(actual.y, expected.y, tol);
    EXPECT_NEAR(actual.z, expected.z, tol);
}

Ray makeRay(Vec3 o, Vec3 d) { return Ray{o, d}; }

const Float kSqrtHalf = std::sqrt(Float(0.5));  // 1/sqrt(2) = 0.70710678

// ---------------------------------------------------------------- Sphere

rt::Sphere unitSphereAt(Vec3 c, Float r) {
    rt::Sphere s;
    s.center = c;
    s.radius = r;
    return s;
}

TEST(SphereIntersect, FromOutsideNearRootPointAndNormal) {
    // Centre (0,0,5), r = 1; ray from the origin along +z meets z = 4 first.
    rt::Sphere s = unitSphereAt(Vec3(0, 0, 5), 1);
    Ray ray = makeRay(Vec3(0, 0, 0), Vec3(0, 0, 1));
    Float t = -1;
    ASSERT_TRUE(s.intersect(ray, rt::kInfinity, &t));
    EXPECT_NEAR(t, 4, kTol);
    Vec3 p = ray.at(t);
    expectVecNear(p, Vec3(0, 0, 4));
    expectVecNear(s.outwardNormal(p), Vec3(0, 0, -1));
}

TEST(SphereIntersect, FromOutsideOffCentre) {
    // Centre (1,2,3), r = 2; ray o = (1+1, 2, -10), d = +z: the line is 1 from
    // the centre, so the chord half-length is sqrt(4 - 1) = sqrt(3):
    // t = 13 - sqrt(3) = 11.2679492, point (2, 2, 3 - sqrt 3),
    // normal ((2,2,3-sqrt3) - (1,2,3)) / 2 = (0.5, 0, -sqrt(3)/2).
    rt::Sphere s = unitSphereAt(Vec3(1, 2, 3), 2);
    Ray ray = makeRay(Vec3(2, 2, -10), Vec3(0, 0, 1));
    Float t = -1;
    ASSERT_TRUE(s.intersect(ray, rt::kInfinity, &t));
    const double sqrt3 = std::sqrt(3.0);
    EXPECT_NEAR(t, 13 - sqrt3, 1e-5 * 13);
    Vec3 p = ray.at(t);
    expectVecNear(p, Vec3(2, 2, Float(3 - sqrt3)), 2e-5);
    expectVecNear(s.outwardNormal(p), Vec3(0.5, 0, Float(-sqrt3 / 2)), 2e-5);
}

TEST(SphereIntersect, NonUnitDirectionScalesT) {
    // Same as the first test with d = (0,0,2): t halves to 2.
    rt::Sphere s = unitSphereAt(Vec3(0, 0, 5), 1);
    Float t = -1;
    ASSERT_TRUE(s.intersect(makeRay(Vec3(0, 0, 0), Vec3(0, 0, 2)), rt::kInfinity, &t));
    EXPECT_NEAR(t, 2, kTol);
}

TEST(SphereIntersect, FromInsideTakesFarRoot) {
    // Ray from the centre of a radius-3 sphere at (0,0,5) along +x: roots
    // -3 and 3, only 3 is in front; the outward normal there is +x.
    rt::Sphere s = unitSphereAt(Vec3(0, 0, 5), 3);
    Ray ray = makeRay(Vec3(0, 0, 5), Vec3(1, 0, 0));
    Float t = -1;
    ASSERT_TRUE(s.intersect(ray, rt::kInfinity, &t));
    EXPECT_NEAR(t, 3, kTol);
    expectVecNear(s.outwardNormal(ray.at(t)), Vec3(1, 0, 0));

    // Off-centre inside: o = (0,0,4) (1 behind the centre along z), d = +z:
    // roots -2 and 4.
    Ray ray2 = makeRay(Vec3(0, 0, 4), Vec3(0, 0, 1));
    ASSERT_TRUE(s.intersect(ray2, rt::kInfinity, &t));
    EXPECT_NEAR(t, 4, kTol);
    expectVecNear(ray2.at(t), Vec3(0, 0, 8));
}

TEST(SphereIntersect, TangentRayHitsAtTouchingPoint) {
    // o = (-5, 1, 0), d = +x against the unit sphere at the origin: the line
    // touches at (0,1,0). f = o, b = f.d = -5, l = f - b d = (0,1,0), so the
    // discriminant a (r^2 - |l|^2) = 0 exactly and both roots are t = 5.
    rt::Sphere s = unitSphereAt(Vec3(0, 0, 0), 1);
    Ray ray = makeRay(Vec3(-5, 1, 0), Vec3(1, 0, 0));
    Float t = -1;
    ASSERT_TRUE(s.intersect(ray, rt::kInfinity, &t));
    EXPECT_NEAR(t, 5, kTol);
    expectVecNear(ray.at(t), Vec3(0, 1, 0));
}

TEST(SphereIntersect, RayJustOutsideTangentMisses) {
    const Float r = 2;
    rt::Sphere s = unitSphereAt(Vec3(0, 0, 0), r);
    Float t = -1;
    Float offset = r * Float(1 + 1e-4);
    EXPECT_FALSE(s.intersect(makeRay(Vec3(-5, offset, 0), Vec3(1, 0, 0)), rt::kInfinity, &t));
    EXPECT_FALSE(s.intersect(makeRay(Vec3(offset, 0, -7), Vec3(0, 0, 1)), rt::kInfinity, &t));
    // Same along a diagonal direction: origin offset perpendicular to d.
    Vec3 d = rt::normalize(Vec3(1, 1, 1));
    Vec3 perp = rt::normalize(Vec3(1, -1, 0));
    EXPECT_FALSE(s.intersect(makeRay(perp * offset - d * 10, d), rt::kInfinity, &t));
    // And just inside the radius it hits.
    Float inside = r * Float(1 - 1e-4);
    EXPECT_TRUE(s.intersect(makeRay(perp * inside - d * 10, d), rt::kInfinity, &t));
    EXPECT_NEAR(t, 10, 0.05);  // chord half-length r*sqrt(1-(1-1e-4)^2) ~ 0.028
}

TEST(SphereIntersect, SmallFarSphereKeepsPrecision) {
    // Radius 0.01 at distance 1000; ray offset 0.005 sideways. The chord
    // half-length is sqrt(0.01^2 - 0.005^2) = sqrt(7.5e-5) = 0.00866025, so
    // t = 1000 - 0.00866025 = 999.991340. (The textbook b^2 - ac loses this
    // completely in float: c = |f|^2 - r^2 rounds to 1e6 = b^2.)
    rt::Sphere s = unitSphereAt(Vec3(0, 0, 1000), Float(0.01));
    Float t = -1;
    ASSERT_TRUE(s.intersect(makeRay(Vec3(0.005f, 0, 0), Vec3(0, 0, 1)), rt::kInfinity, &t));
    EXPECT_NEAR(t, 1000 - std::sqrt(7.5e-5), 2e-4);
    EXPECT_FALSE(s.intersect(makeRay(Vec3(0.0101f, 0, 0), Vec3(0, 0, 1)), rt::kInfinity, &t));
}

TEST(SphereIntersect, SphereBehindRayMisses) {
    rt::Sphere s = unitSphereAt(Vec3(0, 0, -5), 1);
    Float t = -1;
    EXPECT_FALSE(s.intersect(makeRay(Vec3(0, 0, 0), Vec3(0, 0, 1)), rt::kInfinity, &t));
}

TEST(SphereIntersect, PlainMiss) {
    rt::Sphere s = unitSphereAt(Vec3(0, 0, 5), 1);
    Float t = -1;
    EXPECT_FALSE(s.intersect(makeRay(Vec3(0, 0, 0), Vec3(1, 0, 0)), rt::kInfinity, &t));
    EXPECT_FALSE(s.intersect(makeRay(Vec3(3, 0, 0), Vec3(0, 0, 1)), rt::kInfinity, &t));
    EXPECT_EQ(t, -1);  // untouched on a miss
}

TEST(SphereIntersect, TMaxCutsOffHit) {
    // Near root at t = 4, far root at 6.
    rt::Sphere s = unitSphereAt(Vec3(0, 0, 5), 1);
    Ray ray = makeRay(Vec3(0, 0, 0), Vec3(0, 0, 1));
    Float t = -1;
    EXPECT_FALSE(s.intersect(ray, Float(3.9), &t));
    EXPECT_TRUE(s.intersect(ray, Float(4.1), &t));
    EXPECT_NEAR(t, 4, kTol);
    // From inside: far root 3, tMax 2.5 cuts it.
    rt::Sphere big = unitSphereAt(Vec3(0, 0, 0), 3);
    EXPECT_FALSE(big.intersect(makeRay(Vec3(0, 0, 0), Vec3(1, 0, 0)), Float(2.5), &t));
}

TEST(SphereUv, PolesAndAxes) {
    // u = 0.5 + atan2(p.z, p.x)/(2 pi), v = 0.5 + asin(p.y)/pi.
    rt::Sphere s = unitSphereAt(Vec3(1, 2, 3), 2);
    // +x: atan2(0, 1) = 0 -> u = 0.5; asin(0) = 0 -> v = 0.5.
    Vec2 px = s.uv(Vec3(3, 2, 3));
    EXPECT_NEAR(px.x, 0.5, kTol);
    EXPECT_NEAR(px.y, 0.5, kTol);
    // +z: atan2(1, 0) = pi/2 -> u = 0.5 + 0.25 = 0.75; v = 0.5.
    Vec2 pz = s.uv(Vec3(1, 2, 5));
    EXPECT_NEAR(pz.x, 0.75, kTol);
    EXPECT_NEAR(pz.y, 0.5, kTol);
    // +y pole: asin(1) = pi/2 -> v = 1; atan2(0, 0) = 0 -> u = 0.5.
    Vec2 py = s.uv(Vec3(1, 4, 3));
    EXPECT_NEAR(py.x, 0.5, kTol);
    EXPECT_NEAR(py.y, 1.0, kTol);
    // -y pole: v = 0. -z: atan2(-1, 0) = -pi/2 -> u = 0.25.
    EXPECT_NEAR(s.uv(Vec3(1, 0, 3)).y, 0.0, kTol);
    EXPECT_NEAR(s.uv(Vec3(1, 2, 1)).x, 0.25, kTol);
    // 45 degrees up in the x-y plane: asin(sqrt(1/2)) = pi/4 -> v = 0.75.
    Vec2 p45 = s.uv(Vec3(1 + 2 * kSqrtHalf, 2 + 2 * kSqrtHalf, 3));
    EXPECT_NEAR(p45.x, 0.5, kTol);
    EXPECT_NEAR(p45.y, 0.75, 1e-4);
}

// --------------------------------------------------------------- Triangle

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

// --------------------------------------------------------------- Cylinder

rt::Cylinder makeCylinder(Vec3 center, Vec3 axis, Float radius, Float halfHeight) {
    rt::Cylinder c;
    c.center = center;
    c.axis = rt::normalize(axis);
    c.radius = radius;
    c.halfHeight = halfHeight;
    return c;
}

TEST(CylinderIntersect, BodyHitFromSide) {
    // Axis y through (0,0,5), r = 1, half-height 2. Ray from (-5, 0.5, 5)
    // along +x meets x = -1 at t = 4; the normal is radial (-1, 0, 0).
    rt::Cylinder c = makeCylinder(Vec3(0, 0, 5), Vec3(0, 1, 0), 1, 2);
    Ray ray = makeRay(Vec3(-5, 0.5, 5), Vec3(1, 0, 0));
    Float t = -1, part = 99;
    ASSERT_TRUE(c.intersect(ray, rt::kInfinity, &t, &part));
    EXPECT_NEAR(t, 4, kTol);
    EXPECT_EQ(part, rt::kCylinderBody);
    Vec3 p = ray.at(t);
    expectVecNear(p, Vec3(-1, 0.5, 5));
    expectVecNear(c.outwardNormal(p, part), Vec3(-1, 0, 0));

    // Off-centre chord: ray z = 5 + 0.6 -> x = -sqrt(1 - 0.36) = -0.8, t = 4.2,
    // normal (-0.8, 0, 0.6).
    Ray ray2 = makeRay(Vec3(-5, -1.5, 5.6f), Vec3(1, 0, 0));
    ASSERT_TRUE(c.intersect(ray2, rt::kInfinity, &t, &part));
    EXPECT_NEAR(t, 4.2, kTol);
    EXPECT_EQ(part, rt::kCylinderBody);
    expectVecNear(c.outwardNormal(ray2.at(t), part), Vec3(-0.8f, 0, 0.6f));
}

TEST(CylinderIntersect, TopAndBottomCaps) {
    // Axis y, centre origin, r = 1, half-height 2: caps at y = +-2.
    rt::Cylinder c = makeCylinder(Vec3(0, 0, 0), Vec3(0, 1, 0), 1, 2);
    Float t = -1, part = 99;
    // From above, travelling down, slightly oblique: o = (0.3, 5, 0),
    // d = normalize(0.1, -1, 0). Reaches y = 2 after 3 units of -y, i.e.
    // t = 3 * |d'| with d' = (0.1, -1, 0): t = 3 * sqrt(1.01); x there = 0.6.
    Ray down = makeRay(Vec3(0.3f, 5, 0), rt::normalize(Vec3(0.1f, -1, 0)));
    ASSERT_TRUE(c.intersect(down, rt::kInfinity, &t, &part));
    EXPECT_NEAR(t, 3 * std::sqrt(1.01), 1e-5 * 3);
    EXPECT_EQ(part, rt::kCylinderTopCap);
    Vec3 p = down.at(t);
    expectVecNear(p, Vec3(0.6f, 2, 0));
    expectVecNear(c.outwardNormal(p, part), Vec3(0, 1, 0));
    // From below, travelling up.
    Ray up = makeRay(Vec3(0.2f, -7, -0.4f), Vec3(0, 1, 0));
    ASSERT_TRUE(c.intersect(up, rt::kInfinity, &t, &part));
    EXPECT_NEAR(t, 5, kTol);
    EXPECT_EQ(part, rt::kCylinderBottomCap);
    expectVecNear(c.outwardNormal(up.at(t), part), Vec3(0, -1, 0));
}

TEST(CylinderIntersect, EndOnAlongAxisHitsCap) {
    // Exactly along the axis (no body quadratic at all).
    rt::Cylinder c = makeCylinder(Vec3(1, 2, 3), Vec3(0, 0, 1), Float(0.5), Float(1.5));
    Float t = -1, part = 99;
    ASSERT_TRUE(c.intersect(makeRay(Vec3(1, 2, -7), Vec3(0, 0, 1)), rt::kInfinity, &t, &part));
    // Bottom cap at z = 3 - 1.5 = 1.5; t = 1.5 - (-7) = 8.5.
    EXPECT_NEAR(t, 8.5, kTol);
    EXPECT_EQ(part, rt::kCylinderBottomCap);
    ASSERT_TRUE(c.intersect(makeRay(Vec3(1, 2, 10), Vec3(0, 0, -1)), rt::kInfinity, &t, &part));
    // Top cap at z = 4.5; t = 10 - 4.5 = 5.5.
    EXPECT_NEAR(t, 5.5, kTol);
    EXPECT_EQ(part, rt::kCylinderTopCap);
    expectVecNear(c.outwardNormal(Vec3(1, 2, 4.5f), part), Vec3(0, 0, 1));
}

TEST(CylinderIntersect, ObliqueAxisBody) {
    // Axis normalize(1,1,0), centre origin, r = 1, half-height 2.
    // Ray o = (1, 0, -5), d = +z (perpendicular to the axis).
    // oAxial = (1,0,-5).(1,1,0)/sqrt2 = 1/sqrt2 (within +-2);
    // oPerp = (1,0,-5) - (1/sqrt2)(1,1,0)/sqrt2 = (0.5, -0.5, -5): the line is
    // |(0.5,-0.5)| = sqrt(0.5) from the axis, so it meets the surface where
    // 0.5 + z^2 = 1, z = -sqrt(0.5): t = 5 - sqrt(0.5) = 4.29289322.
    // Normal = (0.5, -0.5, -sqrt(0.5)) (already unit: 0.25+0.25+0.5 = 1).
    rt::Cylinder c = makeCylinder(Vec3(0, 0, 0), Vec3(1, 1, 0), 1, 2);
    Ray ray = makeRay(Vec3(1, 0, -5), Vec3(0, 0, 1));
    Float t = -1, part = 99;
    ASSERT_TRUE(c.intersect(ray, rt::kInfinity, &t, &part));
    EXPECT_NEAR(t, 5 - std::sqrt(0.5), 1e-5 * 5);
    EXPECT_EQ(part, rt::kCylinderBody);
    Vec3 p = ray.at(t);
    expectVecNear(p, Vec3(1, 0, -kSqrtHalf), 2e-5);
    expectVecNear(c.outwardNormal(p, part), Vec3(0.5, -0.5, -kSqrtHalf), 2e-5);

    // Perpendicular through the axis: o = (3,-3,0), d = normalize(-1,1,0):
    // distance 3 sqrt2 to the axis, so t = 3 sqrt2 - 1 = 3.24264069.
    Ray ray2 = makeRay(Vec3(3, -3, 0), rt::normalize(Vec3(-1, 1, 0)));
    ASSERT_TRUE(c.intersect(ray2, rt::kInfinity, &t, &part));
    EXPECT_NEAR(t, 3 * std::sqrt(2.0) - 1, 1e-5 * 4);
    expectVecNear(c.outwardNormal(ray2.at(t), part), Vec3(kSqrtHalf, -kSqrtHalf, 0), 2e-5);
}

TEST(CylinderIntersect, ObliqueAxisCap) {
    // Along the axis A = (1,1,0)/sqrt2 from o = -5 A + 0.3 (0,0,1): the
    // bottom cap plane is at -2 A, reached at t = 3, inside the disc (0.3 < 1).
    rt::Cylinder c = makeCylinder(Vec3(0, 0, 0), Vec3(1, 1, 0), 1, 2);
    Vec3 a = c.axis;
    Float t = -1, part = 99;
    ASSERT_TRUE(c.intersect(makeRay(a * -5 + Vec3(0, 0, 0.3f), a), rt::kInfinity, &t, &part));
    EXPECT_NEAR(t, 3, 1e-5 * 3);
    EXPECT_EQ(part, rt::kCylinderBottomCap);
    expectVecNear(c.outwardNormal(a * -2 + Vec3(0, 0, 0.3f), part), -a);
}

TEST(CylinderIntersect, FromInsideHitsFarSide) {
    rt::Cylinder c = makeCylinder(Vec3(0, 0, 0), Vec3(0, 1, 0), 1, 2);
    Float t = -1, part = 99;
    // From the centre along +x: body from inside at t = 1, normal still
    // outward (+x).
    Ray side = makeRay(Vec3(0, 0, 0), Vec3(1, 0, 0));
    ASSERT_TRUE(c.intersect(side, rt::kInfinity, &t, &part));
    EXPECT_NEAR(t, 1, kTol);
    EXPECT_EQ(part, rt::kCylinderBody);
    expectVecNear(c.outwardNormal(side.at(t), part), Vec3(1, 0, 0));
    // From (0.5, 1, 0) along +y: top cap at t = 1.
    ASSERT_TRUE(c.intersect(makeRay(Vec3(0.5f, 1, 0), Vec3(0, 1, 0)), rt::kInfinity, &t, &part));
    EXPECT_NEAR(t, 1, kTol);
    EXPECT_EQ(part, rt::kCylinderTopCap);
    // From the centre along normalize(1, -1, 0): body at x = 1 (t = sqrt2)
    // comes before the bottom cap (y = -2, t = 2 sqrt2).
    ASSERT_TRUE(c.intersect(makeRay(Vec3(0, 0, 0), rt::normalize(Vec3(1, -1, 0))), rt::kInfinity, &t, &part));
    EXPECT_NEAR(t, std::sqrt(2.0), kTol * 2);
    EXPECT_EQ(part, rt::kCylinderBody);
    // From the centre along normalize(1, -4, 0): bottom cap at y = -2, t =
    // 0.5 * sqrt(17) = 2.06155281, x = 0.5 (before the body, x = 1 at t = sqrt 17).
    ASSERT_TRUE(c.intersect(makeRay(Vec3(0, 0, 0), rt::normalize(Vec3(1, -4, 0))), rt::kInfinity, &t, &part));
    EXPECT_NEAR(t, 0.5 * std::sqrt(17.0), kTol * 3);
    EXPECT_EQ(part, rt::kCylinderBottomCap);
}

TEST(CylinderIntersect, HeightIsHalfLength) {
    // Half-height 1: the body spans y in [-1, 1] (length 2).
    rt::Cylinder c = makeCylinder(Vec3(0, 0, 0), Vec3(0, 1, 0), 1, 1);
    Float t = -1, part = 99;
    // y = 0.9 hits (it would miss if 1 were the full length).
    ASSERT_TRUE(c.intersect(makeRay(Vec3(-5, 0.9f, 0), Vec3(1, 0, 0)), rt::kInfinity, &t, &part));
    EXPECT_NEAR(t, 4, kTol);
    EXPECT_EQ(part, rt::kCylinderBody);
    // y = 1.1 passes beyond the end.
    EXPECT_FALSE(c.intersect(makeRay(Vec3(-5, 1.1f, 0), Vec3(1, 0, 0)), rt::kInfinity, &t, &part));
    EXPECT_FALSE(c.intersect(makeRay(Vec3(-5, -1.1f, 0), Vec3(1, 0, 0)), rt::kInfinity, &t, &part));
    // Oblique ray that would meet the infinite cylinder at y = 1.5 and never
    // crosses the cap discs: o = (-5, 1.5, 0), d = normalize(1, 0.01, 0).
    EXPECT_FALSE(c.intersect(makeRay(Vec3(-5, 1.5f, 0), rt::normalize(Vec3(1, 0.01f, 0))), rt::kInfinity, &t,
                             &part));
}

TEST(CylinderIntersect, ParallelToAxisOutsideRadiusMisses) {
    rt::Cylinder c = makeCylinder(Vec3(0, 0, 0), Vec3(0, 1, 0), 1, 2);
    Float t = -1, part = 99;
    EXPECT_FALSE(c.intersect(makeRay(Vec3(1.01f, -5, 0), Vec3(0, 1, 0)), rt::kInfinity, &t, &part));
    EXPECT_FALSE(c.intersect(makeRay(Vec3(0.8f, 5, 0.8f), Vec3(0, -1, 0)), rt::kInfinity, &t, &part));
    rt::Cylinder o = makeCylinder(Vec3(0, 0, 0), Vec3(1, 1, 0), 1, 2);
    EXPECT_FALSE(o.intersect(makeRay(o.axis * -5 + Vec3(0, 0, 1.01f), o.axis), rt::kInfinity, &t, &part));
    // Just inside the radius, parallel: a cap hit.
    EXPECT_TRUE(c.intersect(makeRay(Vec3(0.99f, -5, 0), Vec3(0, 1, 0)), rt::kInfinity, &t, &part));
    EXPECT_EQ(part, rt::kCylinderBottomCap);
}

TEST(CylinderIntersect, NonUnitDirectionScalesT) {
    // As BodyHitFromSide / TopAndBottomCaps with d doubled: t halves.
    rt::Cylinder c = makeCylinder(Vec3(0, 0, 0), Vec3(0, 1, 0), 1, 2);
    Float t = -1, part = 99;
    ASSERT_TRUE(c.intersect(makeRay(Vec3(-5, 0.5f, 0), Vec3(2, 0, 0)), rt::kInfinity, &t, &part));
    EXPECT_NEAR(t, 2, kTol);
    EXPECT_EQ(part, rt::kCylinderBody);
    ASSERT_TRUE(c.intersect(makeRay(Vec3(0.2f, -7, 0), Vec3(0, 4, 0)), rt::kInfinity, &t, &part));
    EXPECT_NEAR(t, 1.25, kTol);  // 5 units of y at 4 per unit t
    EXPECT_EQ(part, rt::kCylinderBottomCap);
}

TEST(CylinderIntersect, BehindMissAndTMax) {
    rt::Cylinder c = makeCylinder(Vec3(0, 0, 0), Vec3(0, 1, 0), 1, 2);
    Float t = -1, part = 99;
    EXPECT_FALSE(c.intersect(makeRay(Vec3(5, 0, 0), Vec3(1, 0, 0)), rt::kInfinity, &t, &part));
    EXPECT_FALSE(c.intersect(makeRay(Vec3(-5, 0, 0), Vec3(1, 0, 0)), Float(3.9), &t, &part));
    EXPECT_TRUE(c.intersect(makeRay(Vec3(-5, 0, 0), Vec3(1, 0, 0)), Float(4.1), &t, &part));
    EXPECT_NEAR(t, 4, kTol);
    // Plain miss beside the cylinder.
    EXPECT_FALSE(c.intersect(makeRay(Vec3(-5, 0, 1.5f), Vec3(1, 0, 0)), rt::kInfinity, &t, &part));
}

TEST(CylinderUv, BodyAndCaps) {
    // Axis y: |A.y| > 0.9 so e = (1,0,0), T = normalize(e x A) = (0,0,1),
    // B = A x T = (0,1,0) x (0,0,1) = (1,0,0).
    rt::Cylinder c = makeCylinder(Vec3(1, 2, 3), Vec3(0, 1, 0), 2, 4);
    // Body at +T (d = (0,0,2)): atan2(0, 2) = 0 -> u = 0.5; axial 0 -> v = 0.5.
    Vec2 a = c.uv(Vec3(1, 2, 5), rt::kCylinderBody);
    EXPECT_NEAR(a.x, 0.5, kTol);
    EXPECT_NEAR(a.y, 0.5, kTol);
    // Body at +B (d = (2,0,0)), 3 up: u = 0.5 + (pi/2)/(2pi) = 0.75,
    // v = (3 + 4) / 8 = 0.875.
    Vec2 b = c.uv(Vec3(3, 5, 3), rt::kCylinderBody);
    EXPECT_NEAR(b.x, 0.75, kTol);
    EXPECT_NEAR(b.y, 0.875, kTol);
    // Bottom rim: v = 0; top rim: v = 1.
    EXPECT_NEAR(c.uv(Vec3(1, -2, 5), rt::kCylinderBody).y, 0.0, kTol);
    EXPECT_NEAR(c.uv(Vec3(1, 6, 5), rt::kCylinderBody).y, 1.0, kTol);
    // Cap centre -> (0.5, 0.5); cap at d = (0,4,2) (T = 2 = radius) -> u = 1.
    Vec2 cc = c.uv(Vec3(1, 6, 3), rt::kCylinderTopCap);
    EXPECT_NEAR(cc.x, 0.5, kTol);
    EXPECT_NEAR(cc.y, 0.5, kTol);
    Vec2 ce = c.uv(Vec3(1, 6, 5), rt::kCylinderTopCap);
    EXPECT_NEAR(ce.x, 1.0, kTol);
    EXPECT_NEAR(ce.y, 0.5, kTol);
    // Bottom cap at d = (-1, -4, 0): u = 0.5, v = 0.5 + (-1)/(4) = 0.25.
    Vec2 cb = c.uv(Vec3(0, -2, 3), rt::kCylinderBottomCap);
    EXPECT_NEAR(cb.x, 0.5, kTol);
    EXPECT_NEAR(cb.y, 0.25, kTol);

    // Axis z: e = (0,1,0), T = normalize((0,1,0) x (0,0,1)) = (1,0,0),
    // B = (0,0,1) x (1,0,0) = (0,1,0). Body at +B: u = 0.75; at -T:
    // atan2(0, -1) = pi -> u = 1.
    rt::Cylinder z = makeCylinder(Vec3(0, 0, 0), Vec3(0, 0, 1), 1, 1);
    EXPECT_NEAR(z.uv(Vec3(0, 1, 0), rt::kCylinderBody).x, 0.75, kTol);
    EXPECT_NEAR(z.uv(Vec3(0, -1, 0), rt::kCylinderBody).x, 0.25, kTol);
    EXPECT_NEAR(z.uv(Vec3(-1, 0, 0), rt::kCylinderBody).x, 1.0, kTol);
}

TEST(CylinderBounds, ContainSampledSurfacePoints) {
    rt::Cylinder c = makeCylinder(Vec3(1, -2, 3), Vec3(1, 2, -0.5f), Float(0.7), Float(1.3));
    rt::Aabb box = c.bounds();
    Vec3 t, b;
    rt::coordinateSystem(c.axis, &t, &b);
    const Float slack = Float(1e-5);
    Vec3 tightLo(rt::kInfinity), tightHi(-rt::kInfinity);
    for (int i = 0; i < 64; ++i) {
        Float phi = 2 * rt::kPi * Float(i) / 64;
        Vec3 radial = (t * std::cos(phi) + b * std::sin(phi)) * c.radius;
        for (int j = 0; j <= 8; ++j) {
            Float h = c.halfHeight * (Float(j) / 4 - 1);
            for (Float shrink : {Float(1), Float(0.5)}) {  // rim and cap interior
                Vec3 p = c.center + c.axis * h + radial * shrink;
                tightLo = rt::min(tightLo, p);
                tightHi = rt::max(tightHi, p);
                for (int k = 0; k < 3; ++k) {
                    EXPECT_GE(p[k], box.lo[k] - slack);
                    EXPECT_LE(p[k], box.hi[k] + slack);
                }
            }
        }
    }
    // And the box is tight: the samples come within a few percent of it
    // (64 samples around the rim miss the extreme by at most 1 - cos(pi/64)).
    for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(tightLo[k], box.lo[k], 0.01);
        EXPECT_NEAR(tightHi[k], box.hi[k], 0.01);
    }
    // Axis-aligned: exactly centre +- (r, h, r).
    rt::Aabb yBox = makeCylinder(Vec3(0, 0, 0), Vec3(0, 1, 0), 2, 3).bounds();
    expectVecNear(yBox.lo, Vec3(-2, -3, -2));
    expectVecNear(yBox.hi, Vec3(2, 3, 2));
}

// ------------------------------------------------ Randomised cross-checks

struct DVec {
    double x, y, z;
};
DVec dv(const Vec3 &v) { return {v.x, v.y, v.z}; }
DVec operator+(DVec a, DVec b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
DVec operator-(DVec a, DVec b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
DVec operator*(DVec a, double s) { return {a.x * s, a.y * s, a.z * s}; }
double ddot(DVec a, DVec b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
DVec dcross(DVec a, DVec b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }

class RandomRays {
public:
    explicit RandomRays(unsigned seed) : rng_(seed) {}
    double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }
    Vec3 point(double extent) {
        return Vec3(Float(uniform(-extent, extent)), Float(uniform(-extent, extent)), Float(uniform(-extent, extent)));
    }
    Vec3 direction() {
        std::normal_distribution<double> n;
        Vec3 d;
        do d = Vec3(Float(n(rng_)), Float(n(rng_)), Float(n(rng_)));
        while (rt::length(d) < 1e-3);
        return rt::normalize(d);
    }
    // Rays aimed at random points around `target`, so a good share hits.
    Ray aimedRay(const Vec3 &target, double spread) {
        Vec3 o = point(6);
        Vec3 aim = target + point(spread);
        Vec3 d = aim - o;
        if (rt::length(d) < 1e-3) return {o, direction()};
        return {o, rt::normalize(d)};
    }

private:
    std::mt19937 rng_;
};

constexpr int kRandomRays = 10000;

TEST(RandomIntersect, SphereAgreesWithClosestApproach) {
    RandomRays rnd(1234);
    int hits = 0, checked = 0;
    for (int i = 0; i < kRandomRays; ++i) {
        rt::Sphere s = unitSphereAt(rnd.point(2), Float(rnd.uniform(0.3, 2)));
        Ray ray = rnd.aimedRay(s.center, 2.5);
        // Reference in double: closest approach of the line to the centre at
        // tc = -(o - c).d (d unit), at distance dist; the line hits iff
        // dist < r, at tc -+ sqrt(r^2 - dist^2).
        DVec f = dv(ray.o) - dv(s.center);
        DVec d = dv(ray.d) * (1 / std::sqrt(ddot(dv(ray.d), dv(ray.d))));
        double tc = -ddot(f, d);
        DVec closest = f + d * tc;
        double dist = std::sqrt(ddot(closest, closest));
        double r = s.radius;
        // Skip the numerically ambiguous cases: grazing, or an origin on the
        // surface.
        if (std::abs(dist - r) < 1e-3 * r) continue;
        bool lineHits = dist < r;
        double half = lineHits ? std::sqrt(r * r - dist * dist) : 0;
        double t0 = tc - half, t1 = tc + half;
        if (lineHits && (std::abs(t0) < 1e-3 || std::abs(t1) < 1e-3)) continue;
        bool expectHit = lineHits && t1 > 0;
        double expectT = t0 > 0 ? t0 : t1;
        ++checked;

        Float t = -1;
        bool hit = s.intersect(ray, rt::kInfinity, &t);
        ASSERT_EQ(hit, expectHit) << "ray " << i << " dist " << dist << " r " << r << " tc " << tc;
        if (!hit) continue;
        ++hits;
        EXPECT_NEAR(t, expectT, 1e-5 * (1 + expectT)) << "ray " << i;
        Vec3 p = ray.at(t);
        EXPECT_LT(std::abs(rt::length(p - s.center) - s.radius), 1e-4) << "ray " << i;
    }
    EXPECT_GT(checked, kRandomRays * 9 / 10);
    EXPECT_GT(hits, kRandomRays / 5);
    EXPECT_LT(hits, checked - kRandomRays / 10);  // plenty of misses too
}

// Double-precision reference cylinder; *ambiguous is set when any candidate is
// within `eps` of an acceptance boundary (grazing, rim, t ~ 0).
bool referenceCylinder(const rt::Cylinder &c, const Ray &ray, double *tOut, double *partOut, bool *ambiguous) {
    const double eps = 1e-3;
    DVec axis = dv(c.axis);
    axis = axis * (1 / std::sqrt(ddot(axis, axis)));
    DVec o = dv(ray.o) - dv(c.center);
    DVec d = dv(ray.d);
    double r = c.radius, h = c.halfHeight;
    double oA = ddot(o, axis), dA = ddot(d, axis);
    DVec oP = o - axis * oA, dP = d - axis * dA;
    double best = 1e300, part = 0;
    bool found = false;
    *ambiguous = false;
    double a = ddot(dP, dP);
    if (a > 1e-10) {
        double b = ddot(oP, dP);
        double cc = ddot(oP, oP) - r * r;
        double disc = b * b - a * cc;
        // Grazing: the line's distance to the axis is within eps of r.
        DVec closest = oP - dP * (b / a);
        if (std::abs(std::sqrt(ddot(closest, closest)) - r) < eps * r) *ambiguous = true;
        if (disc >= 0) {
            double sq = std::sqrt(disc);
            for (double root : {(-b - sq) / a, (-b + sq) / a}) {
                double axial = oA + root * dA;
                if (std::abs(root) < eps) *ambiguous = true;
                if (std::abs(std::abs(axial) - h) < eps) *ambiguous = true;
                if (root > 0 && std::abs(axial) <= h && root < best) {
                    best = root;
                    part = 0;
                    found = true;
                }
            }
        }
    } else if (std::abs(std::sqrt(ddot(oP, oP)) - r) < eps * r) {
        *ambiguous = true;
    }
    if (std::abs(dA) > 1e-12) {
        for (double side : {1.0, -1.0}) {
            double root = (side * h - oA) / dA;
            DVec radial = oP + dP * root;
            double rr = std::sqrt(ddot(radial, radial));
            if (std::abs(root) < eps) *ambiguous = true;
            if (std::abs(rr - r) < eps) *ambiguous = true;
            if (root > 0 && rr <= r && root < best) {
                best = root;
                part = side;
                found = true;
            }
        }
    }
    *tOut = best;
    *partOut = part;
    return found;
}

TEST(RandomIntersect, CylinderHitsLieOnSurfaceAndAgreeWithReference) {
    RandomRays rnd(5678);
    int hits = 0, checked = 0, capHits = 0;
    for (int i = 0; i < kRandomRays; ++i) {
        rt::Cylinder c = makeCylinder(rnd.point(2), rnd.direction(), Float(rnd.uniform(0.3, 1.5)),
                                      Float(rnd.uniform(0.2, 2)));
        Ray ray = rnd.aimedRay(c.center, 2.5);
        Float t = -1, part = 99;
        bool hit = c.intersect(ray, rt::kInfinity, &t, &part);
        if (hit) {
            // The reported point lies on the reported part of the surface.
            Vec3 d = ray.at(t) - c.center;
            Float axial = rt::dot(d, c.axis);
            Float radial = rt::length(d - c.axis * axial);
            if (part == rt::kCylinderBody) {
                EXPECT_LT(std::abs(radial - c.radius), 1e-4) << "ray " << i;
                EXPECT_LE(std::abs(axial), c.halfHeight + 1e-4) << "ray " << i;
            } else {
                ASSERT_TRUE(part == rt::kCylinderTopCap || part == rt::kCylinderBottomCap) << part;
                EXPECT_LT(std::abs(axial - part * c.halfHeight), 1e-4) << "ray " << i;
                EXPECT_LE(radial, c.radius + 1e-4) << "ray " << i;
            }
            EXPECT_GT(t, 0);
        }
        double refT, refPart;
        bool ambiguous;
        bool refHit = referenceCylinder(c, ray, &refT, &refPart, &ambiguous);
        if (ambiguous) continue;
        ++checked;
        ASSERT_EQ(hit, refHit) << "ray " << i;
        if (!hit) continue;
        ++hits;
        if (part != rt::kCylinderBody) ++capHits;
        EXPECT_EQ(double(part), refPart) << "ray " << i;
        EXPECT_NEAR(t, refT, 1e-5 * (1 + refT)) << "ray " << i;
    }
    EXPECT_GT(checked, kRandomRays * 8 / 10);
    EXPECT_GT(hits, kRandomRays / 10);
    EXPECT_GT(capHits, kRandomRays / 50);
    EXPECT_LT(hits, checked - kRandomRays / 10);
}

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
