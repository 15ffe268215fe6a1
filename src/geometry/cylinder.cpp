#include "raytracer/geometry/cylinder.h"

namespace rt {

Aabb Cylinder::bounds() const {
    // Each cap disc extends radius * sqrt(1 - axis_i^2) along axis i.
    Vec3 extent(radius * std::sqrt(std::max(Float(0), 1 - axis.x * axis.x)),
                radius * std::sqrt(std::max(Float(0), 1 - axis.y * axis.y)),
                radius * std::sqrt(std::max(Float(0), 1 - axis.z * axis.z)));
    Vec3 top = center + axis * halfHeight;
    Vec3 bottom = center - axis * halfHeight;
    Aabb b;
    b.extend(top - extent);
    b.extend(top + extent);
    b.extend(bottom - extent);
    b.extend(bottom + extent);
    return b;
}

bool Cylinder::intersect(const Ray &ray, Float tMax, Float *t, Float *part) const {
    Vec3 o = ray.o - center;
    Float oAxial = dot(o, axis);
    Float dAxial = dot(ray.d, axis);
    bool found = false;
    Float best = tMax;

    // Body: the infinite cylinder's quadratic in the plane normal to the axis,
    // accepted where the hit lies within the half-height.
    Vec3 dPerp = ray.d - axis * dAxial;
    Vec3 oPerp = o - axis * oAxial;
    Float a = dot(dPerp, dPerp);
    if (a > Float(1e-12) * dot(ray.d, ray.d)) {
        Float b = dot(oPerp, dPerp);
        Float c = dot(oPerp, oPerp) - radius * radius;
        Vec3 l = oPerp - dPerp * (b / a);  // accurate b^2 - a c, as for spheres
        Float disc = a * (radius * radius - dot(l, l));
        if (disc >= 0) {
            Float q = -(b + std::copysign(std::sqrt(disc), b));
            Float roots[2] = {q / a, q != 0 ? c / q : q / a};
            for (Float root : roots) {
                if (root > 0 && root < best && std::abs(oAxial + root * dAxial) <= halfHeight) {
                    best = root;
                    *part = kCylinderBody;
                    found = true;
                }
            }
        }
    }

    // Caps: planes at +-halfHeight along the axis, accepted inside the disc.
    if (dAxial != 0) {
        for (Float side : {kCylinderTopCap, kCylinderBottomCap}) {
            Float root = (side * halfHeight - oAxial) / dAxial;
            if (root > 0 && root < best) {
                Vec3 radial = oPerp + dPerp * root;
                if (dot(radial, radial) <= radius * radius) {
                    best = root;
                    *part = side;
                    found = true;
                }
            }
        }
    }
    if (found) *t = best;
    return found;
}

Vec3 Cylinder::outwardNormal(const Vec3 &p, Float part) const {
    if (part != kCylinderBody) return axis * part;
    Vec3 d = p - center;
    return normalize(d - axis * dot(d, axis));
}

Vec3 Cylinder::onSurface(const Vec3 &p, Float part) const {
    Vec3 d = p - center;
    Float along = dot(d, axis);
    Vec3 radial = d - axis * along;
    if (part != kCylinderBody) return center + radial + axis * (part * halfHeight);
    Float length2 = lengthSquared(radial);
    if (!(length2 > 0)) return p;
    return center + axis * along + radial * (radius / std::sqrt(length2));
}

Vec2 Cylinder::uv(const Vec3 &p, Float part) const {
    // Frame (T, B, A) of SCENE_FORMAT.md, "Texture coordinates".
    Vec3 e = std::abs(axis.y) > Float(0.9) ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
    Vec3 tangent = normalize(cross(e, axis));
    Vec3 bitangent = cross(axis, tangent);
    Vec3 d = p - center;
    if (part == kCylinderBody) {
        return {Float(0.5) + std::atan2(dot(d, bitangent), dot(d, tangent)) / (2 * kPi),
                (dot(d, axis) + halfHeight) / (2 * halfHeight)};
    }
    return {Float(0.5) + dot(d, tangent) / (2 * radius), Float(0.5) + dot(d, bitangent) / (2 * radius)};
}

}  // namespace rt
