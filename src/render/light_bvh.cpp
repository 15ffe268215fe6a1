#include "raytracer/render/light_bvh.h"

#include <algorithm>
#include <array>
#include <cassert>

#include "raytracer/accel/simd.h"

namespace rt {

namespace {

Float safeSqrt(Float v) { return std::sqrt(std::max(Float(0), v)); }
Float safeAcos(Float v) { return std::acos(clamp(v, -1, 1)); }

// v rotated by `angle` about the unit axis k (Rodrigues' formula).
Vec3 rotate(const Vec3 &v, const Vec3 &k, Float angle) {
    Float c = std::cos(angle), s = std::sin(angle);
    return v * c + cross(k, v) * s + k * (dot(k, v) * (1 - c));
}

// The cost of a group in the build: power times the solid angle its cone
// of emission covers times the area of its box, stretched for thin boxes
// split across (Conty Estevez and Kulla 2018, eq. 2 and 3).
double groupCost(const LightBounds &b, const Aabb &nodeBounds, int axis) {
    double thetaO = safeAcos(b.cosThetaO), thetaE = safeAcos(b.cosThetaE);
    double thetaW = std::min(thetaO + thetaE, double(kPi));
    double sinThetaO = safeSqrt(1 - b.cosThetaO * b.cosThetaO);
    double mOmega = 2 * kPi * (1 - b.cosThetaO) +
                    kPi / 2 * (2 * thetaW * sinThetaO - std::cos(thetaO - 2 * thetaW) - 2 * thetaO * sinThetaO + b.cosThetaO);
    Vec3 d = nodeBounds.diagonal();
    double kr = d[axis] > 0 ? maxComponent(d) / d[axis] : 1;
    return double(b.phi) * mOmega * kr * double(b.bounds.surfaceArea());
}

// A single normal (a triangle, a rectangle, a group of coplanar ones facing
// the same way) or every direction (a point light, a sphere, a group of
// them), emitting to pi/2 past each normal: LightBvh::planeImportances().
bool weighedByPlanes(const LightBounds &b) { return (b.cosThetaO == 1 || b.cosThetaO == -1) && b.cosThetaE == 0; }

constexpr int kBuckets = 12;
// Past this depth every split halves the lights, so that no path from the
// root is longer than 40 + log2(lights) < LightBvh::kMaxDepth.
constexpr int kMedianSplitDepth = 40;

}  // namespace

// The binary tree the build makes first; collapse() packs it into nodes of
// kWidth children.
struct LightBvh::BuildNode {
    LightBounds bounds;
    uint32_t index = 0;  // leaf: the light; interior: the second child (the first follows the node)
    bool leaf = false;
};

uint32_t LightBvh::buildBinary(const std::vector<LightBounds> &lights, std::vector<uint32_t> &ids, size_t begin,
                               size_t end, int depth, std::vector<BuildNode> &nodes) {
    const uint32_t nodeIndex = uint32_t(nodes.size());
    nodes.emplace_back();
    if (end - begin == 1) {
        nodes[nodeIndex].bounds = lights[ids[begin]];
        nodes[nodeIndex].index = ids[begin];
        nodes[nodeIndex].leaf = true;
        return nodeIndex;
    }
    Aabb bounds, centroids;
    for (size_t i = begin; i < end; ++i) {
        bounds.extend(lights[ids[i]].bounds);
        centroids.extend(lights[ids[i]].bounds.centroid());
    }

    // Binned split with the lowest cost over the three axes.
    double bestCost = kInfinity;
    int bestAxis = -1, bestSplit = 0;
    if (depth < kMedianSplitDepth) {
        for (int axis = 0; axis < 3; ++axis) {
            Float lo = centroids.lo[axis], extent = centroids.hi[axis] - lo;
            if (!(extent > 0)) continue;
            std::array<LightBounds, kBuckets> buckets{};
            for (size_t i = begin; i < end; ++i) {
                const LightBounds &l = lights[ids[i]];
                int b = std::min(int(kBuckets * ((l.bounds.centroid()[axis] - lo) / extent)), kBuckets - 1);
                buckets[size_t(b)] = unite(buckets[size_t(b)], l);
            }
            // Every split's two sides from one sweep each way.
            std::array<LightBounds, kBuckets> above{};
            above[kBuckets - 1] = buckets[kBuckets - 1];
            for (int b = kBuckets - 2; b > 0; --b) above[size_t(b)] = unite(buckets[size_t(b)], above[size_t(b + 1)]);
            LightBounds below;
            for (int split = 1; split < kBuckets; ++split) {
                below = unite(below, buckets[size_t(split - 1)]);
                const LightBounds &rest = above[size_t(split)];
                if (!(below.phi > 0) || !(rest.phi > 0)) continue;
                double cost = groupCost(below, bounds, axis) + groupCost(rest, bounds, axis);
                if (cost < bestCost) {
                    bestCost = cost;
                    bestAxis = axis;
                    bestSplit = split;
                }
            }
        }
    }
    size_t middle = begin;
    if (bestAxis >= 0 && bestCost > 0) {
        Float lo = centroids.lo[bestAxis], extent = centroids.hi[bestAxis] - lo;
        auto below = std::partition(ids.begin() + long(begin), ids.begin() + long(end), [&](uint32_t id) {
            int b = std::min(int(kBuckets * ((lights[id].bounds.centroid()[bestAxis] - lo) / extent)), kBuckets - 1);
            return b < bestSplit;
        });
        middle = size_t(below - ids.begin());
    }
    if (middle == begin || middle == end) {
        // No useful split (coincident lights, zero-area point lights, or
        // too deep): halve them along the widest spread of centroids.
        int axis = centroids.longestAxis();
        middle = begin + (end - begin) / 2;
        std::nth_element(ids.begin() + long(begin), ids.begin() + long(middle), ids.begin() + long(end),
                         [&](uint32_t a, uint32_t b) {
                             return lights[a].bounds.centroid()[axis] < lights[b].bounds.centroid()[axis];
                         });
    }
    uint32_t first = buildBinary(lights, ids, begin, middle, depth + 1, nodes);
    uint32_t second = buildBinary(lights, ids, middle, end, depth + 1, nodes);
    nodes[nodeIndex].index = second;
    nodes[nodeIndex].bounds = unite(nodes[first].bounds, nodes[second].bounds);
    return nodeIndex;
}


void LightBvh::Node::set(int lane, const LightBounds &b, uint32_t id) {
    Vec3 c = b.bounds.centroid();
    centreX[lane] = c.x;
    centreY[lane] = c.y;
    centreZ[lane] = c.z;
    radius[lane] = length(b.bounds.diagonal()) / 2;
    inverseRadius2[lane] = radius[lane] > 0 ? 1 / (radius[lane] * radius[lane]) : kInfinity;
    wX[lane] = b.w.x;
    wY[lane] = b.w.y;
    wZ[lane] = b.w.z;
    phi[lane] = b.phi;
    cosThetaO[lane] = b.cosThetaO;
    sinThetaO[lane] = safeSqrt(1 - b.cosThetaO * b.cosThetaO);
    cosThetaOSigned2[lane] = b.cosThetaO * std::abs(b.cosThetaO);
    cosThetaE[lane] = b.cosThetaE;
    omniReach[lane] = b.cosThetaO == -1 ? kInfinity : 0;
    child[lane] = id;
    if (b.phi > 0 && !weighedByPlanes(b)) byPlanes = false;
}

LightBounds unite(const LightBounds &a, const LightBounds &b) {
    if (!(a.phi > 0)) return b;
    if (!(b.phi > 0)) return a;
    LightBounds u;
    u.bounds = a.bounds;
    u.bounds.extend(b.bounds);
    u.phi = a.phi + b.phi;
    u.cosThetaE = std::min(a.cosThetaE, b.cosThetaE);
    // The smallest cone holding both cones (pbrt-v4 3.9.3).
    Float thetaA = safeAcos(a.cosThetaO), thetaB = safeAcos(b.cosThetaO);
    Float thetaD = safeAcos(dot(a.w, b.w));
    if (std::min(thetaD + thetaB, kPi) <= thetaA) {
        u.w = a.w;
        u.cosThetaO = a.cosThetaO;
        return u;
    }
    if (std::min(thetaD + thetaA, kPi) <= thetaB) {
        u.w = b.w;
        u.cosThetaO = b.cosThetaO;
        return u;
    }
    Float thetaO = (thetaA + thetaD + thetaB) / 2;
    Vec3 axis = cross(a.w, b.w);
    if (thetaO >= kPi || !(lengthSquared(axis) > 0)) {
        u.w = a.w;
        u.cosThetaO = -1;
        return u;
    }
    u.w = normalize(rotate(a.w, normalize(axis), thetaO - thetaA));
    u.cosThetaO = std::cos(thetaO);
    return u;
}

LightBvh::LightBvh(const std::vector<LightBounds> &lights) {
    if (lights.empty()) return;
    place_.assign(lights.size(), kNone);
    if (lights.size() == 1) {
        single_ = true;
        return;
    }
    if (lights.size() <= size_t(kFlatLights)) {
        buildFlat(lights);
        return;
    }
    std::vector<uint32_t> ids(lights.size());
    for (size_t i = 0; i < ids.size(); ++i) ids[i] = uint32_t(i);
    std::vector<BuildNode> binary;
    binary.reserve(2 * lights.size());
    buildBinary(lights, ids, 0, ids.size(), 0, binary);
    nodes_.reserve(lights.size() / (kWidth - 1) + 1);
    collapse(binary, 0, kNone, 1);
}

void LightBvh::buildFlat(const std::vector<LightBounds> &lights) {
    flat_ = true;
    depth_ = 1;
    LightBounds none;  // a point at the origin with no power
    none.bounds.extend(Vec3(0));
    // The lights weighed by planes first, so that they fill nodes of their own.
    flatOrder_.resize(lights.size());
    for (size_t i = 0; i < lights.size(); ++i) flatOrder_[i] = uint32_t(i);
    std::stable_partition(flatOrder_.begin(), flatOrder_.end(), [&](uint32_t i) { return weighedByPlanes(lights[i]); });
    nodes_.resize((lights.size() + kWidth - 1) / kWidth);
    for (size_t i = 0; i < nodes_.size() * kWidth; ++i) {
        Node &node = nodes_[i / kWidth];
        int lane = int(i % kWidth);
        if (i < lights.size()) {
            uint32_t light = flatOrder_[i];
            node.set(lane, lights[light], light | kLeaf);
            place_[light] = uint32_t(i);
        } else {
            node.set(lane, none, kNone);
        }
    }
}

// A node of up to kWidth children: the binary node's two, each interior one
// of the most power replaced by its own two until there are kWidth. Lanes
// the build does not fill keep phi = 0, hence importance 0.
uint32_t LightBvh::collapse(const std::vector<BuildNode> &binary, uint32_t root, uint32_t parent, int depth) {
    assert(depth < kMaxDepth);
    depth_ = std::max(depth_, depth);
    uint32_t index = uint32_t(nodes_.size());
    nodes_.emplace_back();
    Node &fresh = nodes_.back();
    LightBounds none;  // a point at the origin with no power
    none.bounds.extend(Vec3(0));
    for (int lane = 0; lane < kWidth; ++lane) fresh.set(lane, none, kNone);
    fresh.parent = parent;

    std::array<uint32_t, kWidth> children{};
    int count = 0;
    children[size_t(count++)] = root + 1;
    children[size_t(count++)] = binary[root].index;
    while (count < kWidth) {
        int widest = -1;
        for (int k = 0; k < count; ++k) {
            const BuildNode &c = binary[children[size_t(k)]];
            if (!c.leaf && (widest < 0 || c.bounds.phi > binary[children[size_t(widest)]].bounds.phi)) widest = k;
        }
        if (widest < 0) break;
        uint32_t split = children[size_t(widest)];
        children[size_t(widest)] = split + 1;
        children[size_t(count++)] = binary[split].index;
    }
    for (int lane = 0; lane < count; ++lane) {
        const BuildNode &c = binary[children[size_t(lane)]];
        uint32_t place = index * kWidth + uint32_t(lane);
        uint32_t id;
        if (c.leaf) {
            id = c.index | kLeaf;
            place_[c.index] = place;
            depth_ = std::max(depth_, depth);
        } else {
            // The recursion may grow nodes_: no reference is held across it.
            id = collapse(binary, children[size_t(lane)], place, depth + 1);
        }
        nodes_[index].set(lane, c.bounds, id);
    }
    return index;
}

namespace {

#ifdef RT_BVH_AVX2
// The square root of max(v, 0).
inline __m256 sqrtClamped8(__m256 v) { return _mm256_sqrt_ps(_mm256_max_ps(v, _mm256_setzero_ps())); }

// f = p - centre for each lane, and |f|^2 kept from 0.
[[gnu::always_inline]] inline __m256 offsetsFromCentres(const Float *centreX, const Float *centreY,
                                                        const Float *centreZ, const Vec3 &p, __m256 *fx, __m256 *fy,
                                                        __m256 *fz) {
    *fx = _mm256_sub_ps(_mm256_set1_ps(p.x), _mm256_load_ps(centreX));
    *fy = _mm256_sub_ps(_mm256_set1_ps(p.y), _mm256_load_ps(centreY));
    *fz = _mm256_sub_ps(_mm256_set1_ps(p.z), _mm256_load_ps(centreZ));
    __m256 distance2 = _mm256_fmadd_ps(*fx, *fx, _mm256_fmadd_ps(*fy, *fy, _mm256_mul_ps(*fz, *fz)));
    return _mm256_max_ps(distance2, _mm256_set1_ps(1e-12f));
}
#endif

}  // namespace

// Conty Estevez and Kulla 2018, section 4.1: power over squared distance
// times the cosine of the smallest angle theta' = max(0, thetaW - thetaO -
// thetaB) between the direction to p and the cone of normals, as seen from
// anywhere in the box's bounding sphere (sin thetaB = radius / distance);
// zero past the emission spread thetaE; times the best cosine at p's
// surface too when n is not zero. Zero only where no light of the box can
// reach p. All lanes at once, without branches. Forced inline (with
// runningSums) into the loops over nodes, whose nodes' chains of latencies
// then overlap: 1.13x faster than calls (20 lights: 93 against 83 ns a choice).
//
// Every cosine and sine is carried times the distance d, and the two
// products of them times d^2, from f = p - centre: d cos thetaW = w . f,
// d sin thetaW = sqrt(d^2 - (w . f)^2), d cos thetaB = sqrt(d^2 - r^2),
// d sin thetaB = r. Neither d nor 1/d is needed, only 1/d^2: three square
// roots and one division a lane (four and one with a normal), one square
// root fewer than with 1/d (emissive_mesh's 20 lights: 85 against 93 ns a
// choice).
[[gnu::always_inline]] inline void LightBvh::importances(const Node &node, const Vec3 &p, const Vec3 &n,
                                                         Float *out) {
    if (node.byPlanes) {
        planeImportances(node, p, n, out);
        return;
    }
    bool hasNormal = n.x != 0 || n.y != 0 || n.z != 0;
#ifdef RT_BVH_AVX2
    const __m256 zero = _mm256_setzero_ps();
    __m256 fx, fy, fz;
    __m256 distance2 = offsetsFromCentres(node.centreX, node.centreY, node.centreZ, p, &fx, &fy, &fz);
    __m256 radius = _mm256_load_ps(node.radius);
    __m256 radius2 = _mm256_mul_ps(radius, radius);
    // Inside the bounding sphere every direction is possible: theta' = 0
    // and the best cosine at p is 1.
    __m256 inside = _mm256_cmp_ps(distance2, radius2, _CMP_LE_OQ);
    __m256 inverseDistance2 = _mm256_div_ps(_mm256_set1_ps(1), distance2);
    __m256 cosThetaW = _mm256_fmadd_ps(  // times d, as every cosine and sine below
        _mm256_load_ps(node.wX), fx,
        _mm256_fmadd_ps(_mm256_load_ps(node.wY), fy, _mm256_mul_ps(_mm256_load_ps(node.wZ), fz)));
    __m256 sinThetaW = sqrtClamped8(_mm256_fnmadd_ps(cosThetaW, cosThetaW, distance2));
    __m256 cosThetaB = sqrtClamped8(_mm256_sub_ps(distance2, radius2));
    // thetaW < thetaO (p inside the cone of normals) when cos thetaW > cos
    // thetaO, compared as signed squares: then theta' = 0 too.
    __m256 absMask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
    __m256 inCone = _mm256_cmp_ps(_mm256_mul_ps(cosThetaW, _mm256_and_ps(cosThetaW, absMask)),
                                  _mm256_mul_ps(_mm256_load_ps(node.cosThetaOSigned2), distance2), _CMP_GT_OQ);
    __m256 cosThetaO = _mm256_load_ps(node.cosThetaO), sinThetaO = _mm256_load_ps(node.sinThetaO);
    // thetaX = thetaW - thetaO, then cos(max(0, thetaX - thetaB)) times d^2.
    __m256 cosThetaX = _mm256_fmadd_ps(cosThetaW, cosThetaO, _mm256_mul_ps(sinThetaW, sinThetaO));
    __m256 sinThetaX = _mm256_fmsub_ps(sinThetaW, cosThetaO, _mm256_mul_ps(cosThetaW, sinThetaO));
    __m256 cosThetaP = _mm256_fmadd_ps(cosThetaX, cosThetaB, _mm256_mul_ps(sinThetaX, radius));
    __m256 whole = _mm256_or_ps(_mm256_or_ps(inCone, inside), _mm256_cmp_ps(cosThetaX, cosThetaB, _CMP_GT_OQ));
    cosThetaP = _mm256_blendv_ps(cosThetaP, distance2, whole);
    // phi cos / max(d^2, r^2), as a product: 1 / max(d^2, r^2) = min(1 / d^2, 1 / r^2).
    __m256 inverseSpread = _mm256_min_ps(inverseDistance2, _mm256_load_ps(node.inverseRadius2));
    __m256 result = _mm256_mul_ps(_mm256_mul_ps(_mm256_load_ps(node.phi), _mm256_mul_ps(cosThetaP, inverseDistance2)),
                                  inverseSpread);
    __m256 dark = _mm256_cmp_ps(cosThetaP, _mm256_mul_ps(_mm256_load_ps(node.cosThetaE), distance2), _CMP_LE_OQ);
    result = _mm256_blendv_ps(result, zero, dark);
    if (hasNormal) {
        // cos(max(0, thetaI - thetaB)), thetaI from the normal's side facing the box.
        __m256 cosThetaI = _mm256_and_ps(
            _mm256_fmadd_ps(fx, _mm256_set1_ps(n.x),
                            _mm256_fmadd_ps(fy, _mm256_set1_ps(n.y), _mm256_mul_ps(fz, _mm256_set1_ps(n.z)))),
            absMask);
        __m256 sinThetaI = sqrtClamped8(_mm256_fnmadd_ps(cosThetaI, cosThetaI, distance2));
        __m256 cosine = _mm256_fmadd_ps(cosThetaI, cosThetaB, _mm256_mul_ps(sinThetaI, radius));
        cosine = _mm256_blendv_ps(_mm256_mul_ps(cosine, inverseDistance2), _mm256_set1_ps(1),
                                  _mm256_or_ps(inside, _mm256_cmp_ps(cosThetaI, cosThetaB, _CMP_GT_OQ)));
        result = _mm256_mul_ps(result, cosine);
    }
    // max(x, 0) with 0 first: a NaN lane becomes 0.
    _mm256_storeu_ps(out, _mm256_max_ps(result, zero));
#else
    for (int k = 0; k < kWidth; ++k) {
        Vec3 f = p - Vec3(node.centreX[k], node.centreY[k], node.centreZ[k]);
        Float radius = node.radius[k];
        Float distance2 = std::max(lengthSquared(f), Float(1e-12));
        Float radius2 = radius * radius;
        bool inside = distance2 <= radius2;
        Float inverseDistance2 = 1 / distance2;
        Float cosThetaW = dot(Vec3(node.wX[k], node.wY[k], node.wZ[k]), f);
        Float sinThetaW = safeSqrt(distance2 - cosThetaW * cosThetaW);
        Float cosThetaB = safeSqrt(distance2 - radius2);
        bool inCone = cosThetaW * std::abs(cosThetaW) > node.cosThetaOSigned2[k] * distance2;
        Float cosThetaX = cosThetaW * node.cosThetaO[k] + sinThetaW * node.sinThetaO[k];
        Float sinThetaX = sinThetaW * node.cosThetaO[k] - cosThetaW * node.sinThetaO[k];
        Float cosThetaP =
            inCone || inside || cosThetaX > cosThetaB ? distance2 : cosThetaX * cosThetaB + sinThetaX * radius;
        Float inverseSpread = std::min(inverseDistance2, node.inverseRadius2[k]);
        Float result = cosThetaP <= node.cosThetaE[k] * distance2
                           ? 0
                           : node.phi[k] * (cosThetaP * inverseDistance2) * inverseSpread;
        if (hasNormal) {
            Float cosThetaI = std::abs(dot(f, n));
            Float sinThetaI = safeSqrt(distance2 - cosThetaI * cosThetaI);
            Float cosine = inside || cosThetaI > cosThetaB
                               ? 1
                               : (cosThetaI * cosThetaB + sinThetaI * radius) * inverseDistance2;
            result *= cosine;
        }
        out[k] = result > 0 ? result : 0;
    }
#endif
}

// With a single normal w (thetaO = 0) and emission to pi/2 past it, a
// cheaper importance of the same kind, by planes instead of angles: every
// point q of the bounding sphere (centre c, radius r) has w . (p - q) <= w .
// f + r, with f = p - c, so when that is not positive no point of the box
// emits toward p (the exact test for a lone triangle's plane, widened by
// r), and min(1, (w . f + r) / d) stands for the cosine at the light. It
// is positive wherever importances()'s cos(thetaW - thetaB) is (thetaW <
// pi/2 + thetaB gives cos thetaW > -sin thetaB), within r / d of it, and
// the same bound (|n . f| + r) / d stands for the cosine at p. A lane that
// emits every way adds an infinite omniReach: its cosine at the light is
// 1, as importances() has it. One square root and one division a lane
// instead of four and one: emissive_mesh's 20 triangles take 57 ns a
// choice instead of 80, for the same error.
[[gnu::always_inline]] inline void LightBvh::planeImportances(const Node &node, const Vec3 &p, const Vec3 &n,
                                                               Float *out) {
    bool hasNormal = n.x != 0 || n.y != 0 || n.z != 0;
#ifdef RT_BVH_AVX2
    const __m256 zero = _mm256_setzero_ps();
    __m256 fx, fy, fz;
    __m256 distance2 = offsetsFromCentres(node.centreX, node.centreY, node.centreZ, p, &fx, &fy, &fz);
    __m256 distance = _mm256_sqrt_ps(distance2);
    __m256 radius = _mm256_load_ps(node.radius);
    __m256 inverseDistance2 = _mm256_div_ps(_mm256_set1_ps(1), distance2);
    // d cos at the light, and at p (d without a normal): each at most d.
    __m256 reach = _mm256_fmadd_ps(
        _mm256_load_ps(node.wX), fx,
        _mm256_fmadd_ps(_mm256_load_ps(node.wY), fy,
                        _mm256_fmadd_ps(_mm256_load_ps(node.wZ), fz,
                                        _mm256_add_ps(radius, _mm256_load_ps(node.omniReach)))));
    __m256 cosLight = _mm256_min_ps(reach, distance);
    __m256 cosHere = distance;
    if (hasNormal) {
        __m256 absMask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
        __m256 facing = _mm256_and_ps(
            _mm256_fmadd_ps(fx, _mm256_set1_ps(n.x),
                            _mm256_fmadd_ps(fy, _mm256_set1_ps(n.y), _mm256_mul_ps(fz, _mm256_set1_ps(n.z)))),
            absMask);
        cosHere = _mm256_min_ps(_mm256_add_ps(facing, radius), distance);
    }
    __m256 inverseSpread = _mm256_min_ps(inverseDistance2, _mm256_load_ps(node.inverseRadius2));
    __m256 result = _mm256_mul_ps(_mm256_mul_ps(_mm256_load_ps(node.phi), _mm256_mul_ps(cosLight, cosHere)),
                                  _mm256_mul_ps(inverseDistance2, inverseSpread));
    // Not positive (or NaN) where no point of the box faces p: 0.
    result = _mm256_and_ps(result, _mm256_cmp_ps(reach, zero, _CMP_GT_OQ));
    _mm256_storeu_ps(out, _mm256_max_ps(result, zero));
#else
    for (int k = 0; k < kWidth; ++k) {
        Vec3 f = p - Vec3(node.centreX[k], node.centreY[k], node.centreZ[k]);
        Float distance2 = std::max(lengthSquared(f), Float(1e-12));
        Float distance = std::sqrt(distance2);
        Float radius = node.radius[k];
        Float inverseDistance2 = 1 / distance2;
        Float reach = node.wX[k] * f.x + (node.wY[k] * f.y + (node.wZ[k] * f.z + (radius + node.omniReach[k])));
        Float cosLight = std::min(reach, distance);
        Float cosHere = hasNormal ? std::min(std::abs(f.x * n.x + (f.y * n.y + f.z * n.z)) + radius, distance) : distance;
        Float inverseSpread = std::min(inverseDistance2, node.inverseRadius2[k]);
        Float result = (node.phi[k] * (cosLight * cosHere)) * (inverseDistance2 * inverseSpread);
        out[k] = reach > 0 && result > 0 ? result : 0;
    }
#endif
}

// Each lane's importance and the running sums of them, in float and in one
// fixed order, so that sample() and choiceProbability() agree exactly.
[[gnu::always_inline]] inline void LightBvh::runningSums(const Node &node, const Vec3 &p, const Vec3 &n,
                                                         Float *importance, Float *sums) {
    importances(node, p, n, importance);
#ifdef RT_BVH_AVX2
    __m256 x = _mm256_load_ps(importance);
    // Within each half: x + (x one lane up) + (two lanes up).
    x = _mm256_add_ps(x, _mm256_castsi256_ps(_mm256_slli_si256(_mm256_castps_si256(x), 4)));
    x = _mm256_add_ps(x, _mm256_castsi256_ps(_mm256_slli_si256(_mm256_castps_si256(x), 8)));
    // Then the low half's total into the high half.
    __m256 lowTotal = _mm256_permute2f128_ps(_mm256_permute_ps(x, _MM_SHUFFLE(3, 3, 3, 3)),
                                             _mm256_permute_ps(x, _MM_SHUFFLE(3, 3, 3, 3)), 0x08);
    _mm256_store_ps(sums, _mm256_add_ps(x, lowTotal));
#else
    Float sum = 0;
    for (int k = 0; k < kWidth; ++k) sums[k] = sum += importance[k];
#endif
}

// The first lane whose running sum passes target; a lane of importance 0
// never does. Where rounding took target up to the total, the last lane
// that can be chosen.
int LightBvh::chooseLane(const Float *importance, const Float *sums, Float target) {
    uint32_t passed = 0;
#ifdef RT_BVH_AVX2
    passed = uint32_t(_mm256_movemask_ps(_mm256_cmp_ps(_mm256_set1_ps(target), _mm256_load_ps(sums), _CMP_LT_OQ)));
#else
    for (int k = 0; k < kWidth; ++k) passed |= uint32_t(target < sums[k]) << k;
#endif
    if (passed) return countTrailingZeros(passed);
    int lane = kWidth - 1;
    while (!(importance[lane] > 0)) --lane;
    return lane;
}

double LightBvh::choiceProbability(const Node &node, const Vec3 &p, const Vec3 &n, int lane) {
    alignas(32) Float importance[kWidth], sums[kWidth];
    runningSums(node, p, n, importance, sums);
    Float total = sums[kWidth - 1];
    return total > 0 ? double(importance[lane]) / double(total) : 0;
}

double LightBvh::flatImportances(const Vec3 &p, const Vec3 &n, Float *importance, Float *sums) const {
    // The nodes are independent: their long chains of arithmetic overlap.
    for (size_t k = 0; k < nodes_.size(); ++k)
        runningSums(nodes_[k], p, n, importance + k * kWidth, sums + k * kWidth);
    double total = 0;
    for (size_t k = 0; k < nodes_.size(); ++k) total += double(sums[k * kWidth + kWidth - 1]);
    return total;
}

bool LightBvh::sampleFlat(const Vec3 &p, const Vec3 &n, Float uLight, uint32_t *light, Float *pmf) const {
    alignas(32) Float importance[kFlatLights], sums[kFlatLights];
    double total = flatImportances(p, n, importance, sums);
    if (!(total > 0)) return false;
    // The node whose share of the total holds u * total, then the lane in
    // it as sample() picks one. Rounded past the end: the last light that
    // can be chosen.
    double target = double(uLight) * total, before = 0;
    size_t k = 0, last = 0;
    for (; k < nodes_.size(); ++k) {
        double nodeTotal = double(sums[k * kWidth + kWidth - 1]);
        if (nodeTotal > 0) last = k;
        if (target < before + nodeTotal) break;
        before += nodeTotal;
    }
    if (k == nodes_.size()) {
        k = last;
        target = kInfinity;
    }
    int chosen = int(k) * kWidth + chooseLane(importance + k * kWidth, sums + k * kWidth, Float(target - before));
    *light = flatOrder_[size_t(chosen)];
    *pmf = Float(double(importance[chosen]) / total);
    return true;
}

bool LightBvh::sample(const Vec3 &p, const Vec3 &n, Float uLight, uint32_t *light, Float *pmf) const {
    if (single_) {
        // A lone light is taken unweighed (if it cannot reach p it adds
        // nothing anyway), and pmf() agrees.
        *light = 0;
        *pmf = 1;
        return true;
    }
    if (nodes_.empty()) return false;
    if (flat_) return sampleFlat(p, n, uLight, light, pmf);
    // The remapped u runs in double: a deep tree spends many of its bits.
    double u = double(uLight);
    double probability = 1;
    uint32_t i = 0;
    for (;;) {
        const Node &node = nodes_[i];
        // The first cache line of every child node on its way in while this
        // one is weighed: a tree of many lights (100,000 triangles: about
        // 14,000 nodes of 512 bytes) does not fit in the caches, and the
        // chosen child is read at once. 4% off that scene's render (grid100k
        // of make bench); two lines gain as much, four or the whole node
        // lose, by crowding out the reads that are needed.
        for (int lane = 0; lane < kWidth; ++lane)
            if (!(node.child[lane] & kLeaf)) __builtin_prefetch(&nodes_[node.child[lane]], 0, 2);
        alignas(32) Float importance[kWidth], sums[kWidth];
        runningSums(node, p, n, importance, sums);
        Float total = sums[kWidth - 1];
        if (!(total > 0)) return false;
        double target = u * double(total);
        int lane = chooseLane(importance, sums, Float(target));
        double chosen = double(importance[lane]);
        double before = lane > 0 ? double(sums[lane - 1]) : 0.0;
        probability *= chosen / double(total);
        u = std::min(std::max(target - before, 0.0) / chosen, 0x1.fffffffffffffp-1);
        uint32_t child = node.child[lane];
        if (child & kLeaf) {
            *light = child & ~kLeaf;
            *pmf = Float(probability);
            return true;
        }
        i = child;
    }
}

Float LightBvh::pmf(const Vec3 &p, const Vec3 &n, uint32_t light) const {
    if (light >= place_.size()) return 0;
    if (single_) return 1;
    if (flat_) {
        alignas(32) Float importance[kFlatLights], sums[kFlatLights];
        double total = flatImportances(p, n, importance, sums);
        return total > 0 ? Float(double(importance[place_[light]]) / total) : 0;
    }
    // The places from the light up to the root, then their probabilities
    // multiplied from the root down, in sample()'s order.
    uint32_t places[kMaxDepth];
    int count = 0;
    for (uint32_t place = place_[light]; place != kNone; place = nodes_[place / kWidth].parent)
        places[count++] = place;
    double probability = 1;
    while (count > 0) {
        uint32_t place = places[--count];
        probability *= choiceProbability(nodes_[place / kWidth], p, n, int(place % kWidth));
        if (!(probability > 0)) return 0;
    }
    return Float(probability);
}

}  // namespace rt
