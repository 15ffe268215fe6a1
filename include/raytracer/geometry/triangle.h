#pragma once

#include "raytracer/core/ray.h"
#include "raytracer/geometry/aabb.h"

namespace rt {

// The part of a triangle the intersector reads: one vertex and two edges.
struct TriangleGeometry {
    Vec3 v0;
    Vec3 e1;  // v1 - v0
    Vec3 e2;  // v2 - v0

    static TriangleGeometry fromVertices(const Vec3 &v0, const Vec3 &v1, const Vec3 &v2) {
        return {v0, v1 - v0, v2 - v0};
    }
    Aabb bounds() const {
        Aabb b;
        b.extend(v0);
        b.extend(v0 + e1);
        b.extend(v0 + e2);
        return b;
    }
    // Outward geometric normal: normalize((v1 - v0) x (v2 - v0)).
    Vec3 geometricNormal() const { return normalize(cross(e1, e2)); }
    // Two-sided Moller-Trumbore (1997). Hits on an edge count. Writes t and
    // the barycentrics of v1 (b1) and v2 (b2). A hit whose t |det| is within
    // its own rounding error (kScaledTError) is no hit.
    bool intersect(const Ray &ray, Float tMax, Float *t, Float *b1, Float *b2) const;
};

// How far the scaled distance t |det| = (o - v0) . (e1 x e2) that
// Moller-Trumbore computes as e2 . ((o - v0) x e1) can be off by rounding,
// per unit of |o - v0|_1 |e1|_1 |e2|_1 (L1 norms; their product bounds
// every term of the two products). Some 8 roundings, with or without FMA,
// give at most 8 * 2^-24 = 4.8e-7 of it; this is twice that. A ray leaving
// a triangle's plane can then never meet that triangle, nor a neighbour in
// the same plane, however thin: a sliver's error, far larger than the
// distance a ray is moved off its surface, is refused rather than taken
// for a hit (pbrt-v4 6.8.4 does the same with its own bound). What it costs:
// a hit nearer than about 1e-5 of the triangle's size to the origin, or at
// less than 1e-5 radians to its plane, is missed.
constexpr Float kScaledTError = Float(1e-6);
inline Float scaledTErrorBound(const Vec3 &s, const Vec3 &e1, const Vec3 &e2) {
    auto l1 = [](const Vec3 &v) { return (std::abs(v.x) + std::abs(v.y)) + std::abs(v.z); };
    return ((kScaledTError * l1(s)) * l1(e1)) * l1(e2);
}

// A degenerate triangle has (almost) no area relative to its edge lengths;
// the loader rejects those with a warning.
bool isDegenerateTriangle(const Vec3 &v0, const Vec3 &v1, const Vec3 &v2);

// Everything the shading step needs and the hot loop does not.
struct TriangleShading {
    Vec3 normal[3];  // vertex normals, used only if hasVertexNormals
    Vec2 uv[3]{Vec2(0, 0), Vec2(1, 0), Vec2(0, 1)};
    int material = 0;
    bool hasVertexNormals = false;
};

}  // namespace rt
