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

#ifdef RT_BVH_AVX2
// The slab test of one ray against a node's eight children: the ray's
// origin, 1/d and widened 1/d in every lane; rows as NodeRay has them.
// Bit i set when the ray enters child i's box at a distance in [0, limit];
// tNear[i] is that entry distance.
inline uint32_t slabHits(const WideNode &node, const int *nearRow, const int *farRow, const __m256 *o,
                         const __m256 *invD, const __m256 *invDFar, Float limit, Float *tNear) {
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
}
#else
// The same, one child after another: scalar origin, 1/d and widened 1/d.
inline uint32_t slabHits(const WideNode &node, const int *nearRow, const int *farRow, const Float *o,
                         const Float *invD, const Float *invDFar, Float limit, Float *tNear) {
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
}
#endif

// One axis of a ray's slab-test constants: 1/d, 1/d widened for the far
// plane, and the rows of the near and far planes in WideNode::bounds.
struct SlabAxis {
    Float inv, invFar;
    int nearRow, farRow;
    SlabAxis(Float d, int axis) : inv(Float(1) / d), invFar(inv * kBoxWiden) {
        bool negative = std::signbit(inv);
        nearRow = 2 * axis + (negative ? 1 : 0);
        farRow = 2 * axis + (negative ? 0 : 1);
    }
};

// The slab test's per-ray constants, for all eight children at once.
struct NodeRay {
    int nearRow[3], farRow[3];
#ifdef RT_BVH_AVX2
    __m256 o[3], invD[3], invDFar[3];
#else
    Float o[3], invD[3], invDFar[3];
#endif

    NodeRay() = default;
    explicit NodeRay(const Ray &ray) {
        for (int a = 0; a < 3; ++a) {
            const SlabAxis axis(ray.d[a], a);
            nearRow[a] = axis.nearRow;
            farRow[a] = axis.farRow;
#ifdef RT_BVH_AVX2
            o[a] = _mm256_set1_ps(ray.o[a]);
            invD[a] = _mm256_set1_ps(axis.inv);
            invDFar[a] = _mm256_set1_ps(axis.invFar);
#else
            o[a] = ray.o[a];
            invD[a] = axis.inv;
            invDFar[a] = axis.invFar;
#endif
        }
    }

    uint32_t hits(const WideNode &node, Float limit, Float *tNear) const {
        return slabHits(node, nearRow, farRow, o, invD, invDFar, limit, tNear);
    }
};

// The slab-test constants of up to eight rays, as scalars in structure of
// arrays: set up for a batch in a few vector instructions (a NodeRay each
// would be 320 bytes of stores per ray) and broadcast at each node visited.
// Ray r's values are exactly those of NodeRay(rays[r]).
struct NodeRayBatch {
    alignas(32) Float o[3][kBranching], invD[3][kBranching], invDFar[3][kBranching];
    alignas(32) int nearRow[3][kBranching], farRow[3][kBranching];

    // Rays i with bit i of `active` set; the others are not read.
    NodeRayBatch(const Ray *rays, uint32_t active) {
#ifdef RT_BVH_AVX2
        // Ray i's float k is at rays + 6 i + k.
        static_assert(sizeof(Ray) == 6 * sizeof(float), "a Ray is its origin and direction");
        const float *base = reinterpret_cast<const float *>(rays);
        const __m256i index = _mm256_setr_epi32(0, 6, 12, 18, 24, 30, 36, 42);
        const __m256i laneBits = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
        const __m256 lanes = _mm256_castsi256_ps(
            _mm256_cmpgt_epi32(_mm256_and_si256(_mm256_set1_epi32(int(active)), laneBits), _mm256_setzero_si256()));
        for (int a = 0; a < 3; ++a) {
            __m256 origin = _mm256_mask_i32gather_ps(_mm256_setzero_ps(), base + a, index, lanes, 4);
            __m256 direction = _mm256_mask_i32gather_ps(_mm256_set1_ps(1), base + 3 + a, index, lanes, 4);
            __m256 inv = _mm256_div_ps(_mm256_set1_ps(1), direction);
            _mm256_store_ps(o[a], origin);
            _mm256_store_ps(invD[a], inv);
            _mm256_store_ps(invDFar[a], _mm256_mul_ps(inv, _mm256_set1_ps(kBoxWiden)));
            // The sign bit of 1/d picks the near row: 2a + 1 when negative.
            __m256i negative = _mm256_srli_epi32(_mm256_castps_si256(inv), 31);
            __m256i nearBase = _mm256_set1_epi32(2 * a);
            _mm256_store_si256(reinterpret_cast<__m256i *>(nearRow[a]), _mm256_add_epi32(nearBase, negative));
            _mm256_store_si256(reinterpret_cast<__m256i *>(farRow[a]),
                               _mm256_sub_epi32(_mm256_set1_epi32(2 * a + 1), negative));
        }
#else
        for (uint32_t m = active; m; m &= m - 1) {
            int r = countTrailingZeros(m);
            for (int a = 0; a < 3; ++a) {
                const SlabAxis axis(rays[r].d[a], a);
                o[a][r] = rays[r].o[a];
                invD[a][r] = axis.inv;
                invDFar[a][r] = axis.invFar;
                nearRow[a][r] = axis.nearRow;
                farRow[a][r] = axis.farRow;
            }
        }
#endif
    }

    // NodeRay(rays[r]).hits(node, limit, tNear).
    uint32_t hits(int r, const WideNode &node, Float limit, Float *tNear) const {
        const int near[3] = {nearRow[0][r], nearRow[1][r], nearRow[2][r]};
        const int far[3] = {farRow[0][r], farRow[1][r], farRow[2][r]};
#ifdef RT_BVH_AVX2
        const __m256 origin[3] = {_mm256_broadcast_ss(&o[0][r]), _mm256_broadcast_ss(&o[1][r]),
                                  _mm256_broadcast_ss(&o[2][r])};
        const __m256 inv[3] = {_mm256_broadcast_ss(&invD[0][r]), _mm256_broadcast_ss(&invD[1][r]),
                               _mm256_broadcast_ss(&invD[2][r])};
        const __m256 invFar[3] = {_mm256_broadcast_ss(&invDFar[0][r]), _mm256_broadcast_ss(&invDFar[1][r]),
                                  _mm256_broadcast_ss(&invDFar[2][r])};
        return slabHits(node, near, far, origin, inv, invFar, limit, tNear);
#else
        const Float origin[3] = {o[0][r], o[1][r], o[2][r]};
        const Float inv[3] = {invD[0][r], invD[1][r], invD[2][r]};
        const Float invFar[3] = {invDFar[0][r], invDFar[1][r], invDFar[2][r]};
        return slabHits(node, near, far, origin, inv, invFar, limit, tNear);
#endif
    }
};

}  // namespace rt
