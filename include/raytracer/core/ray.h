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
// into the half-space the ray travels into), moved off it by 17-34 ulps of
// `scale`, the magnitude whose rounding p carries
// (SurfaceInteraction::offsetScale: |p| on a triangle, |centre| + radius on
// a sphere, whose points near the origin still carry the centre's
// rounding). That is enough because p is computed on its surface
// (Scene::interaction), and because a triangle test refuses hits within its
// own rounding error (kScaledTError), however thin the triangle. Ten times
// more moved shadows by 0.02 units 1000 units from the origin
// (test_ray_offset.cpp). Forced inline: GCC kept one out-of-line copy, 1%
// of a Cornell box's time.
[[gnu::always_inline]] inline Vec3 offsetRayOrigin(const Vec3 &p, const Vec3 &geometricNormal, const Vec3 &side,
                                                   Float scale) {
    constexpr Float kRelative = Float(2e-6);
    // No absolute term to speak of (1e-6 was 1% of a ball of radius 1e-4):
    // scale is 0 only where p is exactly 0, computed without rounding.
    constexpr Float kAbsolute = Float(1e-30);
    Vec3 offset = geometricNormal * (kRelative * scale + kAbsolute);
    return dot(geometricNormal, side) < 0 ? p - offset : p + offset;
}

}  // namespace rt
