// The first stage of the BVH build: a binary tree by binned SAH (Wald 2007,
// "On fast construction of SAH-based bounding volume hierarchies"), which
// Bvh::build then collapses into eight-wide nodes.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

namespace rt {

// A primitive's box in float, rounded outward. `item` numbers the inputs:
// triangles first, then the other primitives from SahInput::firstOtherItem.
struct alignas(16) BuildPrimitive {
    float lo[3];
    uint32_t item;
    float hi[3];
    uint32_t pad;
    // Twice the centroid along `axis`: the builders only compare them.
    float centroid2(int axis) const { return lo[axis] + hi[axis]; }
};

// Grows the box [lo, hi] around p's.
inline void extendBounds(float *lo, float *hi, const BuildPrimitive &p) {
    for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], p.lo[a]);
        hi[a] = std::max(hi[a], p.hi[a]);
    }
}

struct BinaryNode {
    float lo[3];
    // Interior (count == 0): children at first and first + 1.
    // Leaf: primitives [first, first + count) of the reordered build array.
    uint32_t first;
    float hi[3];
    uint32_t count;
};

// A leaf has at most this many triangles, except where every primitive has
// the same centroid past the depth limit; a sphere or cylinder has a leaf of
// its own.
constexpr int kMaxLeafSize = 12;  // three packets
// Leaves sit at depth kMaxTreeDepth at most, so the wide traversal's stack
// needs (kBranching - 1) * kMaxTreeDepth entries.
constexpr int kMaxTreeDepth = 80;

// Builds over `prims` (reordered so that every leaf covers a range of it)
// and returns the nodes, root first. Items >= firstOtherItem never share a
// leaf with smaller ones, so every leaf holds one kind of primitive. Runs the
// subtrees of the top levels on several threads.
std::vector<BinaryNode> buildSahTree(std::vector<BuildPrimitive> &prims, uint32_t firstOtherItem);

}  // namespace rt
