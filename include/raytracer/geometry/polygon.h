// Triangulation of the polygons mesh files contain (OBJ faces with more than
// three corners).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "raytracer/core/math.h"

namespace rt {

// Ear clipping in the polygon's best-fit plane (Newell normal): concave
// polygons come out right and every triangle keeps the polygon's winding.
// Returns corner indices into `polygon`; zero-area pieces are left out.
// `exact` (optional) is set to false when the polygon crosses itself in
// that plane (self-intersecting, or a strongly twisted quad) and was clipped
// approximately, still into polygon.size() - 2 triangles at most.
std::vector<std::array<uint32_t, 3>> triangulatePolygon(const std::vector<Vec3> &polygon,
                                                        bool *exact = nullptr);

}  // namespace rt
