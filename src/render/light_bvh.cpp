#include "raytracer/render/light_bvh.h"

#include <algorithm>
#include <array>

namespace rt {

namespace {

Float safeSqrt(Float v) { return std::sqrt(std::max(Float(0), v)); }
Float safeAcos(Float v) { return std::acos(clamp(v, -1, 1)); }

// cos(max(0, a - b)) and sin(max(0, a - b)) from the sines and cosines of
// two angles in [0, pi].
Float cosSubClamped(Float sinA, Float cosA, Float sinB, Float cosB) {
    return cosA > cosB ? 1 : cosA * cosB + sinA * sinB;
}
Float sinSubClamped(Float sinA, Float cosA, Float sinB, Float cosB) {
    return cosA > cosB ? 0 : sinA * cosB - cosA * sinB;
}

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

constexpr int kBuckets = 12;
// Past this depth every split halves the lights, so no path from the root
// needs more than the 64 bits of a trail.
constexpr int kMedianSplitDepth = 40;

}  // namespace

LightBvh::PackedBounds::PackedBounds(const LightBounds &b)
    : centre(b.bounds.centroid()),
      radius(length(b.bounds.diagonal()) / 2),
      w(b.w),
      phi(b.phi),
      cosThetaO(b.cosThetaO),
      sinThetaO(safeSqrt(1 - b.cosThetaO * b.cosThetaO)),
      cosThetaE(b.cosThetaE),
      twoSided(b.twoSided) {}

// Conty Estevez and Kulla 2018, section 4.1: power over squared distance
// times the cosine of the smallest angle theta' = max(0, thetaW - thetaO -
// thetaB) between the direction to p and the cone of normals, as seen from
// anywhere in the box's bounding sphere (sin thetaB = radius / distance);
// zero past the emission spread thetaE; times the best cosine at p's
// surface too when n is not zero. Zero only where no light of the box can
// reach p.
Float LightBvh::PackedBounds::importance(const Vec3 &p, const Vec3 &n) const {
    // Branch-free: the walk down the tree meets every case in turn, and
    // mispredicted branches cost more than computing both sides.
    Vec3 fromCentre = p - centre;
    Float distance2 = std::max(lengthSquared(fromCentre), Float(1e-12));
    // Inside the bounding sphere every direction is possible (cos thetaB = -1).
    bool inside = distance2 <= radius * radius;
    Float inverseDistance = 1 / std::sqrt(distance2);
    Vec3 wi = fromCentre * inverseDistance;
    Float sinThetaB = inside ? 0 : std::min(radius * inverseDistance, Float(1));
    Float cosThetaB = inside ? -1 : std::sqrt(std::max(Float(0), 1 - sinThetaB * sinThetaB));
    Float cosThetaW = dot(w, wi);
    cosThetaW = twoSided ? std::abs(cosThetaW) : cosThetaW;
    Float sinThetaW = std::sqrt(std::max(Float(0), 1 - cosThetaW * cosThetaW));
    Float cosThetaX = cosSubClamped(sinThetaW, cosThetaW, sinThetaO, cosThetaO);
    Float sinThetaX = sinSubClamped(sinThetaW, cosThetaW, sinThetaO, cosThetaO);
    Float cosThetaP = cosSubClamped(sinThetaX, cosThetaX, sinThetaB, cosThetaB);
    Float result = cosThetaP <= cosThetaE ? 0 : phi * cosThetaP / std::max(distance2, radius * radius);
    Float cosThetaI = std::abs(dot(wi, n));
    Float sinThetaI = std::sqrt(std::max(Float(0), 1 - cosThetaI * cosThetaI));
    bool hasNormal = n.x != 0 || n.y != 0 || n.z != 0;
    Float cosine = hasNormal ? cosSubClamped(sinThetaI, cosThetaI, sinThetaB, cosThetaB) : 1;
    return std::max(result * cosine, Float(0));
}

LightBounds unite(const LightBounds &a, const LightBounds &b) {
    if (!(a.phi > 0)) return b;
    if (!(b.phi > 0)) return a;
    LightBounds u;
    u.bounds = a.bounds;
    u.bounds.extend(b.bounds);
    u.phi = a.phi + b.phi;
    u.cosThetaE = std::min(a.cosThetaE, b.cosThetaE);
    u.twoSided = a.twoSided || b.twoSided;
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
    std::vector<uint32_t> ids(lights.size());
    for (size_t i = 0; i < ids.size(); ++i) ids[i] = uint32_t(i);
    trail_.assign(lights.size(), 0);
    nodes_.reserve(2 * lights.size());
    build(lights, ids, 0, ids.size(), 0, 0);
    for (Node &node : nodes_) node.packed = PackedBounds(node.bounds);
}

uint32_t LightBvh::build(const std::vector<LightBounds> &lights, std::vector<uint32_t> &ids, size_t begin, size_t end,
                         uint64_t trail, int depth) {
    depth_ = std::max(depth_, depth);
    const uint32_t nodeIndex = uint32_t(nodes_.size());
    nodes_.emplace_back();
    if (end - begin == 1) {
        nodes_[nodeIndex].bounds = lights[ids[begin]];
        nodes_[nodeIndex].index = ids[begin];
        nodes_[nodeIndex].leaf = true;
        trail_[ids[begin]] = trail;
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
    uint32_t first = build(lights, ids, begin, middle, trail, depth + 1);
    uint32_t second = build(lights, ids, middle, end, trail | (uint64_t(1) << depth), depth + 1);
    nodes_[nodeIndex].index = second;
    nodes_[nodeIndex].bounds = unite(nodes_[first].bounds, nodes_[second].bounds);
    return nodeIndex;
}

bool LightBvh::sample(const Vec3 &p, const Vec3 &n, Float uLight, uint32_t *light, Float *pmf) const {
    if (nodes_.empty()) return false;
    // The remapped u runs in double: a deep tree spends many of its bits.
    double u = double(uLight);
    double probability = 1;
    uint32_t i = 0;
    for (;;) {
        const Node &node = nodes_[i];
        if (node.leaf) {
            // Below the root, the parent's choice already saw its importance;
            // a lone light is taken unweighed (one that cannot reach p adds
            // nothing anyway), and pmf() agrees.
            *light = node.index;
            *pmf = Float(probability);
            return true;
        }
        double first = nodes_[i + 1].packed.importance(p, n);
        double second = nodes_[node.index].packed.importance(p, n);
        if (!(first + second > 0)) return false;
        double pFirst = first / (first + second);
        if (u < pFirst) {
            u = std::min(u / pFirst, 0x1.fffffffffffffp-1);
            probability *= pFirst;
            i = i + 1;
        } else {
            double pSecond = second / (first + second);
            u = std::min((u - pFirst) / pSecond, 0x1.fffffffffffffp-1);
            probability *= pSecond;
            i = node.index;
        }
    }
}

Float LightBvh::pmf(const Vec3 &p, const Vec3 &n, uint32_t light) const {
    if (light >= trail_.size()) return 0;
    uint64_t trail = trail_[light];
    double probability = 1;
    uint32_t i = 0;
    for (;;) {
        const Node &node = nodes_[i];
        if (node.leaf) {
            return Float(probability);
        }
        double first = nodes_[i + 1].packed.importance(p, n);
        double second = nodes_[node.index].packed.importance(p, n);
        if (!(first + second > 0)) return 0;
        bool takeSecond = trail & 1;
        probability *= (takeSecond ? second : first) / (first + second);
        trail >>= 1;
        i = takeSecond ? node.index : i + 1;
    }
}

}  // namespace rt
