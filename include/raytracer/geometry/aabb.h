// Axis-aligned bounding box, the currency of the BVH.
#pragma once

#include "raytracer/core/math.h"

namespace rt {

struct Aabb {
    Vec3 lo{kInfinity};
    Vec3 hi{-kInfinity};

    void extend(const Vec3 &p) { lo = min(lo, p); hi = max(hi, p); }
    void extend(const Aabb &b) { lo = min(lo, b.lo); hi = max(hi, b.hi); }
    bool empty() const { return lo.x > hi.x; }
    Vec3 centroid() const { return (lo + hi) * Float(0.5); }
    Vec3 diagonal() const { return hi - lo; }
    Float surfaceArea() const {
        if (empty()) return 0;
        Vec3 d = diagonal();
        return 2 * (d.x * d.y + d.y * d.z + d.z * d.x);
    }
    int longestAxis() const {
        Vec3 d = diagonal();
        return d.x > d.y && d.x > d.z ? 0 : (d.y > d.z ? 1 : 2);
    }
};

}  // namespace rt
