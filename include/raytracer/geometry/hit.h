// What the intersection hot loop keeps about the closest hit so far. Normals,
// UVs and materials are computed once, for the winner (Scene::interaction).
#pragma once

#include <cstdint>

#include "raytracer/core/math.h"

namespace rt {

struct Hit {
    Float t = kInfinity;
    // Triangles: barycentrics of v1 and v2. Cylinders: b1 holds the part hit
    // (kCylinderBody, kCylinderTopCap, kCylinderBottomCap).
    Float b1 = 0;
    Float b2 = 0;
    uint32_t primitive = UINT32_MAX;
    bool found() const { return primitive != UINT32_MAX; }
};

}  // namespace rt
