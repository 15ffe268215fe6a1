// Ray-sphere intersection and sphere UVs, with expectations computed by
// hand (the arithmetic is in the comments), plus a randomised cross-check
// against a double-precision reference.
#include <gtest/gtest.h>

#include <cmath>

#include "raytracer/core/math.h"
#include "raytracer/core/ray.h"
#include "raytracer/geometry/sphere.h"
#include "test_helpers.h"

using rt::Float;
using rt::Ray;
using rt::Vec2;
using rt::Vec3;
using rt_test::ddot;
using rt_test::dv;
using rt_test::DVec;
using rt_test::expectVecNear;
using rt_test::kRandomRays;
using rt_test::kSqrtHalf;
using rt_test::kTol;
using rt_test::makeRay;
using rt_test::RandomRays;

namespace {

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

// ------------------------------------------------ Randomised cross-check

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

}  // namespace
