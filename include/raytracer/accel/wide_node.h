// The node of the wide BVH: eight children whose boxes are stored as
// structure of arrays, so one AVX2 slab test covers all of them (Wald et al.
// 2008, "Getting rid of packets"; Embree's BVH8). 256 bytes, four cache lines.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

#include "raytracer/accel/simd.h"
#include "raytracer/core/ray.h"

namespace rt {

constexpr int kBranching = 8;

// A child reference. Interior: the index of a WideNode. Leaf (bit 63):
// `count` triangle packets, or `count` other primitive ids (bit 62), from
// `begin` in Bvh::packets() / Bvh::otherIds().
using NodeRef = uint64_t;
constexpr NodeRef kLeafBit = NodeRef(1) << 63;
constexpr NodeRef kOtherLeafBit = NodeRef(1) << 62;
constexpr NodeRef kEmptyLeaf = kLeafBit;  // a leaf with nothing in it
inline bool isLeaf(NodeRef r) { return (r & kLeafBit) != 0; }
inline bool isOtherLeaf(NodeRef r) { return (r & kOtherLeafBit) != 0; }
inline uint32_t leafBegin(NodeRef r) { return uint32_t(r); }
inline uint32_t leafCount(NodeRef r) { return uint32_t(r >> 32) & 0x3FFFFFFFu; }
inline NodeRef makeLeaf(bool other, uint32_t begin, uint32_t count) {
    return kLeafBit | (other ? kOtherLeafBit : 0) | (NodeRef(count) << 32) | begin;
}

struct alignas(64) WideNode {
    // Rows lo.x, hi.x, lo.y, hi.y, lo.z, hi.z, one column per child; an empty
    // slot has lo = +inf, hi = -inf, which no ray enters.
    float bounds[6][kBranching];
    NodeRef child[kBranching];
};
static_assert(sizeof(WideNode) == 256, "WideNode should stay four cache lines");

// Rounding in the slab test could lose a box that the ray only grazes; the
// far distances and the limit are widened by this factor (pbrt-v4,
// Bounds3::IntersectP, with margin for the extra rounding of invD * widen).
constexpr Float kBoxWiden = 1 + 8 * std::numeric_limits<Float>::epsilon();

// The slab test's per-ray constants, for all eight children at once.
struct NodeRay {
    int nearRow[3], farRow[3];
#ifdef RT_BVH_AVX2
    __m256 o[3], invD[3], invDFar[3];
#else
    Vec3 o, invD, invDFar;
#endif

    NodeRay() = default;
    explicit NodeRay(const Ray &ray) {
        for (int a = 0; a < 3; ++a) {
            Float inv = Float(1) / ray.d[a];
            Float invFar = inv * kBoxWiden;
            bool negative = std::signbit(inv);
            nearRow[a] = 2 * a + (negative ? 1 : 0);
            farRow[a] = 2 * a + (negative ? 0 : 1);
#ifdef RT_BVH_AVX2
            o[a] = _mm256_set1_ps(ray.o[a]);
            invD[a] = _mm256_set1_ps(inv);
            invDFar[a] = _mm256_set1_ps(invFar);
#else
            o[a] = ray.o[a];
            invD[a] = inv;
            invDFar[a] = invFar;
#endif
        }
    }

    // Bit i set when the ray enters child i's box at a distance in
    // [0, limit]; tNear[i] is that entry distance.
    uint32_t hits(const WideNode &node, Float limit, Float *tNear) const {
#ifdef RT_BVH_AVX2
        __m256 t0x = _mm256_mul_ps(_mm256_sub_ps(_mm256_load_ps(node.bounds[nearRow[0]]), o[0]), invD[0]);
        __m256 t0y = _mm256_mul_ps(_mm256_sub_ps(_mm256_load_ps(node.bounds[nearRow[1]]), o[1]), invD[1]);
        __m256 t0z = _mm256_mul_ps(_mm256_sub_ps(_mm256_load_ps(node.bounds[nearRow[2]]), o[2]), invD[2]);
        __m256 t1x = _mm256_mul_ps(_mm256_sub_ps(_mm256_load_ps(node.bounds[farRow[0]]), o[0]), invDFar[0]);
        __m256 t1y = _mm256_mul_ps(_mm256_sub_ps(_mm256_load_ps(node.bounds[farRow[1]]), o[1]), invDFar[1]);
        __m256 t1z = _mm256_mul_ps(_mm256_sub_ps(_mm256_load_ps(node.bounds[farRow[2]]), o[2]), invDFar[2]);
        // max/min return their second operand when the first is NaN (a
        // 0 * inf slab of an axis-parallel ray), so such a slab is ignored.
        __m256 tEnter = _mm256_max_ps(t0x, _mm256_max_ps(t0y, _mm256_max_ps(t0z, _mm256_setzero_ps())));
        __m256 tExit = _mm256_min_ps(t1x, _mm256_min_ps(t1y, _mm256_min_ps(t1z, _mm256_set1_ps(limit))));
        _mm256_store_ps(tNear, tEnter);
        return uint32_t(_mm256_movemask_ps(_mm256_cmp_ps(tEnter, tExit, _CMP_LE_OQ)));
#else
        uint32_t mask = 0;
        for (int i = 0; i < kBranching; ++i) {
            Float tEnter = 0, tExit = limit;
            for (int a = 0; a < 3; ++a) {
                Float t0 = (Float(node.bounds[nearRow[a]][i]) - o[a]) * invD[a];
                Float t1 = (Float(node.bounds[farRow[a]][i]) - o[a]) * invDFar[a];
                // NaN-safe: a 0 * inf slab leaves the interval as it is.
                tEnter = t0 > tEnter ? t0 : tEnter;
                tExit = t1 < tExit ? t1 : tExit;
            }
            tNear[i] = tEnter;
            if (tEnter <= tExit) mask |= 1u << i;
        }
        return mask;
#endif
    }
};

}  // namespace rt
