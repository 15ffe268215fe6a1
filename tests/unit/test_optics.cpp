// reflect, refract and the exact dielectric Fresnel reflectance.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "raytracer/core/math.h"
#include "raytracer/render/optics.h"
#include "test_helpers.h"

using rt::Float;
using rt::Vec3;
using rt_test::expectVecNear;
using rt_test::kPiD;
using rt_test::kTol;

namespace {

double sinBetween(const Vec3 &a, const Vec3 &b) { return double(rt::length(rt::cross(a, b))); }

// ---------------------------------------------------------------- Fresnel

TEST(FresnelDielectric, NormalIncidence) {
    // F(1, n) = ((n - 1)/(n + 1))^2: 1.5 -> (0.5/2.5)^2 = 0.04;
    // 1.33 -> (0.33/2.33)^2 = 0.0200593...
    EXPECT_NEAR(rt::fresnelDielectric(1, 1.5f), 0.04, 1e-6);
    EXPECT_NEAR(rt::fresnelDielectric(1, 1.33f), (0.33 / 2.33) * (0.33 / 2.33), 1e-6);
    // The same from the dense side (eta = 1/n).
    EXPECT_NEAR(rt::fresnelDielectric(1, 1 / 1.5f), 0.04, 1e-6);
    // Matched media reflect nothing.
    EXPECT_NEAR(rt::fresnelDielectric(Float(0.3), 1), 0, 1e-7);
}

TEST(FresnelDielectric, GrazingIsTotal) {
    // cos = 0: both amplitude ratios are -1, F = 1.
    EXPECT_NEAR(rt::fresnelDielectric(0, 1.5f), 1, 1e-6);
    EXPECT_NEAR(rt::fresnelDielectric(1e-4f, 1.5f), 1, 1e-3);
    EXPECT_GT(rt::fresnelDielectric(1e-2f, 1.5f), 0.9);
}

TEST(FresnelDielectric, KnownValueAt45Degrees) {
    // eta 1.5, theta_i = 45 deg: sin_t = sin45/1.5 = 0.47140452, cos_t =
    // 0.88191710, cos_i = 0.70710678.
    // r_par = (1.5*0.70710678 - 0.88191710)/(1.5*0.70710678 + 0.88191710)
    //       = 0.17874307/1.94257727 = 0.09201336, squared 0.00846646;
    // r_perp = (0.70710678 - 1.5*0.88191710)/(0.70710678 + 1.5*0.88191710)
    //        = -0.61576887/2.02998243 = -0.30333705, squared 0.09201337
    // (at 45 degrees r_par = r_perp^2, a classical identity);
    // F = (0.00846646 + 0.09201337)/2 = 0.05023991.
    EXPECT_NEAR(rt::fresnelDielectric(std::sqrt(Float(0.5)), 1.5f), 0.05023991, 1e-6);
}

TEST(FresnelDielectric, TotalInternalReflectionBeyondCriticalAngle) {
    const Float eta = 1 / Float(1.5);
    const double critical = std::asin(1 / 1.5);  // 41.8103149 degrees
    for (double delta : {1e-3, 0.01, 0.1, 0.5}) {
        double theta = critical + delta;
        if (theta >= kPiD / 2) continue;
        EXPECT_EQ(rt::fresnelDielectric(Float(std::cos(theta)), eta), 1) << "theta " << theta;
    }
    for (double delta : {1e-3, 0.01, 0.1}) {
        Float f = rt::fresnelDielectric(Float(std::cos(critical - delta)), eta);
        EXPECT_LT(f, 1) << "delta " << delta;
        EXPECT_GT(f, 0);
    }
    // Well below the critical angle it is small (0.04 at normal incidence).
    EXPECT_LT(rt::fresnelDielectric(Float(std::cos(critical - 0.5)), eta), 0.1);
}

TEST(FresnelDielectric, ReciprocalAcrossTheBoundary) {
    // F(cos_i, eta) == F(cos_t, 1/eta), with sin_t = sin_i / eta.
    for (Float eta : {Float(1.33), Float(1.5), Float(2.4)}) {
        // Up to 81 degrees: nearer grazing, the reverse side sits at the
        // critical angle, where F(cos) has an infinite slope and float
        // rounding of cos_t alone moves F by ~1e-4.
        for (int i = 0; i <= 18; ++i) {
            double thetaI = (kPiD / 2) * i / 20.0;
            double sinT = std::sin(thetaI) / eta;
            double cosT = std::sqrt(1 - sinT * sinT);
            Float a = rt::fresnelDielectric(Float(std::cos(thetaI)), eta);
            Float b = rt::fresnelDielectric(Float(cosT), 1 / eta);
            EXPECT_NEAR(a, b, 1e-5 * std::max(1.0, double(a)) + 2e-6) << "eta " << eta << " theta " << thetaI;
        }
    }
}

TEST(FresnelDielectric, InUnitIntervalAndMonotoneFromOutside) {
    for (Float eta : {Float(1 / 2.4), Float(1 / 1.5), Float(1 / 1.33), Float(1.0001), Float(1.33), Float(1.5),
                      Float(2.4)}) {
        Float previous = 2;
        for (int i = 0; i <= 1000; ++i) {
            Float cosI = Float(i) / 1000;
            Float f = rt::fresnelDielectric(cosI, eta);
            EXPECT_GE(f, 0) << "eta " << eta << " cos " << cosI;
            EXPECT_LE(f, 1) << "eta " << eta << " cos " << cosI;
            EXPECT_TRUE(std::isfinite(f));
            // Unpolarised reflectance never increases as cos grows (towards
            // normal incidence) for either side of the boundary.
            EXPECT_LE(f, previous + 1e-6) << "eta " << eta << " cos " << cosI;
            previous = f;
        }
    }
    // Out-of-range cosines are clamped, not NaN.
    EXPECT_NEAR(rt::fresnelDielectric(Float(1.2), 1.5f), 0.04, 1e-6);
    EXPECT_NEAR(rt::fresnelDielectric(Float(-0.1), 1.5f), 1, 1e-6);
}

// ---------------------------------------------------------------- Refract

TEST(Refract, SnellsLawInPlane) {
    // n = +y facing the incident side; d = (sin a, -cos a, 0).
    const Vec3 n(0, 1, 0);
    for (Float eta : {Float(1.5), Float(1.33), Float(1 / 1.5)}) {
        for (double degrees : {0.0, 10.0, 30.0, 40.0, 60.0, 85.0}) {
            double a = degrees * kPiD / 180;
            double sinT = std::sin(a) / eta;  // n1 sin1 = n2 sin2, eta = n2/n1
            Vec3 d(Float(std::sin(a)), Float(-std::cos(a)), 0);
            Vec3 t;
            bool ok = rt::refract(d, n, eta, &t);
            if (sinT >= 1) {
                EXPECT_FALSE(ok) << "eta " << eta << " angle " << degrees;
                continue;
            }
            ASSERT_TRUE(ok) << "eta " << eta << " angle " << degrees;
            SCOPED_TRACE(::testing::Message() << "eta " << eta << " angle " << degrees);
            EXPECT_NEAR(rt::length(t), 1, kTol);
            // Transmitted: continues across the boundary (-y), on the same
            // side of the normal as d (+x), with sin_t = sin_i / eta.
            EXPECT_LT(t.y, 0);
            EXPECT_GE(t.x, 0);
            EXPECT_NEAR(t.x, sinT, 2e-6);
            EXPECT_NEAR(-t.y, std::sqrt(1 - sinT * sinT), 2e-6);
            EXPECT_NEAR(t.z, 0, 1e-7);
            // n1 sin1 = n2 sin2 with n1 = 1, n2 = eta.
            EXPECT_NEAR(sinBetween(d, -n), eta * sinBetween(t, -n), 1e-5);
        }
    }
}

TEST(Refract, GeneralOrientationUnitAndCoplanar) {
    std::mt19937 rng(7);
    std::normal_distribution<Float> g;
    for (int i = 0; i < 500; ++i) {
        Vec3 n = rt::normalize(Vec3(g(rng), g(rng), g(rng)));
        Vec3 d = rt::normalize(Vec3(g(rng), g(rng), g(rng)));
        if (rt::dot(d, n) > 0) d = -d;  // arrive from the side n faces
        if (rt::dot(d, n) > Float(-1e-3)) continue;
        Float eta = i % 2 ? Float(1.5) : Float(1 / 1.5);
        Vec3 t;
        double sinI = sinBetween(d, n);
        bool ok = rt::refract(d, n, eta, &t);
        if (sinI / eta >= 1 + 1e-5) {
            EXPECT_FALSE(ok);
            continue;
        }
        if (sinI / eta > 1 - 1e-3) continue;  // too close to TIR to call
        ASSERT_TRUE(ok);
        EXPECT_NEAR(rt::length(t), 1, kTol);
        EXPECT_LT(rt::dot(t, n), 0);  // crosses the boundary
        // Coplanar with d and n: t . (d x n) = 0.
        Vec3 planeNormal = rt::cross(d, n);
        EXPECT_NEAR(rt::dot(t, planeNormal), 0, 1e-5);
        // Snell: sin_i = eta sin_t.
        EXPECT_NEAR(sinI, eta * sinBetween(t, n), 2e-5);
        // Tangential components point the same way.
        Vec3 dTan = d - n * rt::dot(d, n), tTan = t - n * rt::dot(t, n);
        EXPECT_GE(rt::dot(dTan, tTan), 0);
    }
}

TEST(Refract, TotalInternalReflectionReturnsFalse) {
    // Glass to air (eta = 1/1.5) at 60 degrees: sin_t = 1.5 sin 60 = 1.299 > 1.
    const Vec3 n(0, 0, 1);
    Vec3 t(9, 9, 9);
    Vec3 d(Float(std::sin(kPiD / 3)), 0, Float(-std::cos(kPiD / 3)));
    EXPECT_FALSE(rt::refract(d, n, 1 / Float(1.5), &t));
    // Just beyond / below the critical angle asin(1/1.5).
    const double critical = std::asin(1 / 1.5);
    Vec3 beyond(Float(std::sin(critical + 1e-3)), 0, Float(-std::cos(critical + 1e-3)));
    EXPECT_FALSE(rt::refract(beyond, n, 1 / Float(1.5), &t));
    Vec3 below(Float(std::sin(critical - 1e-3)), 0, Float(-std::cos(critical - 1e-3)));
    ASSERT_TRUE(rt::refract(below, n, 1 / Float(1.5), &t));
    EXPECT_GT(t.x, 0.99);  // almost grazing on the far side
    // Entering the dense medium never fails, even at grazing.
    Vec3 grazing = rt::normalize(Vec3(1, 0, -1e-3f));
    ASSERT_TRUE(rt::refract(grazing, n, Float(1.5), &t));
    EXPECT_NEAR(t.x, 1 / 1.5, 1e-4);  // sin_t -> 1/1.5
}

TEST(Refract, NormalIncidencePassesStraight) {
    const Vec3 n = rt::normalize(Vec3(1, 2, -2));  // (1,2,-2)/3
    Vec3 t;
    for (Float eta : {Float(1.5), Float(1 / 1.5), Float(1)}) {
        ASSERT_TRUE(rt::refract(-n, n, eta, &t));
        expectVecNear(t, -n);
    }
    // eta = 1 never bends.
    Vec3 d = rt::normalize(Vec3(0.3f, -1, 0.2f));
    ASSERT_TRUE(rt::refract(d, Vec3(0, 1, 0), 1, &t));
    expectVecNear(t, d);
}

// ---------------------------------------------------------------- Reflect

TEST(Reflect, AngleInEqualsAngleOut) {
    // d = (1, -1, 0)/sqrt2 off the plane y = 0 -> (1, 1, 0)/sqrt2.
    const Float k = std::sqrt(Float(0.5));
    expectVecNear(rt::reflect(Vec3(k, -k, 0), Vec3(0, 1, 0)), Vec3(k, k, 0));
    // Normal incidence bounces straight back; the normal's sign is irrelevant.
    expectVecNear(rt::reflect(Vec3(0, 0, -1), Vec3(0, 0, 1)), Vec3(0, 0, 1));
    expectVecNear(rt::reflect(Vec3(k, -k, 0), Vec3(0, -1, 0)), Vec3(k, k, 0));

    std::mt19937 rng(11);
    std::normal_distribution<Float> g;
    for (int i = 0; i < 500; ++i) {
        Vec3 n = rt::normalize(Vec3(g(rng), g(rng), g(rng)));
        Vec3 d = rt::normalize(Vec3(g(rng), g(rng), g(rng)));
        Vec3 r = rt::reflect(d, n);
        EXPECT_NEAR(rt::length(r), 1, kTol);
        EXPECT_NEAR(rt::dot(r, n), -rt::dot(d, n), kTol);  // angle out = angle in
        // Tangential part preserved, and coplanar with d and n.
        expectVecNear(r - n * rt::dot(r, n), d - n * rt::dot(d, n));
        EXPECT_NEAR(rt::dot(r, rt::cross(d, n)), 0, kTol);
        // Involution.
        expectVecNear(rt::reflect(r, n), d);
    }
}

}  // namespace
