#include "raytracer/geometry/sphere.h"

namespace rt {

namespace {
// Solves a t^2 + 2 b t + c = 0 given `disc` = b^2 - a c >= 0, returning the
// roots in ascending order without the cancellation of the textbook formula
// (Numerical Recipes 5.6; Haines et al., Ray Tracing Gems ch. 7).
inline void stableRoots(Float a, Float b, Float c, Float disc, Float *t0, Float *t1) {
    Float q = -(b + std::copysign(std::sqrt(disc), b));
    Float r0 = q / a;
    Float r1 = q != 0 ? c / q : r0;
    *t0 = std::min(r0, r1);
    *t1 = std::max(r0, r1);
}
}  // namespace

bool Sphere::intersect(const Ray &ray, Float tMax, Float *t) const {
    Vec3 f = ray.o - center;
    Float a = dot(ray.d, ray.d);
    Float b = dot(f, ray.d);
    Float c = dot(f, f) - radius * radius;
    // Origin outside (c > 0) and moving away (b > 0): no hit ahead.
    if (c > 0 && b > 0) return false;
    // b^2 - a c computed as a (r^2 - |f - (b/a) d|^2), which stays accurate
    // when the ray passes far from the centre (Ray Tracing Gems ch. 7).
    Vec3 l = f - ray.d * (b / a);
    Float disc = a * (radius * radius - dot(l, l));
    if (disc < 0) return false;
    Float t0, t1;
    stableRoots(a, b, c, disc, &t0, &t1);
    if (t0 > 0 && t0 < tMax) { *t = t0; return true; }
    if (t1 > 0 && t1 < tMax) { *t = t1; return true; }
    return false;
}

Vec2 Sphere::uv(const Vec3 &p) const {
    Vec3 q = (p - center) / radius;
    Float y = clamp(q.y, -1, 1);
    return {Float(0.5) + std::atan2(q.z, q.x) / (2 * kPi), Float(0.5) + std::asin(y) / kPi};
}

}  // namespace rt
