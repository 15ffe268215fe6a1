#pragma once

#include "raytracer/core/ray.h"
#include "raytracer/geometry/aabb.h"

namespace rt {

constexpr Float kCylinderBody = 0;
constexpr Float kCylinderTopCap = 1;     // the cap at center + halfHeight * axis
constexpr Float kCylinderBottomCap = -1; // the cap at center - halfHeight * axis

// A closed cylinder: body spanning center +- halfHeight * axis, two disc caps.
struct Cylinder {
    Vec3 center;
    Vec3 axis{0, 1, 0};  // unit length
    Float radius = 1;
    Float halfHeight = 1;
    int material = 0;

    Aabb bounds() const;
    // Nearest hit with 0 < t < tMax on the body or either cap. Writes *t and
    // the part hit (kCylinderBody / kCylinderTopCap / kCylinderBottomCap).
    bool intersect(const Ray &ray, Float tMax, Float *t, Float *part) const;
    Vec3 outwardNormal(const Vec3 &p, Float part) const;
    // p (a hit on `part`, off it by the rounding of o + t d) moved onto
    // that part: to the radius about the axis, or into the cap's plane.
    Vec3 onSurface(const Vec3 &p, Float part) const;
    // As Sphere::roundingScale().
    Float roundingScale() const { return maxComponent(abs(center)) + radius + halfHeight; }
    Vec2 uv(const Vec3 &p, Float part) const;
};

}  // namespace rt
