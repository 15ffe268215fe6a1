// A ray o + t d; d need not be unit length for intersection, but every ray the
// integrators spawn is normalised.
#pragma once

#include "raytracer/core/math.h"

namespace rt {

struct Ray {
    Vec3 o;
    Vec3 d;
    Vec3 at(Float t) const { return o + d * t; }
};

// Origin for a ray leaving point p on the side of `side` (a normal pointing
// into the half-space the ray travels into). The offset grows with the
// magnitude of p, because float rounding of p and of the hit distance does.
// Forced inline: GCC kept one out-of-line copy, 1% of a Cornell box's time.
[[gnu::always_inline]] inline Vec3 offsetRayOrigin(const Vec3 &p, const Vec3 &geometricNormal, const Vec3 &side) {
    constexpr Float kRelative = Float(2e-5);
    constexpr Float kAbsolute = Float(1e-6);
    Float scale = kRelative * maxComponent(abs(p)) + kAbsolute;
    Vec3 offset = geometricNormal * scale;
    return dot(geometricNormal, side) < 0 ? p - offset : p + offset;
}

}  // namespace rt
