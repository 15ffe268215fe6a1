// Chooses one light for a shading point by walking a bounding hierarchy
// over the lights, at each node picking a child in proportion to an
// estimate of what it contributes there (Conty Estevez and Kulla 2018,
// "Importance Sampling of Many Lights with Adaptive Tree Splitting";
// pbrt-v4 12.6.3). The probability of the light chosen is exact and can be
// recomputed for any light, which MIS needs.
#pragma once

#include <cstddef>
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
};

// The bounds of two groups together (the cone union of pbrt-v4 3.9.3).
LightBounds unite(const LightBounds &a, const LightBounds &b);

class LightBvh {
public:
    // Children per node: one AVX2 register of importances.
    static constexpr int kWidth = 8;

    LightBvh() = default;
    // lights[i] bounds light i; lights of zero power must be left out.
    explicit LightBvh(const std::vector<LightBounds> &lights);

    bool empty() const { return nodes_.empty() && !single_; }
    // Picks a light for point p with normal n (zero: none) from u in [0,1);
    // false when no light can reach p.
    bool sample(const Vec3 &p, const Vec3 &n, Float u, uint32_t *light, Float *pmf) const;
    // The probability that sample() picks `light` at p.
    Float pmf(const Vec3 &p, const Vec3 &n, uint32_t light) const;
    // The deepest light's depth: 0 for a lone light, 1 for one of the
    // root's children.
    int depth() const { return depth_; }

private:
    // Up to kWidth children's bounds, struct of arrays, as importance()
    // reads them: each box as its bounding sphere, and the sines it would
    // otherwise recompute at every visit. An unused lane has phi = 0.
    struct alignas(32) Node {
        Float centreX[kWidth], centreY[kWidth], centreZ[kWidth], radius[kWidth];
        Float wX[kWidth], wY[kWidth], wZ[kWidth], phi[kWidth];
        Float cosThetaO[kWidth], sinThetaO[kWidth], cosThetaE[kWidth];
        Float cosThetaOSigned2[kWidth];  // cos thetaO |cos thetaO|
        Float inverseRadius2[kWidth];  // 1 / radius^2: infinite for a point
        // 0 for a lane with one normal, infinite for one that emits every
        // way (a point light, a sphere): see planeImportances().
        Float omniReach[kWidth];
        // (Every array read as a register above, 32-byte aligned.)
        // A light (kLeaf set) or a node index.
        uint32_t child[kWidth];
        uint32_t parent = kNone;  // node * kWidth + lane in it; kNone at the root
        // Every used lane one of those two, one-sided (cos thetaO = 1 or
        // -1, cos thetaE = 0): importances() then takes planeImportances()'s
        // shorter way.
        bool byPlanes = true;
        void set(int lane, const LightBounds &bounds, uint32_t child);
    };
    static_assert(offsetof(Node, omniReach) % 32 == 0 && offsetof(Node, inverseRadius2) % 32 == 0,
                  "importances() loads each lane array as one aligned AVX2 register");
    // Up to this many lights are not grouped: each is weighed by its own
    // importance at every shading point, in nodes of kWidth side by side:
    // better choices than a tree's groups (emissive_mesh, 20 lights: 1.6x
    // less noise) in the time of its two-level walk. Past 32 the walk wins
    // (50 lights weighed one by one: 27% slower for the same noise).
    static constexpr int kFlatLights = 32;
    static constexpr uint32_t kLeaf = 0x80000000u;
    static constexpr uint32_t kNone = 0xffffffffu;
    // The longest walk: median splits past kMedianSplitDepth bound it.
    static constexpr int kMaxDepth = 128;

    // The importance of each lane of `node` at p (Conty Estevez and Kulla
    // 2018, section 4.1); unused lanes give 0.
    static void importances(const Node &node, const Vec3 &p, const Vec3 &n, Float *out);
    // importances() for a node whose lanes all have one normal or none.
    static void planeImportances(const Node &node, const Vec3 &p, const Vec3 &n, Float *out);
    // The importances and their running sums (sums[kWidth - 1] the total).
    static void runningSums(const Node &node, const Vec3 &p, const Vec3 &n, Float *importance, Float *sums);
    // The lane whose stretch of the running sums holds target.
    static int chooseLane(const Float *importance, const Float *sums, Float target);
    // The probability of taking `lane` at `node`: its share of the sum.
    static double choiceProbability(const Node &node, const Vec3 &p, const Vec3 &n, int lane);

    void buildFlat(const std::vector<LightBounds> &lights);
    // Every light's importance and the running sums per node; the total.
    double flatImportances(const Vec3 &p, const Vec3 &n, Float *importance, Float *sums) const;
    bool sampleFlat(const Vec3 &p, const Vec3 &n, Float uLight, uint32_t *light, Float *pmf) const;

    struct BuildNode;
    static uint32_t buildBinary(const std::vector<LightBounds> &lights, std::vector<uint32_t> &ids, size_t begin,
                                size_t end, int depth, std::vector<BuildNode> &nodes);
    uint32_t collapse(const std::vector<BuildNode> &binary, uint32_t root, uint32_t parent, int depth);

    std::vector<Node> nodes_;  // root at 0
    // Per light: node * kWidth + lane where it is a child.
    std::vector<uint32_t> place_;
    // Flat: the light in each lane of nodes_, those weighedByPlanes first.
    std::vector<uint32_t> flatOrder_;
    bool single_ = false;  // one light: it is always chosen
    bool flat_ = false;    // at most kFlatLights: no hierarchy (buildFlat)
    int depth_ = 0;
};

}  // namespace rt
