#include "raytracer/accel/bvh.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>

namespace rt {

namespace {

// Float bounds that contain the Float box even after rounding: one float
// step outward, which also covers the rounding of v0 + e1 and v0 + e2.
void toFloatBox(const Aabb &b, BuildPrimitive *p) {
    for (int a = 0; a < 3; ++a) {
        p->lo[a] = nextFloatDown(float(b.lo[a]));
        p->hi[a] = nextFloatUp(float(b.hi[a]));
    }
}

// Turns the binary tree into eight-wide nodes, depth first, and packs each
// leaf's triangles into packets (or its other primitives' ids into a list).
class Collapser {
public:
    Collapser(std::vector<BinaryNode> &tree, std::vector<BuildPrimitive> &prims,
              const std::vector<TriangleGeometry> &triangles, const std::vector<uint32_t> &triangleIds,
              const std::vector<uint32_t> &otherIds, std::vector<WideNode> *nodes,
              std::vector<TrianglePacket> *packets, std::vector<uint32_t> *otherList)
        : tree_(tree), prims_(prims), triangles_(triangles), triangleIds_(triangleIds), otherIds_(otherIds),
          nodes_(*nodes), packets_(*packets), otherList_(*otherList) {}

    // Splits triangle leaves into the slots a wide node leaves empty. The
    // SAH build stops at leaves of up to kMaxLeafSize triangles because a
    // binary split costs a node visit; in a wide node with room to spare the
    // two halves are siblings and the split costs no visit at all, only
    // tighter boxes: fewer packets tested. A small scene's root then holds
    // a leaf a wall (a Cornell box: 12% faster renders) or a few faces of
    // a lamp (emissive_mesh: 6%); a large mesh's bottom nodes fill up
    // (1.5M triangles: 1-3% more rays a second, 4% more memory, 25% more
    // build time). Run before count() and run().
    void refine() {
        const BinaryNode &root = tree_[0];
        if (isTriangleLeaf(root)) {
            // A scene of a few triangles: the root's one leaf is split first.
            int axis;
            uint32_t first;
            if (bestSplit(root, true, &axis, &first) < leafCost(root.lo, root.hi, root.count, true))
                splitLeaf(0, axis, first);
        }
        if (tree_[0].count == 0) refine(0);
    }

    // The numbers of wide nodes and packets run() will make, so the arrays
    // can be allocated once at their final size.
    void count(size_t *wideNodes, size_t *packets) const {
        *wideNodes = 1 + (tree_[0].count > 0 ? 0 : countInterior(0));
        *packets = 0;
        uint32_t triangleCount = uint32_t(triangles_.size());
        for (const BinaryNode &n : tree_)
            if (n.count > 0 && prims_[n.first].item < triangleCount)
                *packets += (n.count + kPacketWidth - 1) / kPacketWidth;
    }

    // The root is always an interior wide node, even over a single leaf.
    void run() {
        uint32_t root = allocateNode();
        uint32_t children[kBranching];
        int count = 0;
        if (tree_[0].count > 0) {
            children[count++] = 0;
        } else {
            count = gatherChildren(0, children);
        }
        fillNode(root, children, count);
    }

private:
    static float area(const BinaryNode &n) {
        float dx = n.hi[0] - n.lo[0], dy = n.hi[1] - n.lo[1], dz = n.hi[2] - n.lo[2];
        return dx * dy + dy * dz + dz * dx;
    }

    // The up to eight descendants of an interior node that become its wide
    // children: repeatedly open the interior child of largest surface area
    // (Wald et al. 2008; Embree's BVH8 builder does the same).
    int gatherChildren(uint32_t node, uint32_t *children) const {
        int count = 0;
        children[count++] = tree_[node].first;
        children[count++] = tree_[node].first + 1;
        while (count < kBranching) {
            int widest = -1;
            float widestArea = -1;
            for (int i = 0; i < count; ++i) {
                const BinaryNode &c = tree_[children[i]];
                if (c.count == 0 && area(c) > widestArea) {
                    widestArea = area(c);
                    widest = i;
                }
            }
            if (widest < 0) break;
            uint32_t opened = children[widest];
            children[widest] = tree_[opened].first;
            children[count++] = tree_[opened].first + 1;
        }
        return count;
    }

    // One leaf's best split in two: its cost and, with its triangles
    // sorted along that axis, how many go first. Cost is surface area times
    // packets tested plus kLeafVisit for entering a leaf at all. Packets
    // are counted whole, except in a wide node over at most kSmallGroup
    // triangles, where they are counted in quarters: one split at a time
    // cannot see the gain of the next. A room of five walls would never
    // lose its leaf of eight triangles spanning the room, since any half of
    // it still spans most of the room and tests as many packets; counted
    // in quarters, the walls part one by one. Everywhere, that would add
    // 11% of memory to a 1.5M-triangle mesh for no measurable speed.
    static constexpr float kLeafVisit = 0.25f;
    static constexpr uint32_t kSmallGroup = 16;
    static float leafCost(const float *lo, const float *hi, uint32_t count, bool quarterPackets) {
        float dx = hi[0] - lo[0], dy = hi[1] - lo[1], dz = hi[2] - lo[2];
        float packets = quarterPackets ? float(count) / kPacketWidth
                                        : float((count + kPacketWidth - 1) / kPacketWidth);
        return (dx * dy + dy * dz + dz * dx) * (packets + kLeafVisit);
    }
    void sortAlong(const BinaryNode &leaf, int axis) {
        std::sort(prims_.begin() + leaf.first, prims_.begin() + leaf.first + leaf.count,
                  [&](const BuildPrimitive &a, const BuildPrimitive &b) {
                      float ca = a.centroid2(axis), cb = b.centroid2(axis);
                      return ca < cb || (ca == cb && a.item < b.item);
                  });
    }
    float bestSplit(const BinaryNode &leaf, bool quarterPackets, int *bestAxis, uint32_t *bestFirst) {
        float best = HUGE_VALF;
        uint32_t n = leaf.count;
        std::array<float, kMaxLeafSize> rightCost;
        // Along the widest spread of centroids only: three axes found the same
        // splits in a Cornell box and on emissive_mesh, and took a 1.5M-
        // triangle mesh's build from 489 to 592 ms.
        float cLo[3] = {HUGE_VALF, HUGE_VALF, HUGE_VALF}, cHi[3] = {-HUGE_VALF, -HUGE_VALF, -HUGE_VALF};
        for (uint32_t i = leaf.first; i < leaf.first + n; ++i)
            for (int a = 0; a < 3; ++a)
                cLo[a] = std::min(cLo[a], prims_[i].centroid2(a)), cHi[a] = std::max(cHi[a], prims_[i].centroid2(a));
        int widest = 0;
        for (int a = 1; a < 3; ++a)
            if (cHi[a] - cLo[a] > cHi[widest] - cLo[widest]) widest = a;
        const int axis = widest;
        sortAlong(leaf, axis);
        float lo[3] = {HUGE_VALF, HUGE_VALF, HUGE_VALF}, hi[3] = {-HUGE_VALF, -HUGE_VALF, -HUGE_VALF};
        for (uint32_t i = n; i-- > 1;) {
            extendBounds(lo, hi, prims_[leaf.first + i]);
            rightCost[i] = leafCost(lo, hi, n - i, quarterPackets);
        }
        std::fill(lo, lo + 3, HUGE_VALF);
        std::fill(hi, hi + 3, -HUGE_VALF);
        for (uint32_t i = 1; i < n; ++i) {
            extendBounds(lo, hi, prims_[leaf.first + i - 1]);
            float cost = leafCost(lo, hi, i, quarterPackets) + rightCost[i];
            if (cost < best) {
                best = cost;
                *bestAxis = axis;
                *bestFirst = i;
            }
        }
        return best;
    }
    // A leaf refine() may split: two triangles or more, not past the
    // usual leaf size (the leaves of coincident centroids are left whole).
    bool isTriangleLeaf(const BinaryNode &n) const {
        return n.count > 1 && n.count <= uint32_t(kMaxLeafSize) && prims_[n.first].item < uint32_t(triangles_.size());
    }
    // Fills the empty slots of the wide node made from binary node `node`
    // with halves of its leaves, the split that saves most first, as long
    // as one saves anything; then the same below.
    void refine(uint32_t node) {
        uint32_t children[kBranching];
        int count = gatherChildren(node, children);
        // Each leaf's best split, found once: by tree index.
        struct Candidate {
            uint32_t leaf;
            float gain;
            int axis;
            uint32_t first;
        };
        std::array<Candidate, kBranching> candidates;
        int candidateCount = 0;
        // Fewer than kBranching children: all are leaves.
        uint32_t triangles = 0;
        for (int i = 0; i < count; ++i) triangles += isTriangleLeaf(tree_[children[i]]) ? tree_[children[i]].count : 0;
        const bool quarterPackets = count < kBranching && triangles <= kSmallGroup;
        auto consider = [&](uint32_t index) {
            const BinaryNode &c = tree_[index];
            if (!isTriangleLeaf(c)) return;
            Candidate k{index, 0, 0, 0};
            k.gain = leafCost(c.lo, c.hi, c.count, quarterPackets) - bestSplit(c, quarterPackets, &k.axis, &k.first);
            if (k.gain > 0) candidates[size_t(candidateCount++)] = k;
        };
        if (count < kBranching)
            for (int i = 0; i < count; ++i) consider(children[i]);

        while (count < kBranching && candidateCount > 0) {
            int best = 0;
            for (int i = 1; i < candidateCount; ++i)
                if (candidates[size_t(i)].gain > candidates[size_t(best)].gain) best = i;
            Candidate chosen = candidates[size_t(best)];
            candidates[size_t(best)] = candidates[size_t(--candidateCount)];
            splitLeaf(chosen.leaf, chosen.axis, chosen.first);
            count = gatherChildren(node, children);
            if (count < kBranching) {
                uint32_t halves = tree_[chosen.leaf].first;
                consider(halves);
                consider(halves + 1);
            }
        }
        for (int i = 0; i < count; ++i)
            if (tree_[children[i]].count == 0) refine(children[i]);
    }
    // Leaf `index` becomes an interior node over its triangles sorted along
    // axis, split after the first `first`.
    void splitLeaf(uint32_t index, int axis, uint32_t first) {
        BinaryNode leaf = tree_[index];
        sortAlong(leaf, axis);
        BinaryNode halves[2];
        for (int h = 0; h < 2; ++h) {
            BinaryNode &half = halves[h];
            half.first = h == 0 ? leaf.first : leaf.first + first;
            half.count = h == 0 ? first : leaf.count - first;
            for (int a = 0; a < 3; ++a) half.lo[a] = HUGE_VALF, half.hi[a] = -HUGE_VALF;
            for (uint32_t i = half.first; i < half.first + half.count; ++i) extendBounds(half.lo, half.hi, prims_[i]);
        }
        tree_[index].count = 0;
        tree_[index].first = uint32_t(tree_.size());
        tree_.push_back(halves[0]);
        tree_.push_back(halves[1]);
    }

    // Wide nodes below binary node `node` (excluding its own).
    size_t countInterior(uint32_t node) const {
        uint32_t children[kBranching];
        int n = gatherChildren(node, children);
        size_t total = 0;
        for (int i = 0; i < n; ++i)
            if (tree_[children[i]].count == 0) total += 1 + countInterior(children[i]);
        return total;
    }

    uint32_t allocateNode() {
        nodes_.emplace_back();
        WideNode &n = nodes_.back();
        for (int i = 0; i < kBranching; ++i) {
            for (int a = 0; a < 3; ++a) {
                n.bounds[2 * a][i] = HUGE_VALF;
                n.bounds[2 * a + 1][i] = -HUGE_VALF;
            }
            n.child[i] = kEmptyLeaf;
        }
        return uint32_t(nodes_.size() - 1);
    }

    void fillNode(uint32_t wide, const uint32_t *children, int count) {
        for (int i = 0; i < count; ++i) {
            const BinaryNode &c = tree_[children[i]];
            {
                WideNode &n = nodes_[wide];
                for (int a = 0; a < 3; ++a) {
                    n.bounds[2 * a][i] = c.lo[a];
                    n.bounds[2 * a + 1][i] = c.hi[a];
                }
            }
            NodeRef ref = c.count > 0 ? emitLeaf(c) : NodeRef(emitInterior(children[i]));
            nodes_[wide].child[i] = ref;  // nodes_ may have grown: index again
        }
    }

    uint32_t emitInterior(uint32_t node) {
        uint32_t wide = allocateNode();
        uint32_t children[kBranching];
        int count = gatherChildren(node, children);
        fillNode(wide, children, count);
        return wide;
    }

    NodeRef emitLeaf(const BinaryNode &leaf) {
        uint32_t triangleCount = uint32_t(triangles_.size());
        bool other = prims_[leaf.first].item >= triangleCount;
        if (other) {
            uint32_t begin = uint32_t(otherList_.size());
            for (uint32_t i = leaf.first; i < leaf.first + leaf.count; ++i)
                otherList_.push_back(otherIds_[prims_[i].item - triangleCount]);
            return makeLeaf(true, begin, leaf.count);
        }
        uint32_t begin = uint32_t(packets_.size());
        for (uint32_t i = 0; i < leaf.count; i += kPacketWidth) {
            TrianglePacket packet;
            // Unused lanes: zero edges (det = 0) are never hit.
            TriangleGeometry empty{Vec3(0), Vec3(0), Vec3(0)};
            for (int lane = 0; lane < kPacketWidth; ++lane) {
                if (i + uint32_t(lane) < leaf.count) {
                    uint32_t item = prims_[leaf.first + i + uint32_t(lane)].item;
                    packet.set(lane, triangles_[item], triangleIds_[item]);
                } else {
                    packet.set(lane, empty, packet.id[0]);
                }
            }
            packets_.push_back(packet);
        }
        return makeLeaf(false, begin, uint32_t(packets_.size()) - begin);
    }

    std::vector<BinaryNode> &tree_;
    std::vector<BuildPrimitive> &prims_;
    const std::vector<TriangleGeometry> &triangles_;
    const std::vector<uint32_t> &triangleIds_;
    const std::vector<uint32_t> &otherIds_;
    std::vector<WideNode> &nodes_;
    std::vector<TrianglePacket> &packets_;
    std::vector<uint32_t> &otherList_;
};

}  // namespace

void Bvh::build(const std::vector<TriangleGeometry> &triangles, const std::vector<uint32_t> &triangleIds,
                const std::vector<Aabb> &otherBounds, const std::vector<uint32_t> &otherIds) {
    nodes_ = {};
    packets_ = {};
    otherIds_ = {};
    size_t count = triangles.size() + otherBounds.size();
    if (count == 0) return;
    std::vector<BuildPrimitive> prims(count);
    for (size_t i = 0; i < triangles.size(); ++i) {
        toFloatBox(triangles[i].bounds(), &prims[i]);
        prims[i].item = uint32_t(i);
    }
    for (size_t i = 0; i < otherBounds.size(); ++i) {
        BuildPrimitive &p = prims[triangles.size() + i];
        toFloatBox(otherBounds[i], &p);
        p.item = uint32_t(triangles.size() + i);
    }
    std::vector<BinaryNode> tree = buildSahTree(prims, uint32_t(triangles.size()));

    Collapser collapser(tree, prims, triangles, triangleIds, otherIds, &nodes_, &packets_, &otherIds_);
    collapser.refine();
    size_t nodeCount, packetCount;
    collapser.count(&nodeCount, &packetCount);
    nodes_.reserve(nodeCount);
    packets_.reserve(packetCount);
    otherIds_.reserve(otherBounds.size());
    collapser.run();
    assert(nodes_.size() == nodeCount && packets_.size() == packetCount);
}

bool Bvh::coneMissesAll(const double apex[3], const double (*normals)[3], int planes,
                        const std::function<bool(uint32_t id)> &otherMisses) const {
    if (nodes_.empty()) return true;
    NodeRef stack[kStackSize];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
        const WideNode &node = nodes_[stack[--top]];
        for (int c = 0; c < kBranching; ++c) {
            if (node.child[c] == kEmptyLeaf || !(node.bounds[0][c] <= node.bounds[1][c])) continue;
            bool outside = false;
            for (int i = 0; i < planes && !outside; ++i) {
                // The box's corner farthest along the normal.
                double reach = 0;
                for (int a = 0; a < 3; ++a) {
                    double corner = node.bounds[2 * a + (normals[i][a] > 0 ? 1 : 0)][c];
                    reach += normals[i][a] * (corner - apex[a]);
                }
                outside = reach < 0;
            }
            if (outside) continue;
            NodeRef child = node.child[c];
            if (isLeaf(child)) {
                if (!otherMisses || !isOtherLeaf(child)) return false;
                for (uint32_t i = leafBegin(child), end = i + leafCount(child); i < end; ++i)
                    if (!otherMisses(otherIds_[i])) return false;
                continue;
            }
            stack[top++] = node.child[c];
        }
    }
    return true;
}

}  // namespace rt
