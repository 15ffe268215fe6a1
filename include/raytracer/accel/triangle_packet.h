// Triangles as the BVH leaves store them: four at a time, structure of
// arrays (vertex v0 and edges e1 = v1 - v0, e2 = v2 - v0 per lane), so one
// SSE Moller-Trumbore test covers the packet. The edges are those of
// TriangleGeometry, so b1 and b2 are the barycentrics of the original v1, v2.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

#include "raytracer/accel/simd.h"
#include "raytracer/core/ray.h"
#include "raytracer/geometry/hit.h"
#include "raytracer/geometry/triangle.h"

namespace rt {

constexpr int kPacketWidth = 4;

struct alignas(32) TrianglePacket {
    Float v0[3][kPacketWidth];  // [axis][lane]
    Float e1[3][kPacketWidth];
    Float e2[3][kPacketWidth];
    uint32_t id[kPacketWidth];  // reported as Hit::primitive; unused lanes have zero edges

    void set(int lane, const TriangleGeometry &g, uint32_t primitiveId) {
        for (int a = 0; a < 3; ++a) {
            v0[a][lane] = g.v0[a];
            e1[a][lane] = g.e1[a];
            e2[a][lane] = g.e2[a];
        }
        id[lane] = primitiveId;
    }
    TriangleGeometry lane(int i) const {
        return {Vec3(v0[0][i], v0[1][i], v0[2][i]), Vec3(e1[0][i], e1[1][i], e1[2][i]),
                Vec3(e2[0][i], e2[1][i], e2[2][i])};
    }
};

// The ray broadcast once per traversal for the packet tests.
struct PacketRay {
#ifdef RT_BVH_SSE
    __m128 o[3], d[3];
    PacketRay() = default;
    explicit PacketRay(const Ray &ray) {
        for (int a = 0; a < 3; ++a) {
            o[a] = _mm_set1_ps(ray.o[a]);
            d[a] = _mm_set1_ps(ray.d[a]);
        }
    }
#else
    Ray ray;
    PacketRay() = default;
    explicit PacketRay(const Ray &r) : ray(r) {}
#endif
};

#ifdef RT_BVH_SSE
namespace packet_detail {

// Moller-Trumbore (1997) on four lanes: the algorithm of
// TriangleGeometry::intersect (two-sided, edges inclusive, det == 0 never
// hit), rounded in places by FMA, so t agrees to the last bits. The
// barycentric tests run on values scaled by |det|, without a division.
// Returns the lanes that pass them with scaled t above its rounding error
// (kScaledTError); the caller applies t < tMax.
struct Candidates {
    __m128 u, v, scaledT, absDet;
    int mask;
};

// t = scaledT * (1 / absDet) carries two roundings and tMax * absDet one;
// 16 float epsilons cover them with room to spare (for normal numbers).
constexpr float kScaledWiden = 1 + 16 * std::numeric_limits<float>::epsilon();

inline Candidates mollerTrumbore(const TrianglePacket &p, const PacketRay &r) {
    const __m128 e1x = _mm_load_ps(p.e1[0]), e1y = _mm_load_ps(p.e1[1]), e1z = _mm_load_ps(p.e1[2]);
    const __m128 e2x = _mm_load_ps(p.e2[0]), e2y = _mm_load_ps(p.e2[1]), e2z = _mm_load_ps(p.e2[2]);
    // p = d x e2, det = e1 . p
    __m128 px = mulSub(r.d[1], e2z, _mm_mul_ps(r.d[2], e2y));
    __m128 py = mulSub(r.d[2], e2x, _mm_mul_ps(r.d[0], e2z));
    __m128 pz = mulSub(r.d[0], e2y, _mm_mul_ps(r.d[1], e2x));
    __m128 det = mulAdd(e1x, px, mulAdd(e1y, py, _mm_mul_ps(e1z, pz)));
    const __m128 signMask = _mm_set1_ps(-0.0f);
    __m128 sign = _mm_and_ps(det, signMask);
    __m128 absDet = _mm_andnot_ps(signMask, det);
    // s = o - v0, u = (s . p) sign
    __m128 sx = _mm_sub_ps(r.o[0], _mm_load_ps(p.v0[0]));
    __m128 sy = _mm_sub_ps(r.o[1], _mm_load_ps(p.v0[1]));
    __m128 sz = _mm_sub_ps(r.o[2], _mm_load_ps(p.v0[2]));
    __m128 u = _mm_xor_ps(mulAdd(sx, px, mulAdd(sy, py, _mm_mul_ps(sz, pz))), sign);
    // q = s x e1, v = (d . q) sign
    __m128 qx = mulSub(sy, e1z, _mm_mul_ps(sz, e1y));
    __m128 qy = mulSub(sz, e1x, _mm_mul_ps(sx, e1z));
    __m128 qz = mulSub(sx, e1y, _mm_mul_ps(sy, e1x));
    __m128 v = _mm_xor_ps(mulAdd(r.d[0], qx, mulAdd(r.d[1], qy, _mm_mul_ps(r.d[2], qz))), sign);
    const __m128 zero = _mm_setzero_ps();
    __m128 inside = _mm_and_ps(_mm_and_ps(_mm_cmpge_ps(u, zero), _mm_cmpge_ps(v, zero)),
                               _mm_and_ps(_mm_cmple_ps(_mm_add_ps(u, v), absDet), _mm_cmpneq_ps(det, zero)));
    Candidates c;
    c.mask = _mm_movemask_ps(inside);
    if (c.mask == 0) return c;
    c.scaledT = _mm_xor_ps(mulAdd(e2x, qx, mulAdd(e2y, qy, _mm_mul_ps(e2z, qz))), sign);
    // Beyond its own rounding (scaledTErrorBound, in the same order).
    auto l1 = [&](__m128 x, __m128 y, __m128 z) {
        return _mm_add_ps(_mm_add_ps(_mm_andnot_ps(signMask, x), _mm_andnot_ps(signMask, y)),
                          _mm_andnot_ps(signMask, z));
    };
    __m128 bound = _mm_mul_ps(_mm_mul_ps(_mm_mul_ps(_mm_set1_ps(kScaledTError), l1(sx, sy, sz)), l1(e1x, e1y, e1z)),
                              l1(e2x, e2y, e2z));
    c.mask &= _mm_movemask_ps(_mm_cmpgt_ps(c.scaledT, bound));
    c.u = u;
    c.v = v;
    c.absDet = absDet;
    return c;
}

}  // namespace packet_detail
#endif

// Whether a hit at (t, id) is taken over the current limit tMax: nearer,
// or, once a hit is held (then tMax is its t), as near with a smaller
// primitive id. Ordering hits by (t, id) makes the closest hit independent
// of the order leaves are visited in, so a ray traced alone and in a batch
// gets the same primitive even where triangles share an edge.
inline bool takesOver(Float t, uint32_t id, Float tMax, bool holding, uint32_t heldId) {
    return t < tMax || (holding && t == tMax && id < heldId);
}

// Closest hit among the packet's lanes with 0 < t < tMax (or t == tMax and a
// smaller id than hit->primitive when `holding` a hit, see takesOver). On a
// hit, shrinks tMax and writes t, b1, b2 and the lane's id into *hit.
// `accept(id)` can veto a lane (it is called only for lanes that are hit).
template <typename AcceptFn>
inline bool intersectPacket(const TrianglePacket &p, const PacketRay &r, Float &tMax, Hit *hit, bool holding,
                            AcceptFn &&accept) {
    const uint32_t heldId = holding ? hit->primitive : 0;
#ifdef RT_BVH_SSE
    packet_detail::Candidates c = packet_detail::mollerTrumbore(p, r);
    if (c.mask == 0) return false;
    // Most candidates lie beyond the closest hit so far: rule them out on the
    // scaled t before paying for the division. The product is widened by a
    // few roundings so that no candidate whose divided t would pass is lost.
    const __m128 limit = _mm_set1_ps(tMax);
    const __m128 scaledLimit = _mm_mul_ps(_mm_mul_ps(limit, c.absDet), _mm_set1_ps(packet_detail::kScaledWiden));
    if ((c.mask & _mm_movemask_ps(_mm_cmple_ps(c.scaledT, scaledLimit))) == 0) return false;
    __m128 invDet = _mm_div_ps(_mm_set1_ps(1.0f), c.absDet);
    __m128 t = _mm_mul_ps(c.scaledT, invDet);
    int mask = c.mask & _mm_movemask_ps(_mm_cmple_ps(t, limit));
    if (mask == 0) return false;
    alignas(16) float ts[4];
    _mm_store_ps(ts, t);
    int best = -1;
    for (; mask; mask &= mask - 1) {
        int lane = countTrailingZeros(uint32_t(mask));
        if (!takesOver(ts[lane], p.id[lane], tMax, holding, heldId)) continue;
        bool better = best < 0 || ts[lane] < ts[best] || (ts[lane] == ts[best] && p.id[lane] < p.id[best]);
        if (better && accept(p.id[lane])) best = lane;
    }
    if (best < 0) return false;
    alignas(16) float us[4], vs[4], inv[4];
    _mm_store_ps(us, c.u);
    _mm_store_ps(vs, c.v);
    _mm_store_ps(inv, invDet);
    tMax = ts[best];
    hit->t = ts[best];
    hit->b1 = us[best] * inv[best];
    hit->b2 = vs[best] * inv[best];
    hit->primitive = p.id[best];
    return true;
#else
    bool found = false;
    // One step past tMax, so that a tie at tMax is seen at all.
    const Float reach = holding ? nextFloatUp(tMax) : tMax;
    for (int lane = 0; lane < kPacketWidth; ++lane) {
        Float t, b1, b2;
        if (!p.lane(lane).intersect(r.ray, reach, &t, &b1, &b2)) continue;
        bool takes = found ? (t < tMax || (t == tMax && p.id[lane] < hit->primitive))
                           : takesOver(t, p.id[lane], tMax, holding, heldId);
        if (takes && accept(p.id[lane])) {
            tMax = t;
            hit->t = t;
            hit->b1 = b1;
            hit->b2 = b2;
            hit->primitive = p.id[lane];
            found = true;
        }
    }
    return found;
#endif
}

// Whether any lane is hit with 0 < t < tMax (and accepted).
template <typename AcceptFn>
inline bool occludesPacket(const TrianglePacket &p, const PacketRay &r, Float tMax, AcceptFn &&accept) {
#ifdef RT_BVH_SSE
    packet_detail::Candidates c = packet_detail::mollerTrumbore(p, r);
    if (c.mask == 0) return false;
    // t < tMax as scaledT < tMax |det|: no division for a yes-or-no answer.
    int mask = c.mask & _mm_movemask_ps(_mm_cmplt_ps(c.scaledT, _mm_mul_ps(_mm_set1_ps(tMax), c.absDet)));
    for (; mask; mask &= mask - 1)
        if (accept(p.id[countTrailingZeros(uint32_t(mask))])) return true;
    return false;
#else
    for (int lane = 0; lane < kPacketWidth; ++lane) {
        Float t, b1, b2;
        if (p.lane(lane).intersect(r.ray, tMax, &t, &b1, &b2) && accept(p.id[lane])) return true;
    }
    return false;
#endif
}

}  // namespace rt
