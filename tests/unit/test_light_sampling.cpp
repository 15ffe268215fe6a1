// Light sampling: each shape's sampler against its own pdf by chi-square
// (chi2_test.h) over the directions it produces from a reference point, the
// light BVH's choice probabilities (they sum to 1, sample() picks lights at
// those rates, and a light that can reach a point is never given 0), and
// the whole LightSampler (choice times point density) as an unbiased
// estimator of each emitter's solid angle, with the pdf MIS uses.
#include <gtest/gtest.h>

#include <map>
#include <random>

#include "chi2_test.h"
#include "raytracer/geometry/shape_sampling.h"
#include "raytracer/io/scene_loader.h"
#include "raytracer/render/light_bvh.h"
#include "raytracer/render/light_sampler.h"

namespace rt {
namespace {

constexpr int kChi2Tests = 12;  // the family for the Sidak correction

chi2::Options chi2Options(int64_t samples = 400000) {
    chi2::Options o;
    o.samples = samples;
    o.testCount = kChi2Tests;
    o.pdfTolerance = o.weightTolerance = 2e-3;
    return o;
}

// The direction density of a shape sampler that only ever returns the
// point of the shape nearest the reference along each direction.
chi2::Density nearestPointDensity(const std::function<bool(const Ray &, Vec3 *)> &hitShape,
                                  const std::function<Float(const Vec3 &)> &pdfAt, const Vec3 &ref) {
    return [=](const Vec3 &w) -> double {
        Vec3 p;
        if (!hitShape(Ray{ref, w}, &p)) return 0;
        return pdfAt(p);
    };
}

// The direction a sample gives (what next-event estimation shoots along),
// after checking that it and the distance lead from ref to the point.
chi2::Sampler shapeSampler(const std::function<bool(Vec2, ShapeSample *)> &sample, const Vec3 &ref) {
    return [=](Float u0, Float u1, Float) -> std::optional<chi2::DirectionSample> {
        ShapeSample s;
        if (!sample(Vec2(u0, u1), &s)) return std::nullopt;
        EXPECT_NEAR(length(s.wi), 1, 1e-5);
        Float gap = length(ref + s.wi * s.distance - s.p);
        EXPECT_LE(gap, 1e-5 * (length(s.p - ref) + length(s.p))) << "wi and distance miss the point";
        return chi2::DirectionSample{s.wi, s.pdf, std::nullopt};
    };
}

void expectPasses(const chi2::Result &r) { EXPECT_TRUE(r.passed) << r.message; }

TEST(SphereSampling, ConeMatchesItsPdf) {
    Sphere s{Vec3(0.3f, 2, -0.4f), 1, 0};
    // The density side meets a sphere grown by 1e-5 (as hitTriangle below
    // grows triangles): a direction drawn at the cone's very edge, rounded
    // a little outside, must still find it. Without FMA one of the 400,000
    // did not.
    Sphere grown{s.center, s.radius * Float(1.00001), 0};
    for (Vec3 ref : {Vec3(0, 0, 0), Vec3(0.3f, 2, 1.05f)}) {  // far, and just outside
        auto hit = [&](const Ray &r, Vec3 *p) {
            Float t;
            if (!grown.intersect(r, kInfinity, &t)) return false;
            *p = r.at(t);
            return true;
        };
        chi2::Result r = chi2::test(
            chi2::Frame::around(normalize(s.center - ref)),
            shapeSampler([&](Vec2 u, ShapeSample *out) { return sampleSphere(s, ref, u, out); }, ref),
            nearestPointDensity(hit, [&](const Vec3 &p) { return sphereSamplePdf(s, ref, p); }, ref), {},
            chi2Options());
        expectPasses(r);
        EXPECT_NEAR(r.pdfIntegral, 1, 2e-3);
    }
}

TEST(SphereSampling, PointsLieOnTheVisibleCap) {
    // A small, distant sphere takes the small-angle series: its samples
    // must still be on the sphere, facing the reference point, with the
    // cone's density (1 / solid angle).
    Sphere s{Vec3(0, 0, 60), 1, 0};
    Vec3 ref(0, 0, 0);
    double solidAngle = 2 * 3.14159265358979 * (1 - std::sqrt(1 - 1.0 / 3600));
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(0, 1);
    for (int i = 0; i < 2000; ++i) {
        ShapeSample out;
        ASSERT_TRUE(sampleSphere(s, ref, Vec2(u(rng), u(rng)), &out));
        EXPECT_NEAR(length(out.p - s.center), 1, 1e-4);
        EXPECT_LT(dot(out.n, out.p - ref), 0) << "a sample on the far side";
        EXPECT_NEAR(1 / out.pdf, solidAngle, solidAngle * 1e-3);
    }
}

TEST(SphereSampling, InsideSamplesTheWholeSphere) {
    Sphere s{Vec3(0, 0, 0), 2, 0};
    Vec3 ref(0.5f, -0.3f, 0.2f);
    auto hit = [&](const Ray &r, Vec3 *p) {
        Float t;
        if (!s.intersect(r, kInfinity, &t)) return false;
        *p = r.at(t);
        return true;
    };
    expectPasses(chi2::test(
        chi2::Frame(), shapeSampler([&](Vec2 u, ShapeSample *out) { return sampleSphere(s, ref, u, out); }, ref),
        nearestPointDensity(hit, [&](const Vec3 &p) { return sphereSamplePdf(s, ref, p); }, ref), {},
        chi2Options()));
}

// The density side meets a copy grown by 1e-4 about its centroid, so that
// samples rounded onto an edge still find the shape.
bool hitTriangle(const TriangleGeometry &t, const Ray &r, Vec3 *p) {
    Vec3 centre = t.v0 + (t.e1 + t.e2) / 3;
    const Float grow = Float(1.0001);
    TriangleGeometry grown{centre + (t.v0 - centre) * grow, t.e1 * grow, t.e2 * grow};
    Float tHit, b1, b2;
    if (!grown.intersect(r, kInfinity, &tHit, &b1, &b2)) return false;
    *p = r.at(tHit);
    return true;
}

// Samples of the area fallback (shapes too small for the chi-square bins)
// lie on the shape and carry the pdf that the pdf function gives there.
template <class SampleFn, class PdfFn>
void expectAreaSamplesConsistent(SampleFn sample, PdfFn pdfAt, const TriangleGeometry &plane) {
    std::mt19937 rng(4);
    std::uniform_real_distribution<float> u(0, 1);
    for (int i = 0; i < 2000; ++i) {
        ShapeSample s;
        ASSERT_TRUE(sample(Vec2(u(rng), u(rng)), &s));
        EXPECT_NEAR(dot(s.p - plane.v0, plane.geometricNormal()), 0, 1e-5) << "off the shape's plane";
        EXPECT_NEAR(s.pdf, pdfAt(s.p), 1e-4 * s.pdf);
    }
}

TEST(TriangleSampling, SphericalAndAreaMatchTheirPdf) {
    TriangleGeometry big = TriangleGeometry::fromVertices(Vec3(-1, 1, -1), Vec3(2, 1, 0), Vec3(0, 1, 2));
    TriangleGeometry medium = TriangleGeometry::fromVertices(Vec3(-0.2f, 1, 0), Vec3(0.3f, 1, 0), Vec3(0, 1, 0.4f));
    TriangleGeometry small = TriangleGeometry::fromVertices(Vec3(-0.002f, 1, 0), Vec3(0.003f, 1, 0), Vec3(0, 1, 0.004f));
    Vec3 ref(0.1f, 0.2f, 0.3f);
    EXPECT_GT(sphericalTriangleArea(big, ref), 0.5) << "the big triangle must take the spherical path";
    EXPECT_LT(sphericalTriangleArea(small, ref), 1e-4) << "the small one the area path";
    SampledTriangle smallLight(small);
    EXPECT_NEAR(smallLight.area, 0.5f * 0.005f * 0.004f, 1e-9);
    EXPECT_NEAR(smallLight.normal.y, -1, 1e-6) << "winding v0 -> v1 -> v2 seen from below";
    expectAreaSamplesConsistent([&](Vec2 u, ShapeSample *out) { return sampleTriangle(smallLight, ref, u, out); },
                                [&](const Vec3 &p) { return triangleSamplePdf(smallLight, ref, p); }, small);
    for (const TriangleGeometry &geometry : {big, medium}) {
        SampledTriangle tri(geometry);
        Vec3 centre = geometry.v0 + (geometry.e1 + geometry.e2) / 3;
        chi2::Result r = chi2::test(
            chi2::Frame::around(normalize(centre - ref)),
            shapeSampler([&](Vec2 u, ShapeSample *out) { return sampleTriangle(tri, ref, u, out); }, ref),
            nearestPointDensity([&](const Ray &ray, Vec3 *p) { return hitTriangle(geometry, ray, p); },
                                [&](const Vec3 &p) { return triangleSamplePdf(tri, ref, p); }, ref),
            {}, chi2Options());
        expectPasses(r);
    }
}

TEST(TriangleSampling, SolidAngleOfAnOctant) {
    // The triangle (1,0,0), (0,1,0), (0,0,1) seen from the origin covers an
    // eighth of the sphere.
    TriangleGeometry t = TriangleGeometry::fromVertices(Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1));
    EXPECT_NEAR(sphericalTriangleArea(t, Vec3(0, 0, 0)), 4 * 3.14159265358979 / 8, 1e-6);
}

TEST(RectangleSampling, SphericalAndAreaMatchTheirPdf) {
    Rectangle big{Vec3(-1, 1, -0.5f), Vec3(2.5f, 0, 0), Vec3(0, 0, 1.5f)};
    Rectangle medium{Vec3(0.2f, 3, 0.1f), Vec3(0.4f, 0, 0), Vec3(0, 0.1f, 0.3f)};
    Rectangle small{Vec3(0.2f, 3, 0.1f), Vec3(0.004f, 0, 0), Vec3(0, 0, 0.003f)};
    Vec3 ref(0.1f, 0.2f, 0.3f);
    expectAreaSamplesConsistent([&](Vec2 u, ShapeSample *out) { return sampleRectangle(small, ref, u, out); },
                                [&](const Vec3 &p) { return rectangleSamplePdf(small, ref, p); },
                                TriangleGeometry::fromVertices(small.corner, small.corner + small.ex,
                                                               small.corner + small.ey));
    for (int which = 0; which < 2; ++which) {
        const Rectangle &rect = which == 0 ? big : medium;
        TriangleGeometry halves[2] = {
            TriangleGeometry::fromVertices(rect.corner, rect.corner + rect.ex, rect.corner + rect.ex + rect.ey),
            TriangleGeometry::fromVertices(rect.corner, rect.corner + rect.ex + rect.ey, rect.corner + rect.ey)};
        auto hit = [&](const Ray &ray, Vec3 *p) { return hitTriangle(halves[0], ray, p) || hitTriangle(halves[1], ray, p); };
        Vec3 centre = rect.corner + (rect.ex + rect.ey) / 2;
        chi2::Result r = chi2::test(
            chi2::Frame::around(normalize(centre - ref)),
            shapeSampler([&](Vec2 u, ShapeSample *out) { return sampleRectangle(rect, ref, u, out); }, ref),
            nearestPointDensity(hit, [&](const Vec3 &p) { return rectangleSamplePdf(rect, ref, p); }, ref), {},
            chi2Options());
        expectPasses(r);
        // Uniform in solid angle: 1 / pdf is the solid angle of both halves.
        double solidAngle = sphericalTriangleArea(halves[0], ref) + sphericalTriangleArea(halves[1], ref);
        ShapeSample s;
        ASSERT_TRUE(sampleRectangle(rect, ref, Vec2(0.3f, 0.6f), &s));
        // (The medium one is far enough to be sampled by area.)
        if (which == 0) {
            EXPECT_NEAR(1 / s.pdf, solidAngle, solidAngle * 1e-4);
        }
    }
}

TEST(CylinderSampling, UniformOverItsArea) {
    // Samples binned by part (body, top, bottom cap), height or radius, and
    // angle, in cells of known area, against the uniform distribution.
    Cylinder c;
    c.center = Vec3(-2, 0.2f, 0);
    c.axis = normalize(Vec3(0, 1, 0.3f));
    c.radius = 0.5f;
    c.halfHeight = 0.6f;
    Vec3 t, b;
    coordinateSystem(c.axis, &t, &b);
    const int rings = 8, sectors = 12;
    const double body = 2 * kPi * c.radius * 2 * c.halfHeight, cap = kPi * c.radius * c.radius;
    const double total = body + 2 * cap;
    std::vector<double> expected, observed(size_t(3 * rings * sectors), 0);
    for (int part = 0; part < 3; ++part)
        for (int k = 0; k < rings * sectors; ++k) expected.push_back((part == 0 ? body : cap) / (rings * sectors) / total);
    std::mt19937 rng(8);
    std::uniform_real_distribution<float> u(0, 1);
    const int n = 200000;
    Vec3 ref(1, 2, 3);
    for (int i = 0; i < n; ++i) {
        ShapeSample s;
        ASSERT_TRUE(sampleCylinder(c, ref, Vec2(u(rng), u(rng)), &s));
        ASSERT_NEAR(s.pdf, cylinderSamplePdf(c, ref, s.p, s.n), 1e-4 * s.pdf);
        Vec3 d = s.p - c.center;
        Float along = dot(d, c.axis);
        Vec3 radial = d - c.axis * along;
        double angle = std::atan2(double(dot(radial, b)), double(dot(radial, t))) + kPi;
        int sector = std::min(int(angle / (2 * kPi) * sectors), sectors - 1);
        int part, ring;
        if (std::abs(dot(s.n, c.axis)) < 0.5f) {
            part = 0;
            ASSERT_NEAR(length(radial), c.radius, 1e-4);
            ring = std::min(int((along + c.halfHeight) / (2 * c.halfHeight) * rings), rings - 1);
        } else {
            part = dot(s.n, c.axis) > 0 ? 1 : 2;
            ASSERT_NEAR(std::abs(along), c.halfHeight, 1e-4);
            // Rings of equal area: by radius squared.
            ring = std::min(int(lengthSquared(radial) / (c.radius * c.radius) * rings), rings - 1);
        }
        observed[size_t((part * rings + ring) * sectors + sector)] += 1;
    }
    double statistic = 0;
    for (size_t k = 0; k < expected.size(); ++k) {
        double e = expected[k] * n, d = observed[k] - e;
        statistic += d * d / e;
    }
    double p = chi2::chiSquarePValue(statistic, int(expected.size()) - 1);
    EXPECT_GT(p, chi2::sidakLevel(0.01, kChi2Tests)) << "chi2 " << statistic;
}

// --- the light BVH -----------------------------------------------------------

std::vector<LightBounds> randomLights(int count, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-1, 1);
    std::vector<LightBounds> lights;
    for (int i = 0; i < count; ++i) {
        LightBounds b;
        Vec3 c(4 * u(rng), 4 * u(rng), 4 * u(rng));
        Float size = Float(0.05) + Float(0.2) * (u(rng) + 1);
        b.bounds.extend(c - Vec3(size));
        b.bounds.extend(c + Vec3(size));
        b.phi = Float(0.1) + (u(rng) + 1) * 3;
        if (i % 3 == 0) {  // a point light or a sphere: every direction
            b.cosThetaO = -1;
        } else {  // a one-sided surface
            b.w = normalize(Vec3(u(rng), u(rng), u(rng)) + Vec3(0, 0, Float(0.01)));
            b.cosThetaO = 1;
        }
        b.cosThetaE = 0;
        lights.push_back(b);
    }
    return lights;
}

// 300 lights make a tree of several levels; 20 are few enough to be
// weighed one by one (LightBvh::kFlatLights), where no walk can end early.
class LightBvhChoice : public ::testing::TestWithParam<int> {};

TEST_P(LightBvhChoice, ProbabilitiesSumToOneAndMatchSampling) {
    std::vector<LightBounds> lights = randomLights(GetParam(), 5);
    LightBvh bvh(lights);
    EXPECT_EQ(bvh.depth() == 1, GetParam() <= 32);
    std::mt19937 rng(9);
    std::uniform_real_distribution<float> u(-1, 1);
    for (int trial = 0; trial < 6; ++trial) {
        Vec3 p(5 * u(rng), 5 * u(rng), 5 * u(rng));
        Vec3 n = trial % 2 ? Vec3(0) : normalize(Vec3(u(rng), u(rng), u(rng)));
        // The sum falls short of 1 only by the share of u for which a
        // walk ends in a node whose children both have importance 0 (no
        // light there can reach p): sample() then returns false.
        double sum = 0;
        std::vector<double> pmf(lights.size());
        for (uint32_t i = 0; i < lights.size(); ++i) sum += pmf[i] = bvh.pmf(p, n, i);
        EXPECT_LE(sum, 1 + 1e-5) << "trial " << trial;
        EXPECT_GT(sum, 0.9) << "trial " << trial;
        // Sampling frequencies against the pmf, and the pmf sample() reports.
        const int draws = 200000;
        std::vector<int> counts(lights.size(), 0);
        int failures = 0;
        for (int k = 0; k < draws; ++k) {
            uint32_t light;
            Float probability;
            Float uu = Float((k + Float(0.5)) / draws);
            if (!bvh.sample(p, n, uu, &light, &probability)) {
                ++failures;
                continue;
            }
            ++counts[light];
            ASSERT_NEAR(probability, pmf[light], 1e-5 * pmf[light] + 1e-9);
        }
        for (uint32_t i = 0; i < lights.size(); ++i)
            EXPECT_NEAR(counts[i], pmf[i] * draws, 2 + 1e-3 * draws * pmf[i]) << "light " << i;
        EXPECT_NEAR(failures, (1 - sum) * draws, 2 + 1e-3 * draws);
        if (bvh.depth() == 1) {
            EXPECT_NEAR(sum, 1, 1e-5) << "trial " << trial;
        }
    }
}

INSTANTIATE_TEST_SUITE_P(LightBvh, LightBvhChoice, ::testing::Values(20, 300));

TEST(LightBvh, NeverZeroForALightThatCanReachThePoint) {
    // One-sided lights facing every way; from points in front of each,
    // the light must keep a non-zero probability (else its light could
    // only come through BSDF sampling, or never for a point light).
    std::vector<LightBounds> lights = randomLights(200, 11);
    LightBvh bvh(lights);
    std::mt19937 rng(12);
    std::uniform_real_distribution<float> u(-1, 1);
    for (uint32_t i = 0; i < lights.size(); ++i) {
        const LightBounds &l = lights[i];
        Vec3 dir = l.cosThetaO < 0 ? normalize(Vec3(u(rng), u(rng), u(rng))) : l.w;
        Vec3 p = l.bounds.centroid() + dir * Float(2);
        Vec3 n = -dir;  // a surface facing the light
        EXPECT_GT(bvh.pmf(p, n, i), 0) << "light " << i;
    }
    // And a one-sided light seen from behind is never chosen.
    LightBounds back;
    back.bounds.extend(Vec3(0, 0, 0));
    back.bounds.extend(Vec3(1, 0, 1));
    back.w = Vec3(0, -1, 0);
    back.phi = 1;
    back.cosThetaE = 0;
    LightBounds front = back;
    front.w = Vec3(0, 1, 0);
    LightBvh two({back, front});
    EXPECT_EQ(two.pmf(Vec3(0.5f, 1, 0.5f), Vec3(0), 0), 0);
    EXPECT_EQ(two.pmf(Vec3(0.5f, 1, 0.5f), Vec3(0), 1), 1);
}

// Lights with one normal each (triangles) are weighed by planes instead of
// angles: the weight must still be non-zero wherever some point of the
// light's box has p in front of it, from near and far, with and without a
// normal at p, alone (20: weighed one by one) and in a tree (300).
TEST(LightBvh, OneSidedLightsAreNeverZeroWhereTheyFaceThePoint) {
    for (int count : {20, 300}) {
        std::vector<LightBounds> lights;
        std::mt19937 rng(31);
        std::uniform_real_distribution<float> u(-1, 1);
        for (int i = 0; i < count; ++i) {
            LightBounds b;
            Vec3 c(2 * u(rng), 2 * u(rng), 2 * u(rng));
            b.bounds.extend(c - Vec3(Float(0.1), Float(0.2), Float(0.05)) * (u(rng) + Float(1.1)));
            b.bounds.extend(c + Vec3(Float(0.1), Float(0.05), Float(0.2)) * (u(rng) + Float(1.1)));
            b.w = normalize(Vec3(u(rng), u(rng), u(rng)) + Vec3(0, 0, Float(0.01)));
            b.cosThetaO = 1;
            b.cosThetaE = 0;
            b.phi = Float(0.1) + (u(rng) + 1);
            lights.push_back(b);
        }
        LightBvh bvh(lights);
        int facing = 0;
        for (int trial = 0; trial < 400; ++trial) {
            Float scale = trial % 4 == 0 ? Float(0.3) : Float(3);
            Vec3 p(scale * u(rng), scale * u(rng), scale * u(rng));
            Vec3 n = trial % 2 ? Vec3(0) : normalize(Vec3(u(rng), u(rng), u(rng)));
            for (uint32_t i = 0; i < lights.size(); ++i) {
                const Aabb &box = lights[i].bounds;
                // The box corner farthest behind p along w faces p most.
                Vec3 q(lights[i].w.x < 0 ? box.hi.x : box.lo.x, lights[i].w.y < 0 ? box.hi.y : box.lo.y,
                       lights[i].w.z < 0 ? box.hi.z : box.lo.z);
                if (!(dot(lights[i].w, p - q) > Float(1e-4))) continue;
                ++facing;
                ASSERT_GT(bvh.pmf(p, n, i), 0) << count << " lights, light " << i << ", trial " << trial;
            }
        }
        EXPECT_GT(facing, 1000);
    }
}

TEST(LightBvh, HundredThousandLightsStayShallow) {
    std::vector<LightBounds> lights = randomLights(100000, 21);
    LightBvh bvh(lights);
    // Nodes of 8: 8^5 < 100000 <= 8^6, so at least 6 levels; a balanced
    // build keeps it close to that.
    EXPECT_LE(bvh.depth(), 12);
    EXPECT_GE(bvh.depth(), 6);
    Vec3 p(0.1f, 0.2f, 0.3f), n(0, 1, 0);
    for (int k = 0; k < 1000; ++k) {
        uint32_t light;
        Float probability;
        if (!bvh.sample(p, n, Float(k) / 1000, &light, &probability)) continue;
        EXPECT_NEAR(bvh.pmf(p, n, light), probability, 1e-4 * probability);
    }
}

TEST(LightBvh, CoincidentLightsShareTheChoiceEqually) {
    // 3000 identical point lights leave the cost-based split nothing to
    // split on: the build halves them by count (the median split) and the
    // wide tree must still choose each with probability 1/3000, from any
    // point, sample() and pmf() agreeing.
    LightBounds b;
    b.bounds.extend(Vec3(1, 2, 3));
    b.phi = 2;
    b.cosThetaO = -1;
    b.cosThetaE = 0;
    std::vector<LightBounds> lights(3000, b);
    LightBvh bvh(lights);
    EXPECT_LE(bvh.depth(), 8);
    for (Vec3 p : {Vec3(0, 0, 0), Vec3(1, 2, 3), Vec3(-5, 4, 9)}) {
        double sum = 0;
        for (uint32_t i = 0; i < lights.size(); ++i) {
            double pmf = bvh.pmf(p, Vec3(0), i);
            ASSERT_NEAR(pmf, 1.0 / 3000, 1e-9) << "light " << i;
            sum += pmf;
        }
        EXPECT_NEAR(sum, 1, 1e-5);
        for (int k = 0; k < 200; ++k) {
            uint32_t light;
            Float probability;
            ASSERT_TRUE(bvh.sample(p, Vec3(0), Float(k + 0.5f) / 200, &light, &probability));
            EXPECT_EQ(probability, bvh.pmf(p, Vec3(0), light));
        }
    }
}

// --- the whole light sampler -------------------------------------------------

// Four kinds of emitter around one reference point, none hiding another.
// (A cylinder is sampled by area, whose density in directions is infinite
// at its silhouette: the chi-square bins cannot integrate that, so the
// cylinder has a test of its own in the area domain.)
const char *kLightsScene = R"({"rendermode": "pathtracing",
  "camera": {"width": 8, "height": 8, "position": [0, 0, -5], "lookAt": [0, 0, 0], "upVector": [0, 1, 0], "fov": 40},
  "scene": {"lightsources": [
      {"type": "pointlight", "position": [0, -2, 0], "intensity": [1, 1, 1]},
      {"type": "arealight", "position": [0, 2, 0], "u": [0.8, 0, 0], "v": [0, 0, 0.6], "intensity": [2, 2, 2]},
      {"type": "arealight", "position": [0, 0, 2.5], "u": [0.5, 0.3, 0], "v": [0.4, 0, 0], "intensity": [1, 3, 1]}],
    "shapes": [
      {"type": "sphere", "center": [2, 0, 0], "radius": 0.7, "material": {"emission": [3, 3, 3]}},
      {"type": "triangle", "v0": [-1, -1, -2], "v1": [1, -1, -2], "v2": [0, 1, -2], "material": {"emission": [4, 1, 1]}}]}})";

TEST(LightSampler, EstimatesEachEmittersSolidAngle) {
    // Light sampling is unbiased exactly when, for every emitter, the mean
    // over samples of 1{the sample lands on it} / pdf is its solid angle:
    // a wrong choice probability or point density shows as a wrong
    // estimate. Each sample's pdf must also be what pdf() gives a BSDF ray
    // hitting the same point (the MIS weights rely on it).
    Scene scene = loadSceneFromString(kLightsScene, "lights.json", ".");
    LightSampler lights(scene);
    ASSERT_EQ(lights.lightCount(), 6u);  // point, rectangle, the sheared light's 2 triangles, sphere, triangle
    const Vec3 ref(0.1f, 0.05f, 0.02f);
    // The solid angle of each primitive, by its id.
    std::map<uint32_t, double> solidAngle;
    for (uint32_t i = 0; i < scene.triangles.size(); ++i)
        solidAngle[makePrimitiveId(PrimitiveKind::Triangle, i)] = sphericalTriangleArea(scene.triangles[i], ref);
    const Sphere &sphere = scene.spheres[0];
    solidAngle[makePrimitiveId(PrimitiveKind::Sphere, 0)] =
        2 * 3.14159265358979 * (1 - std::sqrt(1 - double(sphere.radius * sphere.radius) /
                                                      double(lengthSquared(sphere.center - ref))));
    for (Vec3 n : {Vec3(0), normalize(Vec3(0.2f, 1, 0.1f))}) {
        std::mt19937 rng(17);
        std::uniform_real_distribution<float> u(0, 1);
        const int count = 400000;
        std::map<uint32_t, double> sum, sumSquares;
        int mismatches = 0, pointLightSamples = 0;
        for (int k = 0; k < count; ++k) {
            LightSample ls;
            if (!lights.sample(ref, n, u(rng), Vec2(u(rng), u(rng)), &ls)) continue;
            if (ls.delta) {
                ++pointLightSamples;
                continue;
            }
            Ray ray{ref, ls.wi};
            Hit hit;
            ASSERT_TRUE(scene.intersect(ray, kInfinity, &hit)) << "a light sample that misses every emitter";
            SurfaceInteraction si = scene.interaction(ray, hit);
            Float pdf = lights.pdf(ref, n, hit.primitive, si.p, si.geometricNormal);
            if (!(std::abs(pdf - ls.pdf) <= 1e-3f * ls.pdf)) ++mismatches;
            double x = 1 / double(ls.pdf);
            sum[hit.primitive] += x;
            sumSquares[hit.primitive] += x * x;
        }
        EXPECT_LT(mismatches, count / 1000) << "sample pdf and MIS pdf disagree";
        double pointShare = double(pointLightSamples) / count;
        EXPECT_NEAR(pointShare, lights.selectionProbability(ref, n, 0), 0.005);
        for (const auto &[id, omega] : solidAngle) {
            double mean = sum[id] / count;
            double variance = std::max(sumSquares[id] / count - mean * mean, 0.0);
            double sigma = std::sqrt(variance / count);
            EXPECT_NEAR(mean, omega, 5 * sigma + 1e-3 * omega) << "primitive " << id << (n.x == 0 ? " (no normal)" : "");
        }
    }
}

TEST(LightSampler, KnowsWhichRaysCanMeetNoEmitter) {
    // Every ray whose first hit emits must be let through; with point
    // lights only none can meet an emitter. Rays from all around, among
    // them rays skimming the flat area lights within their planes.
    Scene scene = loadSceneFromString(kLightsScene, "lights.json", ".");
    LightSampler lights(scene);
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(-1, 1);
    int meetings = 0, refused = 0;
    for (int k = 0; k < 200000; ++k) {
        Vec3 o(4 * u(rng), 4 * u(rng), 4 * u(rng)), d(u(rng), u(rng), u(rng));
        if (k % 4 == 0) {
            o.y = 2;  // in the plane of the rectangle at y = 2
            d.y = 0;
        }
        if (!(lengthSquared(d) > 1e-6f)) continue;
        Ray ray{o, normalize(d)};
        bool may = lights.mayMeetEmitter(ray);
        refused += !may;
        Hit hit;
        if (!scene.intersect(ray, kInfinity, &hit)) continue;
        SurfaceInteraction si = scene.interaction(ray, hit);
        if (!scene.materials[size_t(si.material)].isEmissive()) continue;
        ++meetings;
        ASSERT_TRUE(may) << "ray " << k << " meets an emitter first, and was refused";
    }
    EXPECT_GT(meetings, 1000);
    EXPECT_GT(refused, 20000);  // rays the other way are refused

    Scene points = loadSceneFromString(R"({"rendermode": "pathtracing",
      "camera": {"width": 8, "height": 8, "position": [0, 0, -5], "lookAt": [0, 0, 0], "upVector": [0, 1, 0], "fov": 40},
      "scene": {"lightsources": [{"type": "pointlight", "position": [0, 1, 0], "intensity": [1, 1, 1]}],
        "shapes": [{"type": "sphere", "center": [0, 0, 0], "radius": 0.5, "material": {"kd": 0.8}}]}})",
                                       "points.json", ".");
    LightSampler pointLights(points);
    EXPECT_FALSE(pointLights.mayMeetEmitter(Ray{Vec3(0, 2, 0), Vec3(0, -1, 0)}));
    EXPECT_FALSE(pointLights.mayMeetEmitter(Ray{Vec3(0, 0, -3), Vec3(0, 0, 1)}));
}

}  // namespace
}  // namespace rt
