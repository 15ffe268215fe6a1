// Camera: the orientation rule of SCENE_FORMAT.md (right = normalize(up x
// forward), image up = forward x right, pixel (0,0) top-left), the vertical
// field of view, and the thin lens (aperture = diameter, plane of focus).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "raytracer/core/math.h"
#include "raytracer/core/ray.h"
#include "raytracer/scene/camera.h"
#include "test_helpers.h"

using rt::Float;
using rt::Ray;
using rt::Vec2;
using rt::Vec3;
using rt_test::expectVecNear;
using rt_test::kPiD;
using rt_test::kTol;

namespace {

double angleBetween(const Vec3 &a, const Vec3 &b) {
    double c = double(rt::dot(a, b)) / (double(rt::length(a)) * double(rt::length(b)));
    return std::acos(std::max(-1.0, std::min(1.0, c)));
}

// Origin, looking down +z, up +y.
rt::CameraDescription axisCamera(int width = 200, int height = 100, Float fov = 60) {
    rt::CameraDescription d;
    d.width = width;
    d.height = height;
    d.position = Vec3(0, 0, 0);
    d.lookAt = Vec3(0, 0, 1);
    d.up = Vec3(0, 1, 0);
    d.verticalFovDegrees = fov;
    return d;
}

TEST(Camera, FrameFollowsOrientationRule) {
    // right = normalize(up x forward) = (0,1,0) x (0,0,1)
    //       = (1*1 - 0*0, 0*0 - 0*1, 0*0 - 1*0) = (1, 0, 0);
    // image up = forward x right = (0,0,1) x (1,0,0) = (0, 1, 0).
    rt::Camera cam(axisCamera());
    expectVecNear(cam.forward(), Vec3(0, 0, 1));
    expectVecNear(cam.right(), Vec3(1, 0, 0));
    expectVecNear(cam.upDirection(), Vec3(0, 1, 0));
    EXPECT_EQ(cam.width(), 200);
    EXPECT_EQ(cam.height(), 100);
    EXPECT_FALSE(cam.isThinLens());
}

TEST(Camera, PixelRightOfCentreHasPositiveX) {
    rt::Camera cam(axisCamera());
    Ray r = cam.generateRay(Float(100 + 10.5), Float(50.5));
    EXPECT_GT(r.d.x, 0);
    EXPECT_GT(r.d.z, 0);
    Ray l = cam.generateRay(Float(100 - 10.5), Float(50.5));
    EXPECT_LT(l.d.x, 0);
    expectVecNear(r.o, Vec3(0, 0, 0));
    // Below the centre (larger py) looks down.
    EXPECT_LT(cam.generateRay(100, 80).d.y, 0);
    EXPECT_GT(cam.generateRay(100, 20).d.y, 0);
}

TEST(Camera, CentrePixelLooksExactlyForward) {
    // Odd size: pixel (50, 25) has its centre at (50.5, 25.5) = (w/2, h/2),
    // where x = 2*50.5/101 - 1 = 0 and y = 1 - 2*25.5/51 = 0.
    rt::Camera cam(axisCamera(101, 51, 45));
    Ray r = cam.generateRay(Float(50.5), Float(25.5));
    expectVecNear(r.d, Vec3(0, 0, 1), 1e-6);
    // Even size: the centre of the film is the pixel corner (w/2, h/2).
    rt::Camera even(axisCamera(200, 100, 45));
    expectVecNear(even.generateRay(100, 50).d, Vec3(0, 0, 1), 1e-6);
    // Rays are unit length.
    EXPECT_NEAR(rt::length(even.generateRay(13.25f, 77.5f).d), 1, kTol);
}

TEST(Camera, VerticalFovAtTopAndBottomEdges) {
    const Float fov = 60;
    rt::Camera cam(axisCamera(200, 100, fov));
    // Top-centre edge (w/2, 0): direction forward + up tan(fov/2), at angle
    // fov/2 = 30 degrees above forward, in the y-z plane.
    Ray top = cam.generateRay(100, 0);
    EXPECT_NEAR(angleBetween(top.d, Vec3(0, 0, 1)), rt::radians(fov / 2), 1e-5);
    EXPECT_NEAR(top.d.x, 0, 1e-6);
    EXPECT_GT(top.d.y, 0);
    // (0, sin 30, cos 30) = (0, 0.5, 0.8660254).
    expectVecNear(top.d, Vec3(0, 0.5f, std::sqrt(Float(3)) / 2));
    Ray bottom = cam.generateRay(100, 100);
    expectVecNear(bottom.d, Vec3(0, -0.5f, std::sqrt(Float(3)) / 2));
}

TEST(Camera, HorizontalFovFromAspect) {
    const Float fov = 50;
    rt::Camera cam(axisCamera(300, 100, fov));
    // Horizontal half-angle atan(aspect * tan(fov/2)) = atan(3 tan 25 deg)
    // = atan(3 * 0.46630766) = atan(1.39892297) = 54.44 degrees.
    double expected = std::atan(3.0 * std::tan(50.0 / 2 * kPiD / 180));
    Ray right = cam.generateRay(300, 50);
    Ray left = cam.generateRay(0, 50);
    EXPECT_NEAR(angleBetween(right.d, Vec3(0, 0, 1)), expected, 1e-5);
    EXPECT_NEAR(angleBetween(left.d, Vec3(0, 0, 1)), expected, 1e-5);
    EXPECT_GT(right.d.x, 0);
    EXPECT_LT(left.d.x, 0);
    EXPECT_NEAR(right.d.y, 0, 1e-6);
    EXPECT_NEAR(left.d.y, 0, 1e-6);
}

TEST(Camera, PixelZeroIsTopLeft) {
    // (0,0): x = -aspect tan(fov/2), y = +tan(fov/2): left (x < 0) and up.
    // With fov 90, 200 x 100: unnormalised (-2, 1, 1) -> /sqrt(6).
    rt::Camera cam(axisCamera(200, 100, 90));
    Ray r = cam.generateRay(0, 0);
    EXPECT_LT(r.d.x, 0);
    EXPECT_GT(r.d.y, 0);
    const Float s6 = std::sqrt(Float(6));
    expectVecNear(r.d, Vec3(-2 / s6, 1 / s6, 1 / s6));
    // Bottom-right corner (w, h): (2, -1, 1)/sqrt 6.
    expectVecNear(cam.generateRay(200, 100).d, Vec3(2 / s6, -1 / s6, 1 / s6));
}

TEST(Camera, NonAxisAlignedFrameIsOrthonormal) {
    // position (1,2,3), lookAt (4,2,-1): forward = (3,0,-4)/5 = (0.6, 0, -0.8);
    // right = normalize((0,1,0) x (0.6,0,-0.8))
    //       = (1*(-0.8) - 0*0, 0*0.6 - 0*(-0.8), 0*0 - 1*0.6) = (-0.8, 0, -0.6);
    // up = forward x right = (0, 0.64 + 0.36, 0) = (0, 1, 0).
    rt::CameraDescription d = axisCamera(160, 90, 40);
    d.position = Vec3(1, 2, 3);
    d.lookAt = Vec3(4, 2, -1);
    rt::Camera cam(d);
    expectVecNear(cam.forward(), Vec3(0.6f, 0, -0.8f));
    expectVecNear(cam.right(), Vec3(-0.8f, 0, -0.6f));
    expectVecNear(cam.upDirection(), Vec3(0, 1, 0));
    EXPECT_NEAR(rt::dot(cam.right(), cam.forward()), 0, 1e-6);
    EXPECT_NEAR(rt::dot(cam.right(), cam.upDirection()), 0, 1e-6);
    EXPECT_NEAR(rt::dot(cam.upDirection(), cam.forward()), 0, 1e-6);
    EXPECT_NEAR(rt::length(cam.right()), 1, 1e-6);

    // A tilted up vector that is not perpendicular to forward: the frame is
    // still orthonormal and right-handed as the rule gives it.
    d.position = Vec3(1, 2, 3);
    d.lookAt = Vec3(-2, 5, 7);
    d.up = Vec3(0.3f, 1, 0.2f);
    rt::Camera tilted(d);
    Vec3 f = rt::normalize(d.lookAt - d.position);
    Vec3 r = rt::normalize(rt::cross(d.up, f));
    expectVecNear(tilted.forward(), f);
    expectVecNear(tilted.right(), r);
    expectVecNear(tilted.upDirection(), rt::cross(f, r));
    EXPECT_NEAR(rt::dot(tilted.right(), tilted.forward()), 0, 1e-6);
    EXPECT_NEAR(rt::dot(tilted.right(), tilted.upDirection()), 0, 1e-6);
    EXPECT_NEAR(rt::dot(tilted.upDirection(), tilted.forward()), 0, 1e-6);
    EXPECT_NEAR(rt::length(tilted.upDirection()), 1, 1e-6);
    EXPECT_GT(rt::dot(tilted.upDirection(), d.up), 0);  // image up follows the given up
    // Pixel right of centre moves along +right.
    Ray centre = tilted.generateRay(80, 45), rightRay = tilted.generateRay(120, 45);
    EXPECT_GT(rt::dot(rightRay.d - centre.d, tilted.right()), 0);
    expectVecNear(centre.d, f);
    expectVecNear(centre.o, d.position);
}

// Where a ray meets the plane forward . (p - position) = distance.
Vec3 onPlane(const Ray &ray, const Vec3 &position, const Vec3 &forward, Float distance) {
    Float t = (distance - rt::dot(ray.o - position, forward)) / rt::dot(ray.d, forward);
    return ray.at(t);
}

TEST(Camera, ThinLensRaysConvergeOnPlaneOfFocus) {
    rt::CameraDescription d = axisCamera(160, 90, 40);
    d.position = Vec3(1, 2, 3);
    d.lookAt = Vec3(4, 2, -1);  // |lookAt - position| = 5
    d.aperture = Float(0.5);
    d.focusDistance = Float(7.5);
    rt::Camera cam(d);
    ASSERT_TRUE(cam.isThinLens());
    rt::CameraDescription pinDesc = d;
    pinDesc.aperture = 0;
    rt::Camera pinhole(pinDesc);
    ASSERT_FALSE(pinhole.isThinLens());

    const Vec2 films[] = {Vec2(80, 45), Vec2(0, 0), Vec2(160, 90), Vec2(17.3f, 61.8f)};
    const Vec2 lenses[] = {Vec2(0.5f, 0.5f), Vec2(0, 0), Vec2(0.99f, 0.3f), Vec2(0.1f, 0.9f), Vec2(0.7f, 0.7f),
                           Vec2(0.25f, 0.6f)};
    for (const Vec2 &film : films) {
        Ray pin = pinhole.generateRay(film.x, film.y);
        Vec3 focus = onPlane(pin, d.position, cam.forward(), d.focusDistance);
        for (const Vec2 &lens : lenses) {
            SCOPED_TRACE(::testing::Message() << "film (" << film.x << "," << film.y << ") lens (" << lens.x << ","
                                              << lens.y << ")");
            Ray r = cam.generateRay(film.x, film.y, lens);
            EXPECT_NEAR(rt::length(r.d), 1, kTol);
            expectVecNear(onPlane(r, d.position, cam.forward(), d.focusDistance), focus, 2e-5 * 10);
        }
    }
    // The lens centre sample is the pinhole ray itself.
    Ray c = cam.generateRay(30, 20, Vec2(0.5f, 0.5f));
    Ray p = pinhole.generateRay(30, 20);
    expectVecNear(c.o, p.o);
    expectVecNear(c.d, p.d);
}

TEST(Camera, LensRadiusIsHalfTheAperture) {
    rt::CameraDescription d = axisCamera(100, 100, 45);
    d.aperture = Float(0.8);  // radius 0.4
    rt::Camera cam(d);
    // Extremes of the concentric map: (1, 0.5) -> r = 1, theta = 0: +right;
    // (0.5, 1) -> r = 1, theta = pi/2: +up; (0, 0) -> corner, r = 1.
    expectVecNear(cam.generateRay(50, 50, Vec2(1, 0.5f)).o, Vec3(0.4f, 0, 0));
    expectVecNear(cam.generateRay(50, 50, Vec2(0, 0.5f)).o, Vec3(-0.4f, 0, 0));
    expectVecNear(cam.generateRay(50, 50, Vec2(0.5f, 1)).o, Vec3(0, 0.4f, 0));
    EXPECT_NEAR(rt::length(cam.generateRay(50, 50, Vec2(0, 0)).o), 0.4, kTol);
    EXPECT_NEAR(rt::length(cam.generateRay(50, 50, Vec2(1, 1)).o), 0.4, kTol);

    std::mt19937 rng(42);
    std::uniform_real_distribution<Float> u(0, 1);
    Float maxRadius = 0;
    for (int i = 0; i < 2000; ++i) {
        Ray r = cam.generateRay(u(rng) * 100, u(rng) * 100, Vec2(u(rng), u(rng)));
        // Origins lie on the lens disc: in the plane z = 0 within radius 0.4.
        EXPECT_NEAR(r.o.z, 0, 1e-6);
        Float radius = rt::length(r.o);
        EXPECT_LE(radius, 0.4 + 1e-6);
        maxRadius = std::max(maxRadius, radius);
    }
    EXPECT_GT(maxRadius, 0.39);
}

TEST(Camera, FocusDistanceDefaultsToLookAtDistance) {
    // No focusdistance: |lookAt - position| = |(3,0,-4)| = 5.
    rt::CameraDescription d = axisCamera(160, 90, 40);
    d.position = Vec3(1, 2, 3);
    d.lookAt = Vec3(4, 2, -1);
    d.aperture = 1;
    d.focusDistance = -1;
    rt::Camera cam(d);
    d.aperture = 0;
    rt::Camera pinhole(d);
    for (const Vec2 &film : {Vec2(80, 45), Vec2(5, 85), Vec2(150, 3)}) {
        Ray pin = pinhole.generateRay(film.x, film.y);
        Vec3 focus = onPlane(pin, d.position, cam.forward(), 5);
        for (const Vec2 &lens : {Vec2(0.1f, 0.2f), Vec2(0.9f, 0.6f), Vec2(0.4f, 0.95f)}) {
            Ray r = cam.generateRay(film.x, film.y, lens);
            expectVecNear(onPlane(r, d.position, cam.forward(), 5), focus, 1e-4);
            // ... and not on another plane.
            Vec3 off = onPlane(r, d.position, cam.forward(), 8);
            Vec3 offPin = onPlane(pin, d.position, cam.forward(), 8);
            EXPECT_GT(rt::length(off - offPin), 0.01);
        }
    }
    // The image centre focuses at lookAt itself.
    Ray r = cam.generateRay(80, 45, Vec2(0.9f, 0.1f));
    expectVecNear(onPlane(r, d.position, cam.forward(), 5), Vec3(4, 2, -1), 1e-4);
}

}  // namespace

// The renderer makes a block's camera rays eight at a time (AVX2 for a
// pinhole): each must be the ray generateRay gives, bit for bit, whichever
// lanes are active; inactive lanes are left as they were.
TEST(Camera, BatchedRaysAreTheSingleRays) {
    rt::CameraDescription oblique = axisCamera(640, 360, 50);
    oblique.position = Vec3(1.5f, -2, 0.25f);
    oblique.lookAt = Vec3(-0.3f, 0.7f, 4);
    oblique.up = Vec3(0.1f, 1, 0.2f);
    rt::CameraDescription lens = oblique;
    lens.aperture = 0.3f;
    std::mt19937 random(7);
    std::uniform_real_distribution<float> unit(0, 1);
    for (const rt::CameraDescription &d : {axisCamera(), oblique, lens}) {
        rt::Camera cam(d);
        for (int trial = 0; trial < 200; ++trial) {
            uint32_t active = trial == 0 ? 0xFFu : uint32_t(random()) & 0xFFu;
            Float px[8], py[8];
            Vec2 lensPoints[8];
            Ray rays[8];
            for (int i = 0; i < 8; ++i) {
                px[i] = unit(random) * Float(d.width);
                py[i] = unit(random) * Float(d.height);
                lensPoints[i] = Vec2(unit(random), unit(random));
                rays[i] = Ray{Vec3(-7), Vec3(-7)};
            }
            cam.generateRays(px, py, lensPoints, active, rays);
            for (int i = 0; i < 8; ++i) {
                Ray expected = (active >> i) & 1 ? cam.generateRay(px[i], py[i], lensPoints[i])
                                                 : Ray{Vec3(-7), Vec3(-7)};
                for (int a = 0; a < 3; ++a) {
                    ASSERT_EQ(rays[i].o[a], expected.o[a]) << "lane " << i << " axis " << a;
                    ASSERT_EQ(rays[i].d[a], expected.d[a]) << "lane " << i << " axis " << a;
                }
            }
        }
    }
}

// Every 1 / sqrt the renderer takes (normalize(), the camera's ray
// directions) is the correctly rounded square root then division, never the
// hardware estimate: rsqrtss and rsqrtps give different bits on Intel and
// AMD (rsqrt(256) is 0x3d7ff000 on Skylake, 0x3d7ff800 on Zen 2), and one
// Newton step keeps part of that, so farm parts from the two would differ.
TEST(Determinism, InverseSquareRootIsCorrectlyRounded) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> mantissa(1, 2);
    std::uniform_int_distribution<int> exponent(-60, 60);
    int differing = 0;
    for (int i = 0; i < 200000; ++i) {
        float x = std::ldexp(mantissa(rng), exponent(rng));
        float expected = 1.0f / std::sqrt(x);
        differing += rt::inverseSqrt(x) != expected;
        float square = x * x;
        differing += rt::normalize(Vec3(x, 0, 0)).x != x * (1.0f / std::sqrt(square));
    }
    EXPECT_EQ(differing, 0);
}
