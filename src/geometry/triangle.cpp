#include "raytracer/geometry/triangle.h"

namespace rt {

bool TriangleGeometry::intersect(const Ray &ray, Float tMax, Float *t, Float *b1, Float *b2) const {
    Vec3 p = cross(ray.d, e2);
    Float det = dot(e1, p);
    // det == 0: the ray is parallel to the plane (or the triangle degenerate).
    if (det == 0) return false;
    // The barycentric tests run on values scaled by |det|, so the division
    // happens only for actual hits.
    Float sign = std::copysign(Float(1), det);
    Float absDet = std::abs(det);
    Vec3 s = ray.o - v0;
    Float u = dot(s, p) * sign;
    if (u < 0 || u > absDet) return false;
    Vec3 q = cross(s, e1);
    Float v = dot(ray.d, q) * sign;
    if (v < 0 || u + v > absDet) return false;
    Float scaledT = dot(e2, q) * sign;
    if (!(scaledT > scaledTErrorBound(s, e1, e2))) return false;
    Float invDet = Float(1) / absDet;
    Float hitT = scaledT * invDet;
    if (!(hitT < tMax)) return false;
    *t = hitT;
    *b1 = u * invDet;
    *b2 = v * invDet;
    return true;
}

bool isDegenerateTriangle(const Vec3 &v0, const Vec3 &v1, const Vec3 &v2) {
    Vec3 e1 = v1 - v0, e2 = v2 - v0, e3 = v2 - v1;
    Float area2 = length(cross(e1, e2));
    Float longest = std::max(lengthSquared(e1), std::max(lengthSquared(e2), lengthSquared(e3)));
    // Twice the area against the longest edge squared: ~0 for a sliver or a
    // repeated vertex, sqrt(3)/2 for an equilateral triangle.
    return !(area2 > Float(1e-7) * longest) || !std::isfinite(area2);
}

}  // namespace rt
