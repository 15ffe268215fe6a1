// Bounding volume hierarchy over any primitives given by their boxes:
// binned SAH build, flattened depth-first into 32-byte nodes, traversed
// near-child-first with a fixed stack (pbrt-v4, aggregates.cpp).
#pragma once

#include <cstdint>
#include <vector>

#include "raytracer/core/ray.h"
#include "raytracer/geometry/aabb.h"

namespace rt {

struct BvhNode {
    float lo[3];
    // Leaf: index of its first primitive in primitiveOrder().
    // Interior: index of the second child (the first follows this node).
    uint32_t offset;
    float hi[3];
    uint16_t primitiveCount;  // 0 for an interior node
    uint8_t axis;             // interior: split axis, for near-child-first
    uint8_t pad;
};
static_assert(sizeof(BvhNode) == 32, "BvhNode should stay one half cache line");

// The slab test's precomputed reciprocals for one ray.
struct RayBoxTest {
    Vec3 o, invD;
    int negative[3];
    explicit RayBoxTest(const Ray &ray) : o(ray.o), invD(Float(1) / ray.d.x, Float(1) / ray.d.y, Float(1) / ray.d.z) {
        negative[0] = invD.x < 0;
        negative[1] = invD.y < 0;
        negative[2] = invD.z < 0;
    }
    bool hits(const BvhNode &node, Float tMax) const {
        const float *bx = negative[0] ? node.hi : node.lo;
        const float *ex = negative[0] ? node.lo : node.hi;
        Float t0 = (Float(bx[0]) - o.x) * invD.x, t1 = (Float(ex[0]) - o.x) * invD.x;
        const float *by = negative[1] ? node.hi : node.lo;
        const float *ey = negative[1] ? node.lo : node.hi;
        Float ty0 = (Float(by[1]) - o.y) * invD.y, ty1 = (Float(ey[1]) - o.y) * invD.y;
        const float *bz = negative[2] ? node.hi : node.lo;
        const float *ez = negative[2] ? node.lo : node.hi;
        Float tz0 = (Float(bz[2]) - o.z) * invD.z, tz1 = (Float(ez[2]) - o.z) * invD.z;
        // Widen the far ends by 2 gamma(3) so rounding never loses a box
        // (pbrt-v4 Bounds3::IntersectP).
        constexpr Float kWiden = 1 + 2 * Float(3) * std::numeric_limits<Float>::epsilon();
        t1 *= kWiden;
        ty1 *= kWiden;
        tz1 *= kWiden;
        // NaN-safe min/max: a 0 * inf slab is ignored rather than poisoning.
        Float tEnter = std::max(std::max(t0, ty0), std::max(tz0, Float(0)));
        Float tExit = std::min(std::min(t1, ty1), std::min(tz1, tMax));
        return tEnter <= tExit;
    }
};

class Bvh {
public:
    // Builds over the given boxes (primitive i has bounds[i]).
    void build(const std::vector<Aabb> &bounds);

    const std::vector<BvhNode> &nodes() const { return nodes_; }
    // Primitive indices in leaf order; a leaf covers
    // primitiveOrder()[offset .. offset + primitiveCount).
    const std::vector<uint32_t> &primitiveOrder() const { return order_; }
    bool empty() const { return nodes_.empty(); }

    // Closest-hit traversal. `leaf(first, count, tMax)` tests primitives
    // [first, first + count) of primitiveOrder(), may shrink tMax, and
    // returns whether it found a closer hit.
    template <typename LeafFn>
    void traverseClosest(const Ray &ray, Float &tMax, LeafFn &&leaf) const;
    // Any-hit traversal: stops when `leaf(first, count)` returns true.
    template <typename LeafFn>
    bool traverseAny(const Ray &ray, Float tMax, LeafFn &&leaf) const;

private:
    std::vector<BvhNode> nodes_;
    std::vector<uint32_t> order_;
};

template <typename LeafFn>
void Bvh::traverseClosest(const Ray &ray, Float &tMax, LeafFn &&leaf) const {
    if (nodes_.empty()) return;
    RayBoxTest box(ray);
    uint32_t stack[64];
    int top = 0;
    uint32_t current = 0;
    for (;;) {
        const BvhNode &node = nodes_[current];
        if (box.hits(node, tMax)) {
            if (node.primitiveCount > 0) {
                leaf(node.offset, node.primitiveCount, tMax);
                if (top == 0) break;
                current = stack[--top];
            } else if (box.negative[node.axis]) {
                stack[top++] = current + 1;
                current = node.offset;
            } else {
                stack[top++] = node.offset;
                current = current + 1;
            }
        } else {
            if (top == 0) break;
            current = stack[--top];
        }
    }
}

template <typename LeafFn>
bool Bvh::traverseAny(const Ray &ray, Float tMax, LeafFn &&leaf) const {
    if (nodes_.empty()) return false;
    RayBoxTest box(ray);
    uint32_t stack[64];
    int top = 0;
    uint32_t current = 0;
    for (;;) {
        const BvhNode &node = nodes_[current];
        if (box.hits(node, tMax)) {
            if (node.primitiveCount > 0) {
                if (leaf(node.offset, node.primitiveCount)) return true;
                if (top == 0) break;
                current = stack[--top];
            } else if (box.negative[node.axis]) {
                stack[top++] = current + 1;
                current = node.offset;
            } else {
                stack[top++] = node.offset;
                current = current + 1;
            }
        } else {
            if (top == 0) break;
            current = stack[--top];
        }
    }
    return false;
}

}  // namespace rt
