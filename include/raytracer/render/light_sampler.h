// The lights a path tracer samples directly: every emitter, whatever its
// shape (point lights, emissive triangles, spheres and cylinders, and
// arealights as rectangles), in one light BVH that picks a light for each
// shading point; then a point on it by the best density its shape allows
// (shape_sampling.h). pdf() gives, for a BSDF-sampled ray that hit an
// emitter, exactly the density light sampling would have used, for MIS.
#pragma once

#include <vector>

#include "raytracer/geometry/shape_sampling.h"
#include "raytracer/render/light_bvh.h"
#include "raytracer/scene/scene.h"

namespace rt {

struct LightSample {
    Vec3 position;      // the point on the light
    Vec3 wi;            // unit direction from the shading point to it
    Float distance = 0; // from the shading point
    // The magnitude whose rounding `position` carries (as
    // SurfaceInteraction::offsetScale): a shadow ray stops short of the
    // light by at least shadowReach()'s share of it, or, far from the
    // origin, it meets the emitter itself.
    Float positionScale = 0;
    Color radiance;     // emitted radiance toward the shading point; for a
                        // point light the irradiance I / d^2 at normal incidence
    Float pdf = 0;      // solid-angle density including the light's choice;
                        // for a point light the probability of choosing it
    bool delta = false; // a point light: no MIS
};

// How far a shadow ray toward `ls` may go: 0.01% short of the light, and
// at least 4e-6 of the magnitude its point carries (34-68 ulps). 1000 units
// from the origin the 0.01% alone fell inside the rounding of a small
// emissive sphere's points (6e-5), and shading points near one saw it
// shadow itself: emissive_spheres moved 1000 units out lost the glow where
// its lights touch surfaces (mean error 5.2% against 0.06%).
inline Float shadowReach(const LightSample &ls, Float spanLength) {
    return std::min(spanLength * (1 - Float(1e-4)), spanLength - Float(4e-6) * ls.positionScale);
}

class LightSampler {
public:
    explicit LightSampler(const Scene &scene);

    bool empty() const { return emitters_.empty(); }
    size_t lightCount() const { return emitters_.size(); }
    // A light for shading point p picked with uLight, and a point on it
    // with uPoint. n is the surface normal at p, or zero where the surface
    // transmits light (then every direction counts). False when no light
    // can contribute (nothing to add).
    bool sample(const Vec3 &p, const Vec3 &n, Float uLight, Vec2 uPoint, LightSample *out) const;
    // The density sample(p, n, ...) has at the point `lightPoint` (normal
    // `lightNormal`) of `primitive`; 0 when the primitive is no light.
    Float pdf(const Vec3 &p, const Vec3 &n, uint32_t primitive, const Vec3 &lightPoint,
              const Vec3 &lightNormal) const;
    // Whether the ray, from its origin on, passes through the box around
    // every emitting surface (every primitive of an emissive material,
    // whether or not it is sampled as a light). Where it does not, nothing
    // it meets emits: past the last bounce, with a black background, such
    // a ray adds nothing and need not be traced.
    bool mayMeetEmitter(const Ray &ray) const;
    // The probability that sample() picks light `light` (tests).
    Float selectionProbability(const Vec3 &p, const Vec3 &n, uint32_t light) const { return bvh_.pmf(p, n, light); }
    const LightBvh &bvh() const { return bvh_; }

private:
    enum class Kind : uint8_t { Point, Triangle, Rectangle, Sphere, Cylinder };
    struct Emitter {
        Kind kind;
        uint32_t index;  // into points_, rectangles_, triangles_ or the scene's spheres and cylinders
        Color radiance;  // emitted radiance (point lights: intensity)
    };
    void add(Kind kind, uint32_t index, const Color &radiance, const LightBounds &bounds);
    Float pointPdf(const Emitter &e, const Vec3 &p, const Vec3 &lightPoint, const Vec3 &lightNormal) const;

    const Scene *scene_;
    std::vector<Emitter> emitters_;
    std::vector<LightBounds> bounds_;
    std::vector<Vec3> points_;
    std::vector<Rectangle> rectangles_;
    std::vector<SampledTriangle> triangles_;
    LightBvh bvh_;
    // Around every emissive primitive, widened against rounding; empty
    // when none emits (point lights cannot be met).
    Aabb emitterBox_;
    // Primitive index -> light, -1 where none.
    std::vector<int32_t> triangleLight_, sphereLight_, cylinderLight_;
};

}  // namespace rt
