// Light sources. A small closed set, so a variant rather than a hierarchy
// (lajolla's style); emissive triangles are lights too in pathtracing mode.
#pragma once

#include <variant>
#include <vector>

#include "raytracer/core/math.h"

namespace rt {

struct PointLight {
    Vec3 position;
    Color intensity;
};

// Parallelogram with centre `position` and HALF-edge vectors u, v; emits on
// the side of normalize(u x v) only.
struct AreaLight {
    Vec3 position;
    Vec3 u;
    Vec3 v;
    Color intensity;
    int samples = 16;  // phong: points on a stratified grid
    // Pathtracing: the first of the two emitting triangles it became.
    int firstTriangle = -1;

    Vec3 normal() const { return normalize(cross(u, v)); }
    Float area() const { return 4 * length(cross(u, v)); }
    // The point at (s, t) in [0,1]^2 across the parallelogram.
    Vec3 pointAt(Float s, Float t) const { return position + u * (2 * s - 1) + v * (2 * t - 1); }
};

using Light = std::variant<PointLight, AreaLight>;

// One point a shading step sends a shadow ray to, with its intensity.
struct LightPoint {
    Vec3 position;
    Color intensity;
};

// The grid used for an area light of n samples in phong mode: columns x rows
// with columns * rows >= n; sample i sits in cell (i % columns, i / columns).
void areaLightGrid(int samples, int *columns, int *rows);

}  // namespace rt
