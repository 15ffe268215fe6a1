#include "raytracer/accel/bvh.h"

#include <algorithm>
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
    Collapser(const std::vector<BinaryNode> &tree, const std::vector<BuildPrimitive> &prims,
              const std::vector<TriangleGeometry> &triangles, const std::vector<uint32_t> &triangleIds,
              const std::vector<uint32_t> &otherIds, std::vector<WideNode> *nodes,
              std::vector<TrianglePacket> *packets, std::vector<uint32_t> *otherList)
        : tree_(tree), prims_(prims), triangles_(triangles), triangleIds_(triangleIds), otherIds_(otherIds),
          nodes_(*nodes), packets_(*packets), otherList_(*otherList) {}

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

    const std::vector<BinaryNode> &tree_;
    const std::vector<BuildPrimitive> &prims_;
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
    size_t nodeCount, packetCount;
    collapser.count(&nodeCount, &packetCount);
    nodes_.reserve(nodeCount);
    packets_.reserve(packetCount);
    otherIds_.reserve(otherBounds.size());
    collapser.run();
    assert(nodes_.size() == nodeCount && packets_.size() == packetCount);
}

bool Bvh::coneMissesAll(const double apex[3], const double (*normals)[3], int planes) const {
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
            if (isLeaf(node.child[c])) return false;
            stack[top++] = node.child[c];
        }
    }
    return true;
}

}  // namespace rt
