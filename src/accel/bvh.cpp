#include "raytracer/accel/bvh.h"

#include <algorithm>
#include <cmath>

namespace rt {

namespace {

constexpr int kBinCount = 16;
constexpr int kMaxLeafSize = 4;
constexpr int kMaxDepth = 56;  // traversal stack holds 64 entries
// SAH costs relative to one primitive test (pbrt-v4 uses 1/8 for a node
// visit against 1 for a primitive; Wald et al. 2007 similar).
constexpr Float kTraversalCost = Float(0.5);

struct BuildPrimitive {
    Aabb bounds;
    Vec3 centroid;
    uint32_t index;
};

class Builder {
public:
    Builder(std::vector<BuildPrimitive> &prims, std::vector<BvhNode> &nodes) : prims_(prims), nodes_(nodes) {}

    // Builds the subtree over prims_[begin, end) and returns its node index.
    uint32_t build(size_t begin, size_t end, int depth) {
        uint32_t nodeIndex = uint32_t(nodes_.size());
        nodes_.emplace_back();
        Aabb bounds, centroidBounds;
        for (size_t i = begin; i < end; ++i) {
            bounds.extend(prims_[i].bounds);
            centroidBounds.extend(prims_[i].centroid);
        }
        size_t count = end - begin;
        int axis = centroidBounds.longestAxis();
        Float extent = centroidBounds.hi[axis] - centroidBounds.lo[axis];

        size_t mid = begin;
        bool makeLeaf = count <= size_t(kMaxLeafSize) || depth >= kMaxDepth;
        if (!makeLeaf && !(extent > 0)) {
            // All centroids coincide: SAH cannot separate them; split the
            // range in half so leaves stay small and the tree shallow.
            mid = begin + count / 2;
        } else if (!makeLeaf) {
            mid = sahSplit(begin, end, bounds, centroidBounds, axis, &makeLeaf);
        }
        if (makeLeaf || mid == begin || mid == end) {
            if (count > 0xFFFF) {  // primitiveCount is 16 bits
                mid = begin + count / 2;
            } else {
                setLeaf(nodeIndex, bounds, begin, count);
                return nodeIndex;
            }
        }
        build(begin, mid, depth + 1);
        uint32_t second = build(mid, end, depth + 1);
        BvhNode &node = nodes_[nodeIndex];
        setBounds(node, bounds);
        node.offset = second;
        node.primitiveCount = 0;
        node.axis = uint8_t(axis);
        return nodeIndex;
    }

private:
    // Binned SAH (Wald 2007): returns the partition point, or sets *leaf when
    // no split is cheaper than testing every primitive.
    size_t sahSplit(size_t begin, size_t end, const Aabb &bounds, const Aabb &centroidBounds, int axis,
                    bool *leaf) {
        struct Bin {
            Aabb bounds;
            size_t count = 0;
        } bins[kBinCount];
        Float lo = centroidBounds.lo[axis];
        Float scale = Float(kBinCount) / (centroidBounds.hi[axis] - lo);
        auto binOf = [&](const BuildPrimitive &p) {
            int b = int((p.centroid[axis] - lo) * scale);
            return std::min(std::max(b, 0), kBinCount - 1);
        };
        for (size_t i = begin; i < end; ++i) {
            Bin &bin = bins[binOf(prims_[i])];
            bin.bounds.extend(prims_[i].bounds);
            ++bin.count;
        }
        // Sweep from the right, then from the left, to cost every split.
        Float rightArea[kBinCount];
        size_t rightCount[kBinCount];
        Aabb acc;
        size_t n = 0;
        for (int i = kBinCount - 1; i > 0; --i) {
            acc.extend(bins[i].bounds);
            n += bins[i].count;
            rightArea[i] = acc.surfaceArea();
            rightCount[i] = n;
        }
        acc = Aabb();
        n = 0;
        Float bestCost = kInfinity;
        int bestSplit = -1;
        for (int i = 0; i < kBinCount - 1; ++i) {
            acc.extend(bins[i].bounds);
            n += bins[i].count;
            if (n == 0 || rightCount[i + 1] == 0) continue;
            Float cost = acc.surfaceArea() * Float(n) + rightArea[i + 1] * Float(rightCount[i + 1]);
            if (cost < bestCost) {
                bestCost = cost;
                bestSplit = i;
            }
        }
        Float area = bounds.surfaceArea();
        Float splitCost = kTraversalCost + (area > 0 ? bestCost / area : 0);
        size_t count = end - begin;
        if (bestSplit < 0 || (count <= 2 * size_t(kMaxLeafSize) && splitCost >= Float(count))) {
            *leaf = true;
            return begin;
        }
        auto it = std::partition(prims_.begin() + long(begin), prims_.begin() + long(end),
                                 [&](const BuildPrimitive &p) { return binOf(p) <= bestSplit; });
        return size_t(it - prims_.begin());
    }

    static void setBounds(BvhNode &node, const Aabb &b) {
        for (int i = 0; i < 3; ++i) {
            // Round outward so a double build never shrinks a box.
            node.lo[i] = float(b.lo[i]);
            node.hi[i] = float(b.hi[i]);
            if (Float(node.lo[i]) > b.lo[i]) node.lo[i] = std::nextafter(node.lo[i], -HUGE_VALF);
            if (Float(node.hi[i]) < b.hi[i]) node.hi[i] = std::nextafter(node.hi[i], HUGE_VALF);
        }
    }

    void setLeaf(uint32_t nodeIndex, const Aabb &bounds, size_t begin, size_t count) {
        BvhNode &node = nodes_[nodeIndex];
        setBounds(node, bounds);
        node.offset = uint32_t(begin);
        node.primitiveCount = uint16_t(count);
        node.axis = 0;
    }

    std::vector<BuildPrimitive> &prims_;
    std::vector<BvhNode> &nodes_;
};

}  // namespace

void Bvh::build(const std::vector<Aabb> &bounds) {
    nodes_.clear();
    order_.clear();
    if (bounds.empty()) return;
    std::vector<BuildPrimitive> prims;
    prims.reserve(bounds.size());
    for (size_t i = 0; i < bounds.size(); ++i) prims.push_back({bounds[i], bounds[i].centroid(), uint32_t(i)});
    nodes_.reserve(2 * bounds.size());
    Builder(prims, nodes_).build(0, prims.size(), 0);
    nodes_.shrink_to_fit();
    order_.reserve(prims.size());
    for (const BuildPrimitive &p : prims) order_.push_back(p.index);
}

}  // namespace rt
