// Helpers shared by the unit tests: vector comparison, rays, and the random
// rays and double-precision vectors of the randomised intersection checks.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "raytracer/core/math.h"
#include "raytracer/core/ray.h"

namespace rt_test {

using rt::Float;
using rt::Ray;
using rt::Vec3;

inline constexpr double kTol = 1e-5;
inline constexpr double kPiD = 3.14159265358979323846;

inline void expectVecNear(const Vec3 &actual, const Vec3 &expected, double tol = kTol) {
    EXPECT_NEAR(actual.x, expected.x, tol);
    EXPECT_NEAR(actual.y, expected.y, tol);
    EXPECT_NEAR(actual.z, expected.z, tol);
}

inline Ray makeRay(Vec3 o, Vec3 d) { return Ray{o, d}; }

inline const Float kSqrtHalf = std::sqrt(Float(0.5));  // 1/sqrt(2) = 0.70710678

// ------------------------------------------------ Randomised cross-checks

// Reference intersectors work in double.
struct DVec {
    double x, y, z;
};
inline DVec dv(const Vec3 &v) { return {v.x, v.y, v.z}; }
inline DVec operator+(DVec a, DVec b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline DVec operator-(DVec a, DVec b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline DVec operator*(DVec a, double s) { return {a.x * s, a.y * s, a.z * s}; }
inline double ddot(DVec a, DVec b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline DVec dcross(DVec a, DVec b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }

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

inline constexpr int kRandomRays = 10000;

// A path-traced diffuse floor and sphere under one square arealight of
// half edge `lightHalfEdge`, for the sampler and adaptive-sampling tests.
inline std::string litFloorScene(int width, int height, double lightHalfEdge, double intensity) {
    auto number = [](double v) { return std::to_string(v); };
    return R"({
  "rendermode": "pathtracing", "nbounces": 3,
  "camera": {"width": )" + std::to_string(width) + R"(, "height": )" + std::to_string(height) +
           R"(, "position": [0, 1.2, -4], "lookAt": [0, 0.3, 0],
             "upVector": [0, 1, 0], "fov": 50},
  "scene": {"backgroundcolor": [0.2, 0.25, 0.3],
    "lightsources": [{"type": "arealight", "position": [0, 2.5, 0], "u": [)" + number(lightHalfEdge) +
           R"(, 0, 0], "v": [0, 0, )" + number(lightHalfEdge) + R"(],
                      "intensity": [)" + number(intensity) + ", " + number(intensity) + ", " + number(intensity) +
           R"(]}],
    "shapes": [
      {"type": "triangle", "v0": [-3, 0, -3], "v1": [-3, 0, 3], "v2": [3, 0, 3],
       "material": {"kd": 0.8, "ks": 0, "diffusecolor": [0.8, 0.8, 0.8]}},
      {"type": "triangle", "v0": [-3, 0, -3], "v1": [3, 0, 3], "v2": [3, 0, -3],
       "material": {"kd": 0.8, "ks": 0, "diffusecolor": [0.8, 0.8, 0.8]}},
      {"type": "sphere", "center": [0, 0.5, 0], "radius": 0.5,
       "material": {"kd": 0.9, "ks": 0, "diffusecolor": [0.9, 0.4, 0.3]}}]}})";
}

}  // namespace rt_test
