// Ray-cylinder intersection (closed: body and two caps), cylinder UVs and
// bounds, with expectations computed by hand (the arithmetic is in the
// comments), plus a randomised cross-check against a double-precision
// reference.
#include <gtest/gtest.h>

#include <cmath>

#include "raytracer/core/math.h"
#include "raytracer/core/ray.h"
#include "raytracer/geometry/aabb.h"
#include "raytracer/geometry/cylinder.h"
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

// ------------------------------------------------ Randomised cross-check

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

}  // namespace
