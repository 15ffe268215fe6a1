// Chooses one light for a shading point by walking a bounding hierarchy
// over the lights, at each node picking a child in proportion to an
// estimate of what it contributes there (Conty Estevez and Kulla 2018,
// "Importance Sampling of Many Lights with Adaptive Tree Splitting";
// pbrt-v4 12.6.3). The probability of the light chosen is exact and can be
// recomputed for any light, which MIS needs.
#pragma once

#include <cstdint>
#include <vector>

#include "raytracer/geometry/aabb.h"

namespace rt {

// What a light, or a group of lights, may send where: its box, its power,
// the cone holding its surface normals (axis w, cos of the half-angle
// thetaO) and how far about each normal it emits (cos thetaE: 0 for a
// one-sided Lambertian emitter, pi/2 beyond the normal).
struct LightBounds {
    Aabb bounds;
    Vec3 w{0, 0, 1};
    Float phi = 0;
    Float cosThetaO = 1;
    Float cosThetaE = 1;
    bool twoSided = false;

};

// The bounds of two groups together (the cone union of pbrt-v4 3.9.3).
LightBounds unite(const LightBounds &a, const LightBounds &b);

class LightBvh {
public:
    LightBvh() = default;
    // lights[i] bounds light i; lights of zero power must be left out.
    explicit LightBvh(const std::vector<LightBounds> &lights);

    bool empty() const { return nodes_.empty(); }
    // Picks a light for point p with normal n (zero: none) from u in [0,1);
    // false when no light can reach p.
    bool sample(const Vec3 &p, const Vec3 &n, Float u, uint32_t *light, Float *pmf) const;
    // The probability that sample() picks `light` at p.
    Float pmf(const Vec3 &p, const Vec3 &n, uint32_t light) const;
    // The deepest leaf's depth (the root's is 0).
    int depth() const { return depth_; }

private:
    // A node's bounds as importance() reads them: the box as its bounding
    // sphere, and the sines it would otherwise recompute at every visit.
    struct PackedBounds {
        Vec3 centre;
        Float radius = 0;
        Vec3 w;
        Float phi = 0;
        Float cosThetaO = 1, sinThetaO = 0, cosThetaE = 1;
        bool twoSided = false;
        explicit PackedBounds(const LightBounds &b);
        PackedBounds() = default;
        Float importance(const Vec3 &p, const Vec3 &n) const;
    };
    struct Node {
        LightBounds bounds;  // while building
        PackedBounds packed;
        uint32_t index = 0;  // leaf: the light; interior: the second child (the first follows the node)
        bool leaf = false;
    };
    uint32_t build(const std::vector<LightBounds> &lights, std::vector<uint32_t> &ids, size_t begin, size_t end,
                   uint64_t trail, int depth);

    std::vector<Node> nodes_;
    // Per light, the path from the root: bit d says which child at depth d.
    std::vector<uint64_t> trail_;
    int depth_ = 0;
};

}  // namespace rt
