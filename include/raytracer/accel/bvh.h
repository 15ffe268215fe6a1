// One bounding volume hierarchy over every primitive of the scene: a binned
// SAH binary tree (sah_builder.h) collapsed into eight-wide nodes
// (wide_node.h), triangles packed four to a leaf packet (triangle_packet.h).
// Traversal visits the children a ray enters nearest first, with a fixed
// stack; shadow rays stop at the first hit. Spheres and cylinders live in
// the same tree, in leaves of their own, intersected through the caller's
// function: no virtual call anywhere.
#pragma once

#include <cassert>
#include <cmath>
#include <cstdint>
#include <functional>
#include <new>
#include <vector>

#include "raytracer/accel/sah_builder.h"
#include "raytracer/accel/triangle_packet.h"
#include "raytracer/accel/wide_node.h"
#include "raytracer/core/ray.h"
#include "raytracer/geometry/aabb.h"
#include "raytracer/geometry/hit.h"
#include "raytracer/geometry/triangle.h"

namespace rt {

struct AcceptAll {
    bool operator()(uint32_t) const { return true; }
};

// The most rays Bvh::intersectBatch / occludedBatch take at once.
constexpr int kRayBatch = 8;
// tMax for each ray of a batch that may go any distance (camera rays).
inline constexpr Float kUnlimitedBatch[kRayBatch] = {kInfinity, kInfinity, kInfinity, kInfinity,
                                                     kInfinity, kInfinity, kInfinity, kInfinity};
static_assert(kRayBatch == 8, "kUnlimitedBatch lists eight infinities");

// Bit (8 r + c) of m moves to bit (8 c + r): the 8x8 bit matrix transposed
// (Warren, "Hacker's Delight", 7-3).
inline uint64_t transposeBits8x8(uint64_t m) {
    uint64_t t = (m ^ (m >> 7)) & 0x00AA00AA00AA00AAULL;
    m ^= t ^ (t << 7);
    t = (m ^ (m >> 14)) & 0x0000CCCC0000CCCCULL;
    m ^= t ^ (t << 14);
    t = (m ^ (m >> 28)) & 0x00000000F0F0F0F0ULL;
    m ^= t ^ (t << 28);
    return m;
}

class Bvh {
public:
    // Triangle i reports triangleIds[i] as Hit::primitive; the other
    // primitives are known by their boxes and reported as otherIds[i].
    void build(const std::vector<TriangleGeometry> &triangles, const std::vector<uint32_t> &triangleIds,
               const std::vector<Aabb> &otherBounds, const std::vector<uint32_t> &otherIds);

    bool empty() const { return nodes_.empty(); }
    const std::vector<WideNode> &nodes() const { return nodes_; }
    const std::vector<TrianglePacket> &packets() const { return packets_; }
    const std::vector<uint32_t> &otherIds() const { return otherIds_; }
    // Nodes, triangle packets and other-primitive ids: what traversal reads.
    size_t memoryBytes() const {
        return nodes_.size() * sizeof(WideNode) + packets_.size() * sizeof(TrianglePacket) +
               otherIds_.size() * sizeof(uint32_t);
    }

    // Closest hit with 0 < t < tMax; fills t, b1, b2 and primitive. Of
    // primitives hit at exactly the same t (a shared edge or vertex) the one
    // with the smallest id wins, whatever order the leaves are visited in.
    // `other(id, ray, tMax, &hit)` intersects a non-triangle primitive: it
    // returns whether it found a hit with t < tMax and writes hit.t (and b1,
    // b2 as the primitive defines them).
    template <typename OtherFn>
    bool intersect(const Ray &ray, Float tMax, Hit *hit, OtherFn &&other) const;

    // Whether anything is hit with 0 < t < tMax. `other(id, ray, tMax)`
    // tests a non-triangle primitive; `accept(id)` can rule a hit triangle
    // out (transmittance skips translucent ones).
    template <typename OtherFn, typename AcceptFn = AcceptAll>
    bool occluded(const Ray &ray, Float tMax, OtherFn &&other, AcceptFn &&accept = AcceptAll()) const;

    // Up to kRayBatch rays walked through the tree together: coherent rays
    // (the camera rays of neighbouring pixels, their shadow rays to one
    // light) share every node visit, and the box tests of different rays,
    // being independent, overlap in the CPU instead of each waiting on its
    // own chain. Ray i takes part when bit i of `active` (< 2^kRayBatch) is
    // set. Each ray gets exactly the answer intersect() / occluded() gives
    // it: the same primitive, t and barycentrics.
    // Closest hits: returns the mask of rays that hit, with hits[i] filled.
    template <typename OtherFn>
    uint32_t intersectBatch(const Ray *rays, const Float *tMax, uint32_t active, Hit *hits, OtherFn &&other) const;
    // Returns the mask of rays blocked before their tMax.
    template <typename OtherFn>
    uint32_t occludedBatch(const Ray *rays, const Float *tMax, uint32_t active, OtherFn &&other) const;

    // Whether no leaf's box reaches into the convex cone of the points p
    // with dot(normals[i], p - apex) >= 0 for each of the `planes` normals:
    // then no ray from apex with its direction inside the cone hits
    // anything. Conservative: a box is ruled out only when it lies wholly
    // outside one of the planes, or, given otherMisses, a leaf of spheres
    // and cylinders when otherMisses(id) says each of them does.
    bool coneMissesAll(const double apex[3], const double (*normals)[3], int planes,
                       const std::function<bool(uint32_t id)> &otherMisses = {}) const;

private:
    static constexpr int kStackSize = (kBranching - 1) * kMaxTreeDepth + 1;
    // The per-ray constants of a batch, set up for the active rays only.
    // The triangle tests' broadcast ray (PacketRay) is made where a leaf
    // needs it.
    struct BatchRays {
        NodeRayBatch nodeRays;
        Float limit[kRayBatch];  // the box-test limit, tMax widened
        BatchRays(const Ray *rays, const Float *tMax, uint32_t active) : nodeRays(rays, active) {
            assert(active >> kRayBatch == 0);
            for (uint32_t m = active; m; m &= m - 1) {
                int r = countTrailingZeros(m);
                limit[r] = tMax[r] * kBoxWiden;
            }
        }
    };
    struct StackEntry {
        NodeRef ref;
        Float tNear;
    };

    // Walks the tree, nearest child first when kOrdered. `leaf(ref, &tMax)`
    // handles a leaf and may shrink tMax; traversal stops when it returns true.
    template <bool kOrdered, typename LeafFn>
    void traverse(const Ray &ray, Float tMax, LeafFn &&leaf) const;

    // A stacked child is visited later; asking for its first four cache
    // lines now hides part of the miss (measured: bounce rays ~3% faster).
    void prefetch(NodeRef ref) const {
#ifdef RT_BVH_SSE
        const char *p;
        if (!isLeaf(ref)) {
            p = reinterpret_cast<const char *>(&nodes_[ref]);
        } else if (!isOtherLeaf(ref)) {
            p = reinterpret_cast<const char *>(&packets_[leafBegin(ref)]);
        } else {
            return;
        }
        for (int line = 0; line < 4; ++line) _mm_prefetch(p + 64 * line, _MM_HINT_T0);
#else
        (void)ref;
#endif
    }

    // One leaf's primitives against one ray, for a hit that takes over from
    // *closest (and *hit, when `holding` one; see takesOver). Returns whether
    // it found one, with *closest and *hit updated.
    template <typename OtherFn>
    bool closerHitInLeaf(NodeRef ref, const Ray &ray, const PacketRay &packetRay, Float *closest, Hit *hit,
                         bool holding, OtherFn &other) const;

    // The batch walk: `leaf(ref, r)` handles a leaf for ray r, and returns
    // true when that ray is done (a shadow ray found a blocker); the walk
    // ends when all are. limit[r] is ray r's box-test limit, which the leaf
    // may shrink.
    template <typename LeafFn>
    void traverseBatch(const NodeRayBatch &nodeRays, const Float *limit, uint32_t active, LeafFn &&leaf) const;

    std::vector<WideNode> nodes_;  // root at 0
    std::vector<TrianglePacket> packets_;
    std::vector<uint32_t> otherIds_;
};

template <bool kOrdered, typename LeafFn>
void Bvh::traverse(const Ray &ray, Float tMax, LeafFn &&leaf) const {
    if (nodes_.empty()) return;
    const NodeRay nodeRay(ray);
    StackEntry stack[kStackSize];
    int top = 0;
    Float limit = tMax * kBoxWiden;
    alignas(32) Float tNear[kBranching];
    NodeRef current = 0;
    for (;;) {
        // Descend to a leaf, stacking the farther children.
        bool descending = true;
        while (!isLeaf(current)) {
            const WideNode &node = nodes_[current];
            uint32_t mask = nodeRay.hits(node, limit, tNear);
            if (mask == 0) {
                descending = false;
                break;
            }
            int first = countTrailingZeros(mask);
            mask &= mask - 1;
            if (mask == 0) {
                current = node.child[first];
                continue;
            }
            if (!kOrdered) {
                // Any hit will do: no sorting, the first child goes first.
                // (Prefetching here measured slower: many stacked children
                // are never visited once a hit is found.)
                for (; mask; mask &= mask - 1) {
                    int i = countTrailingZeros(mask);
                    stack[top++] = {node.child[i], tNear[i]};
                }
                current = node.child[first];
                continue;
            }
            int second = countTrailingZeros(mask);
            mask &= mask - 1;
            if (mask == 0) {
                if (tNear[first] > tNear[second]) std::swap(first, second);
                stack[top++] = {node.child[second], tNear[second]};
                prefetch(node.child[second]);
                current = node.child[first];
                continue;
            }
            // Three or more: stack them all, sorted so the nearest is on top.
            int base = top;
            stack[top++] = {node.child[first], tNear[first]};
            stack[top++] = {node.child[second], tNear[second]};
            for (; mask; mask &= mask - 1) {
                int i = countTrailingZeros(mask);
                stack[top++] = {node.child[i], tNear[i]};
            }
            for (int i = base; i < top; ++i) prefetch(stack[i].ref);
            for (int i = base + 1; i < top; ++i) {
                StackEntry e = stack[i];
                int j = i;
                for (; j > base && stack[j - 1].tNear < e.tNear; --j) stack[j] = stack[j - 1];
                stack[j] = e;
            }
            current = stack[--top].ref;
        }
        if (descending) {
            if (leaf(current, &tMax)) return;
            limit = tMax * kBoxWiden;
        }
        // Pop the nearest stacked child that may still hold a closer hit.
        for (;;) {
            if (top == 0) return;
            const StackEntry &e = stack[--top];
            if (e.tNear <= limit) {
                current = e.ref;
                break;
            }
        }
    }
}

template <typename OtherFn>
bool Bvh::closerHitInLeaf(NodeRef ref, const Ray &ray, const PacketRay &packetRay, Float *closest, Hit *hit,
                          bool holding, OtherFn &other) const {
    uint32_t begin = leafBegin(ref), end = begin + leafCount(ref);
    bool found = false;
    if (!isOtherLeaf(ref)) {
        for (uint32_t i = begin; i < end; ++i)
            found |= intersectPacket(packets_[i], packetRay, *closest, hit, holding || found, AcceptAll());
        return found;
    }
    for (uint32_t i = begin; i < end; ++i) {
        uint32_t id = otherIds_[i];
        bool held = holding || found;
        // One step past the limit once a hit is held, so a tie is seen at all.
        Float reach = held ? nextFloatUp(*closest) : *closest;
        Hit candidate;
        if (other(id, ray, reach, &candidate) && takesOver(candidate.t, id, *closest, held, hit->primitive)) {
            candidate.primitive = id;
            *hit = candidate;
            *closest = candidate.t;
            found = true;
        }
    }
    return found;
}

template <typename OtherFn>
bool Bvh::intersect(const Ray &ray, Float tMax, Hit *hit, OtherFn &&other) const {
    const PacketRay packetRay(ray);
    bool found = false;
    traverse<true>(ray, tMax, [&](NodeRef ref, Float *limit) {
        found |= closerHitInLeaf(ref, ray, packetRay, limit, hit, found, other);
        return false;
    });
    return found;
}

template <typename OtherFn, typename AcceptFn>
bool Bvh::occluded(const Ray &ray, Float tMax, OtherFn &&other, AcceptFn &&accept) const {
    const PacketRay packetRay(ray);
    bool blocked = false;
    traverse<false>(ray, tMax, [&](NodeRef ref, Float *limit) {
        uint32_t begin = leafBegin(ref), end = begin + leafCount(ref);
        if (isOtherLeaf(ref)) {
            for (uint32_t i = begin; i < end; ++i)
                if (other(otherIds_[i], ray, *limit)) return blocked = true;
        } else {
            for (uint32_t i = begin; i < end; ++i)
                if (occludesPacket(packets_[i], packetRay, *limit, accept)) return blocked = true;
        }
        return false;
    });
    return blocked;
}

template <typename LeafFn>
void Bvh::traverseBatch(const NodeRayBatch &nodeRays, const Float *limit, uint32_t active, LeafFn &&leaf) const {
    if (nodes_.empty() || active == 0) return;
    struct BatchEntry {
        NodeRef ref;
        uint32_t rays;
        Float tNear;
    };
    BatchEntry stack[kStackSize];
    int top = 0;
    uint32_t alive = active;
    NodeRef current = 0;
    uint32_t rays = active;
    alignas(32) Float tNear[kRayBatch][kBranching];
    for (;;) {
        bool descending = true;
        while (!isLeaf(current)) {
            const WideNode &node = nodes_[current];
            // Row r of the matrix: the children ray r enters.
            uint64_t matrix = 0;
            for (uint32_t m = rays; m; m &= m - 1) {
                int r = countTrailingZeros(m);
                matrix |= uint64_t(nodeRays.hits(r, node, limit[r], tNear[r])) << (8 * r);
            }
            // Row c now: the rays that enter child c.
            matrix = transposeBits8x8(matrix);
            if (matrix == 0) {
                descending = false;
                break;
            }
            int base = top;
            for (int c = 0; c < kBranching; ++c) {
                uint32_t childRays = uint32_t(matrix >> (8 * c)) & 0xFFu;
                if (!childRays) continue;
                // Nearest first, by the entry distance of the child's first ray.
                BatchEntry e{node.child[c], childRays, tNear[countTrailingZeros(childRays)][c]};
                int j = top++;
                for (; j > base && stack[j - 1].tNear < e.tNear; --j) stack[j] = stack[j - 1];
                stack[j] = e;
            }
            for (int i = base; i < top - 1; ++i) prefetch(stack[i].ref);
            --top;
            current = stack[top].ref;
            rays = stack[top].rays;
        }
        if (descending) {
            for (uint32_t m = rays; m; m &= m - 1) {
                int r = countTrailingZeros(m);
                if (leaf(current, r)) alive &= ~(1u << r);
            }
            if (alive == 0) return;
        }
        for (;;) {
            if (top == 0) return;
            const BatchEntry &e = stack[--top];
            rays = e.rays & alive;
            if (rays) {
                current = e.ref;
                break;
            }
        }
    }
}

template <typename OtherFn>
uint32_t Bvh::intersectBatch(const Ray *rays, const Float *tMax, uint32_t active, Hit *hits, OtherFn &&other) const {
    BatchRays batch(rays, tMax, active);
    Float closest[kRayBatch];
    for (uint32_t m = active; m; m &= m - 1) {
        int r = countTrailingZeros(m);
        closest[r] = tMax[r];
    }
    uint32_t found = 0;
    traverseBatch(batch.nodeRays, batch.limit, active, [&](NodeRef ref, int r) {
        if (closerHitInLeaf(ref, rays[r], PacketRay(rays[r]), &closest[r], &hits[r], (found >> r) & 1u, other)) {
            found |= 1u << r;
            batch.limit[r] = closest[r] * kBoxWiden;
        }
        return false;
    });
    return found;
}

template <typename OtherFn>
uint32_t Bvh::occludedBatch(const Ray *rays, const Float *tMax, uint32_t active, OtherFn &&other) const {
    BatchRays batch(rays, tMax, active);
    uint32_t blocked = 0;
    traverseBatch(batch.nodeRays, batch.limit, active, [&](NodeRef ref, int r) {
        uint32_t begin = leafBegin(ref), end = begin + leafCount(ref);
        bool hit = false;
        if (isOtherLeaf(ref)) {
            for (uint32_t i = begin; i < end && !hit; ++i) hit = other(otherIds_[i], rays[r], tMax[r]);
        } else {
            const PacketRay packetRay(rays[r]);
            for (uint32_t i = begin; i < end && !hit; ++i)
                hit = occludesPacket(packets_[i], packetRay, tMax[r], AcceptAll());
        }
        if (hit) blocked |= 1u << r;
        return hit;
    });
    return blocked;
}

}  // namespace rt
