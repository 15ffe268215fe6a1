#pragma once

#include "raytracer/core/ray.h"
#include "raytracer/geometry/aabb.h"

namespace rt {

struct Sphere {
    Vec3 center;
    Float radius = 1;
    int material = 0;

    Aabb bounds() const { return {center - Vec3(radius), center + Vec3(radius)}; }
    // Nearest hit with 0 < t < tMax, from outside or inside. Writes *t.
    bool intersect(const Ray &ray, Float tMax, Float *t) const;
    Vec3 outwardNormal(const Vec3 &p) const { return normalize(p - center); }
    // The magnitude whose rounding every point computed on it carries (from
    // the centre, however near the origin the point lies): offsetRayOrigin's
    // and shadowReach()'s scale.
    Float roundingScale() const { return maxComponent(abs(center)) + radius; }
    // u = 0.5 + atan2(p.z, p.x) / 2pi, v = 0.5 + asin(p.y) / pi (SCENE_FORMAT.md).
    Vec2 uv(const Vec3 &p) const;
};

}  // namespace rt
