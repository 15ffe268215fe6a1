// Rays that leave a surface: offsetRayOrigin() must move a hit point far
// enough off its surface that the new ray does not meet that surface again
// (no acne), whatever the primitive's shape, size and distance from the
// origin, and no farther than float rounding needs (far from the origin a
// wide offset moves shadows: at 1000 units the old 2e-5 |p| was 0.02).
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

#include "raytracer/core/math.h"
#include "raytracer/core/ray.h"
#include "raytracer/geometry/hit.h"
#include "raytracer/io/scene_loader.h"
#include "raytracer/render/renderer.h"
#include "raytracer/scene/scene.h"
#include "test_helpers.h"

using rt::Float;
using rt::Hit;
using rt::Ray;
using rt::Scene;
using rt::Vec3;

namespace {

nlohmann::json toJson(const Vec3 &v) { return {v.x, v.y, v.z}; }

// A path-tracing scene of the one shape `shape`.
Scene sceneOf(nlohmann::json shape) {
    shape["material"] = {{"kd", 1}, {"ks", 0}, {"diffusecolor", {0.5, 0.5, 0.5}}};
    nlohmann::json scene = {
        {"rendermode", "pathtracing"},
        {"camera",
         {{"width", 4}, {"height", 4}, {"position", {0, 0, -5}}, {"lookAt", {0, 0, 0}}, {"upVector", {0, 1, 0}},
          {"fov", 40}}},
        {"scene", {{"backgroundcolor", {0, 0, 0}}, {"shapes", {shape}}}}};
    return rt::loadSceneFromString(scene.dump(), "offset.json", ".");
}

// A unit direction on the side of n: uniform over the hemisphere, or, one
// time in four, within 0.1 degree of the surface, where the error of the
// intersection test is largest.
Vec3 leaving(rt_test::RandomRays &random, const Vec3 &n) {
    Vec3 d = random.direction();
    if (random.uniform(0, 1) < 0.25) {
        d = rt::normalize(d - n * rt::dot(d, n));
        d = rt::normalize(d + n * Float(random.uniform(1e-5, 2e-3)));
    }
    return rt::dot(d, n) < 0 ? -d : d;
}

// Places from the origin out to 10^4 units, in random directions.
Vec3 placeAt(rt_test::RandomRays &random, double distance) {
    return random.direction() * Float(distance);
}

constexpr double kDistances[] = {0, 1, 100, 1000, 10000};
constexpr int kHitsPerShape = 64;
constexpr int kRaysPerHit = 16;

}  // namespace

// One plane is met once at most: no ray leaving a lone triangle, on either
// side, may meet it. Triangles of three sizes and three shapes (equilateral,
// a sliver whose third corner lies 1% of an edge off the opposite edge, and
// one with a 1-degree corner), from the origin out to 10^4 units.
TEST(RayOffset, NoTriangleMeetsTheRaysThatLeaveIt) {
    rt_test::RandomRays random(7);
    int rays = 0, selfHits = 0;
    for (double distance : kDistances) {
        for (double size : {1e-5, 1e-2, 1.0, 100.0}) {
            // Smaller than about 10^4 ulps of its place, a triangle's corners
            // are rounded out of shape.
            if (size < distance * 1e-3) continue;
            for (int shape = 0; shape < 3; ++shape) {
                for (int instance = 0; instance < 4; ++instance) {
                    Vec3 centre = placeAt(random, distance);
                    Vec3 u = random.direction();
                    Vec3 v = rt::normalize(rt::cross(u, random.direction()));
                    Vec3 w = rt::cross(v, u);
                    Float s = Float(size);
                    Vec3 a = centre - u * (s / 2), b = centre + u * (s / 2), c;
                    if (shape == 0) c = centre + w * (s * Float(0.866));
                    else if (shape == 1) c = centre + u * (s * Float(0.3)) + w * (s * Float(0.01));
                    else c = a + (u * std::cos(Float(0.01745)) + w * std::sin(Float(0.01745))) * s;
                    Scene scene = sceneOf({{"type", "triangle"}, {"v0", toJson(a)}, {"v1", toJson(b)}, {"v2", toJson(c)}});
                    for (int k = 0; k < kHitsPerShape; ++k) {
                        // Aimed from either side at a random point inside.
                        double b1 = random.uniform(0, 1), b2 = random.uniform(0, 1);
                        if (b1 + b2 > 1) b1 = 1 - b1, b2 = 1 - b2;
                        Vec3 target = a + (b - a) * Float(b1) + (c - a) * Float(b2);
                        Vec3 n = rt::normalize(rt::cross(b - a, c - a));
                        Vec3 from = target + leaving(random, random.uniform(0, 1) < 0.5 ? n : -n) * (s * 2);
                        Ray in{from, rt::normalize(target - from)};
                        Hit hit;
                        if (!scene.intersect(in, rt::kInfinity, &hit)) continue;
                        rt::SurfaceInteraction si = scene.interaction(in, hit);
                        for (int r = 0; r < kRaysPerHit; ++r) {
                            Vec3 side = r % 2 ? si.geometricNormal : -si.geometricNormal;
                            Vec3 d = leaving(random, side);
                            Ray out{si.spawnOrigin(d), d};
                            Hit again;
                            ++rays;
                            if (scene.intersect(out, rt::kInfinity, &again) || scene.occluded(out, rt::kInfinity)) {
                                if (++selfHits <= 3)
                                    ADD_FAILURE() << "self-hit at distance " << distance << ", size " << size
                                                  << ", shape " << shape << ": t = " << again.t
                                                  << ", cos = " << rt::dot(d, si.geometricNormal);
                            }
                        }
                    }
                }
            }
        }
    }
    EXPECT_EQ(selfHits, 0) << "of " << rays << " rays";
    EXPECT_GT(rays, 30000);
}

// Spheres and cylinders (caps included) are convex: a ray leaving one
// outward never meets it again, and one leaving inward meets it only across
// its inside, at no less than half the chord a double-precision
// computation gives (for a sphere; a cylinder's chord is only bounded below
// by the sphere inside it, so there only outward rays are checked).
TEST(RayOffset, NoSphereOrCylinderMeetsItsOwnRaysAtTheirStart) {
    rt_test::RandomRays random(11);
    int rays = 0, selfHits = 0;
    for (double distance : kDistances) {
        for (double radius : {1e-5, 1e-2, 1.0, 100.0}) {
            if (radius < distance * 1e-3) continue;
            for (int kind = 0; kind < 2; ++kind) {
                Vec3 centre = placeAt(random, distance);
                Scene scene = kind == 0 ? sceneOf({{"type", "sphere"}, {"center", toJson(centre)}, {"radius", radius}})
                                        : sceneOf({{"type", "cylinder"},
                                                   {"center", toJson(centre)},
                                                   {"axis", toJson(random.direction())},
                                                   {"radius", radius},
                                                   {"height", radius * random.uniform(0.2, 3)}});
                for (int k = 0; k < 4 * kHitsPerShape; ++k) {
                    Vec3 from = centre + random.direction() * Float(radius * 8);
                    Vec3 aim = centre + random.direction() * Float(radius * random.uniform(0, 0.9));
                    Ray in{from, rt::normalize(aim - from)};
                    Hit hit;
                    if (!scene.intersect(in, rt::kInfinity, &hit)) continue;
                    rt::SurfaceInteraction si = scene.interaction(in, hit);
                    for (int r = 0; r < kRaysPerHit; ++r) {
                        bool outward = kind == 1 || r % 2 == 0;
                        Vec3 d = leaving(random, outward ? si.geometricNormal : -si.geometricNormal);
                        Ray out{si.spawnOrigin(d), d};
                        Hit again;
                        ++rays;
                        bool met = scene.intersect(out, rt::kInfinity, &again);
                        bool bad = outward ? met : false;
                        if (!outward) {
                            // Chord from the true surface point along d.
                            rt_test::DVec o = rt_test::dv(si.p) - rt_test::dv(centre);
                            double along = -2 * rt_test::ddot(o, rt_test::dv(d));
                            bad = met && again.t < 0.5 * along;
                        }
                        if (bad && ++selfHits <= 3)
                            ADD_FAILURE() << (kind ? "cylinder" : "sphere") << " at distance " << distance
                                          << ", radius " << radius << (outward ? ", outward" : ", inward")
                                          << ": t = " << again.t;
                    }
                }
            }
        }
    }
    EXPECT_EQ(selfHits, 0) << "of " << rays << " rays";
    EXPECT_GT(rays, 20000);
}

// The ground of many scenes: a sphere of radius 1000 whose top touches the
// origin, where the objects stand. Its points near the origin are small
// numbers, but they come from the centre 1000 units away and carry its
// rounding (6e-5 there): an offset scaled by |p| left the whole ground
// shadowing itself in rings (and 2e-6 |p| everywhere). Rays leaving it
// within 0.5% of its radius from the origin, outward, must meet nothing.
TEST(RayOffset, AGroundSphereDoesNotShadowItselfNearTheOrigin) {
    rt_test::RandomRays random(13);
    int rays = 0, selfHits = 0;
    for (int k = 0; k < 9; ++k) {
        Vec3 up = random.direction();
        // Radius 1000 and 100 in scene units, and a millimetre-sized scene.
        const Float radii[3] = {1000, 100, Float(1e-3)};
        Float radius = radii[k % 3];
        Vec3 centre = -up * radius;
        Scene scene = sceneOf({{"type", "sphere"}, {"center", toJson(centre)}, {"radius", radius}});
        for (int i = 0; i < 256; ++i) {
            Vec3 aim = random.point(0.005 * radius);
            aim = aim - up * rt::dot(aim, up);  // on the tangent plane at the origin
            Vec3 from = aim + (up * 3 + random.point(1)) * (radius / 1000);
            Ray in{from, rt::normalize(aim - from)};
            Hit hit;
            if (!scene.intersect(in, rt::kInfinity, &hit)) continue;
            rt::SurfaceInteraction si = scene.interaction(in, hit);
            for (int r = 0; r < kRaysPerHit; ++r) {
                Vec3 d = leaving(random, si.geometricNormal);
                Ray out{si.spawnOrigin(d), d};
                Ray shadow{si.shadowRayOrigin(d), d};
                ++rays;
                Hit again;
                if ((scene.intersect(out, rt::kInfinity, &again) || scene.occluded(shadow, rt::kInfinity)) &&
                    ++selfHits <= 3)
                    ADD_FAILURE() << "radius " << radius << ": t = " << again.t << ", cos = " << rt::dot(d, si.geometricNormal);
            }
        }
    }
    EXPECT_EQ(selfHits, 0) << "of " << rays << " rays";
    EXPECT_GT(rays, 20000);
}

// The other side of the trade: the ray starts within a few dozen ulps of
// its surface point, so that 1000 units from the origin a shadow falls
// where it falls at the origin.
TEST(RayOffset, StaysWithinAFewDozenUlpsOfTheSurface) {
    for (double distance : {1e-3, 1.0, 1000.0, 1e5}) {
        for (const Vec3 &n : {Vec3(0, 1, 0), rt::normalize(Vec3(1, 2, 3))}) {
            Vec3 p = rt::normalize(Vec3(1, -0.5, 0.25)) * Float(distance);
            Vec3 o = rt::offsetRayOrigin(p, n, n, rt::maxComponent(rt::abs(p)));
            Float magnitude = rt::maxComponent(rt::abs(p));
            Float ulp = std::nextafter(magnitude, rt::kInfinity) - magnitude;
            EXPECT_GT(rt::dot(o - p, n), 0) << distance;
            EXPECT_LE(rt::length(o - p), 40 * ulp) << "at " << distance << " units";
        }
    }
}

// End to end: a ball resting on a floor under a point light (Whitted mode,
// no noise, no fall-off with distance), framed on its contact shadow at
// 1/120 unit per pixel, renders the same 1000 units from the origin as at
// it, and the same scaled down to 1e-4 (a scene 2 mm across in metres).
// With the old offset of 2e-5 |p| + 1e-6 the rays started 0.02 units off
// the surface far out and the shadow's edge moved by a pixel all round;
// scaled down, the 1e-6 alone was 1% of the ball.
TEST(RayOffset, AShadowFarFromTheOriginOrScaledDownFallsWhereItFallsAtTheOrigin) {
    auto render = [](const Vec3 &shift, Float scale) {
        auto at = [&](const Vec3 &v) { return toJson(v * scale + shift); };
        nlohmann::json material = {{"kd", 0.9}, {"ks", 0}, {"diffusecolor", {0.8, 0.8, 0.8}}};
        nlohmann::json shapes = {
            {{"type", "triangle"}, {"v0", at({-5, 0, -5})}, {"v1", at({-5, 0, 5})}, {"v2", at({5, 0, 5})},
             {"material", material}},
            {{"type", "triangle"}, {"v0", at({-5, 0, -5})}, {"v1", at({5, 0, 5})}, {"v2", at({5, 0, -5})},
             {"material", material}},
            {{"type", "sphere"}, {"center", at({0, 1, 0})}, {"radius", scale}, {"material", material}}};
        nlohmann::json scene = {
            {"rendermode", "phong"},
            {"camera",
             {{"width", 128}, {"height", 96}, {"position", at({0.6, 0.5, -2.2})}, {"lookAt", at({0.6, 0, -0.8})},
              {"upVector", {0, 1, 0}}, {"fov", 30}}},
            {"scene",
             {{"backgroundcolor", {0, 0, 0}},
              {"ambientlight", {0.05, 0.05, 0.05}},
              {"lightsources", {{{"type", "pointlight"}, {"position", at({2, 4, -1})}, {"intensity", {1, 1, 1}}}}},
              {"shapes", shapes}}}};
        Scene loaded = rt::loadSceneFromString(scene.dump(), "shadow.json", ".");
        auto integrator = rt::makeIntegrator(loaded);
        rt::RenderOptions options;
        options.samplesPerPixel = 1;
        return rt::render(loaded, *integrator, options, nullptr);
    };
    rt::RgbImage near = render(Vec3(0), 1), far = render(Vec3(1000, 1000, -1000), 1),
                 small = render(Vec3(0), Float(1e-4));
    int lit = 0, dark = 0, movedFar = 0, movedSmall = 0;
    for (int y = 0; y < near.height; ++y)
        for (int x = 0; x < near.width; ++x) {
            float a = near.at(x, y, 1);
            (a > 0.1f ? lit : dark) += 1;
            movedFar += std::abs(a - far.at(x, y, 1)) > 0.05f;
            movedSmall += std::abs(a - small.at(x, y, 1)) > 0.05f;
        }
    // The frame holds both the shadow and lit floor.
    EXPECT_GT(lit, 1000);
    EXPECT_GT(dark, 1000);
    EXPECT_LE(movedFar, 8) << "pixels that changed 1000 units from the origin";
    EXPECT_LE(movedSmall, 8) << "pixels that changed scaled down to 1e-4";
}

// A shadow ray stops short of its light by more than the rounding of the
// light's point (shadowReach). A small emissive ball resting on a floor,
// path traced (direct light only) at the origin and 1000 units out with
// the same samples: the floor's glow around the ball is the same. With the
// 0.01%-of-the-way rule alone the ball shadowed its own light there, 1000
// units out, for points nearer than about 0.6 units.
TEST(RayOffset, AnEmitterFarFromTheOriginDoesNotShadowItsOwnLight) {
    auto render = [](const Vec3 &shift) {
        auto at = [&](const Vec3 &v) { return toJson(v + shift); };
        nlohmann::json floor = {{"kd", 1}, {"ks", 0}, {"diffusecolor", {0.8, 0.8, 0.8}}};
        nlohmann::json lamp = {{"kd", 0}, {"ks", 0}, {"diffusecolor", {0, 0, 0}}, {"emission", {20, 20, 20}}};
        nlohmann::json shapes = {
            {{"type", "triangle"}, {"v0", at({-2, 0, -2})}, {"v1", at({-2, 0, 2})}, {"v2", at({2, 0, 2})}, {"material", floor}},
            {{"type", "triangle"}, {"v0", at({-2, 0, -2})}, {"v1", at({2, 0, 2})}, {"v2", at({2, 0, -2})}, {"material", floor}},
            {{"type", "sphere"}, {"center", at({0, 0.05, 0})}, {"radius", 0.05}, {"material", lamp}}};
        nlohmann::json scene = {
            {"rendermode", "pathtracing"},
            {"nbounces", 1},
            {"camera",
             {{"width", 32}, {"height", 32}, {"position", at({0, 0.6, -0.6})}, {"lookAt", at({0, 0, 0})},
              {"upVector", {0, 1, 0}}, {"fov", 30}}},
            {"scene", {{"backgroundcolor", {0, 0, 0}}, {"shapes", shapes}}}};
        Scene loaded = rt::loadSceneFromString(scene.dump(), "glow.json", ".");
        auto integrator = rt::makeIntegrator(loaded);
        rt::RenderOptions options;
        options.samplesPerPixel = 16;
        return rt::render(loaded, *integrator, options, nullptr);
    };
    rt::RgbImage near = render(Vec3(0)), far = render(Vec3(1000, 1000, -1000));
    double floorNear = 0, floorFar = 0;
    for (int y = 0; y < near.height; ++y)
        for (int x = 0; x < near.width; ++x) {
            // The floor only: the ball itself is far brighter.
            if (near.at(x, y, 1) > 5) continue;
            floorNear += near.at(x, y, 1);
            floorFar += far.at(x, y, 1);
        }
    ASSERT_GT(floorNear, 0);
    EXPECT_NEAR(floorFar / floorNear, 1, 0.01) << "the floor's light 1000 units out against at the origin";
}
