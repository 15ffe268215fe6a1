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
    // the barycentrics of v1 (b1) and v2 (b2).
    bool intersect(const Ray &ray, Float tMax, Float *t, Float *b1, Float *b2) const;
};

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
