// The emitters a path tracer samples directly: every point light at every
// shading point (a few delta lights; choosing one by power is a poor bet
// when they stand at different distances), plus one emissive triangle (area
// lights become two such triangles in pathtracing mode) chosen in
// proportion to its power.
#pragma once

#include <vector>

#include "raytracer/scene/scene.h"

namespace rt {

struct LightSample {
    Vec3 position;
    Color radiance;     // emitted radiance toward the shading point
    Float pdf = 0;      // solid-angle pdf, including the choice of this triangle
};

class LightSampler {
public:
    explicit LightSampler(const Scene &scene);

    bool empty() const { return cdf_.empty() && pointLights_.empty(); }
    const std::vector<PointLight> &pointLights() const { return pointLights_; }
    // Samples an emissive triangle for shading point p: u0 picks it, (u1,
    // u2) the point on it.
    bool sampleArea(const Vec3 &p, Float u0, Float u1, Float u2, LightSample *out) const;
    // Solid-angle pdf with which sample() would have chosen the point `lightPoint`
    // on emissive triangle `triangle`, seen from p. 0 if it is not a light.
    Float pdf(uint32_t triangle, const Vec3 &p, const Vec3 &lightPoint) const;

private:
    struct Emitter {
        uint32_t triangle;
        Float area;
    };
    const Scene *scene_;
    std::vector<PointLight> pointLights_;
    std::vector<Emitter> emitters_;
    std::vector<Float> cdf_;     // cumulative, last = 1
    std::vector<Float> pmf_;
    std::vector<int> triangleEmitter_;  // triangle index -> emitter, -1 if none
};

}  // namespace rt
