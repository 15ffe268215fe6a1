#include "raytracer/accel/sah_builder.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <thread>

#ifdef __SSE4_1__
#include <smmintrin.h>
#elif defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace rt {

namespace {

constexpr int kBinCount = 32;
// SAH costs in units of one packet test (four triangles at once). A node
// visit counted as two packet tests makes every range of up to
// kMaxLeafSize primitives a leaf, which measured best (tests/bench): the
// wide traversal pays for a node more than its binary SAH cost says.
constexpr float kTraversalCost = 2.0f;
constexpr float kIntersectionCost = 1.0f;
// Past this depth splits are object medians, which bounds the depth.
constexpr int kMedianSplitDepth = 48;
// Subtrees at least this big, this near the root, get a thread of their own.
constexpr size_t kParallelMinPrimitives = 32 * 1024;
constexpr int kParallelMaxDepth = 3;

// Triangles are tested four at a time, so SAH counts them in blocks of four.
inline float blocks(uint32_t n) { return float((n + 3) >> 2); }

// A box of four floats (the fourth unused), SSE when available.
struct Box4 {
#ifdef __SSE2__
    __m128 lo = _mm_set1_ps(HUGE_VALF), hi = _mm_set1_ps(-HUGE_VALF);
    void extend(const Box4 &b) { lo = _mm_min_ps(lo, b.lo); hi = _mm_max_ps(hi, b.hi); }
    void extend(__m128 p) { lo = _mm_min_ps(lo, p); hi = _mm_max_ps(hi, p); }
    void extend(__m128 l, __m128 h) { lo = _mm_min_ps(lo, l); hi = _mm_max_ps(hi, h); }
    float lower(int a) const { alignas(16) float v[4]; _mm_store_ps(v, lo); return v[a]; }
    float upper(int a) const { alignas(16) float v[4]; _mm_store_ps(v, hi); return v[a]; }
#else
    float l[3] = {HUGE_VALF, HUGE_VALF, HUGE_VALF}, h[3] = {-HUGE_VALF, -HUGE_VALF, -HUGE_VALF};
    void extend(const Box4 &b) {
        for (int a = 0; a < 3; ++a) { l[a] = std::min(l[a], b.l[a]); h[a] = std::max(h[a], b.h[a]); }
    }
    float lower(int a) const { return l[a]; }
    float upper(int a) const { return h[a]; }
#endif
#ifdef __SSE2__
    // 2 (dx dy + dy dz + dz dx) in registers: the sweeps of findSplit call
    // this ~190 times per node.
    float area() const {
        __m128 d = _mm_sub_ps(hi, lo);
        if (!(_mm_cvtss_f32(d) >= 0)) return 0;  // empty (lo = +inf, hi = -inf)
        __m128 products = _mm_mul_ps(d, _mm_shuffle_ps(d, d, _MM_SHUFFLE(3, 0, 2, 1)));  // dx dy, dy dz, dz dx
        __m128 sum = _mm_add_ss(_mm_add_ss(products, _mm_shuffle_ps(products, products, 1)),
                                _mm_movehl_ps(products, products));
        return 2 * _mm_cvtss_f32(sum);
    }
#else
    float area() const {
        float dx = upper(0) - lower(0), dy = upper(1) - lower(1), dz = upper(2) - lower(2);
        if (!(dx >= 0)) return 0;
        return 2 * (dx * dy + dy * dz + dz * dx);
    }
#endif
};

#ifdef __SSE2__
inline __m128 loadLo(const BuildPrimitive &p) { return _mm_load_ps(p.lo); }
inline __m128 loadHi(const BuildPrimitive &p) { return _mm_load_ps(p.hi); }
// Twice the centroid: binning only needs it up to a common scale.
inline __m128 centroid2(const BuildPrimitive &p) { return _mm_add_ps(loadLo(p), loadHi(p)); }
inline void extendBox(Box4 &b, const BuildPrimitive &p) { b.extend(loadLo(p), loadHi(p)); }
inline void extendCentroid(Box4 &b, const BuildPrimitive &p) { b.extend(centroid2(p)); }
inline float centroidAxis(const BuildPrimitive &p, int axis) { return p.centroid2(axis); }
#else
inline void extendBox(Box4 &b, const BuildPrimitive &p) { extendBounds(b.l, b.h, p); }
inline float centroidAxis(const BuildPrimitive &p, int axis) { return p.centroid2(axis); }
inline void extendCentroid(Box4 &b, const BuildPrimitive &p) {
    for (int a = 0; a < 3; ++a) {
        float c = centroidAxis(p, a);
        b.l[a] = std::min(b.l[a], c);
        b.h[a] = std::max(b.h[a], c);
    }
}
#endif

// Maps a (doubled) centroid coordinate to its bin along one axis.
struct BinMapping {
    float lo[4] = {}, scale[4] = {};  // the fourth lane unused
    explicit BinMapping(const Box4 &centroids) {
        for (int a = 0; a < 3; ++a) {
            lo[a] = centroids.lower(a);
            float extent = centroids.upper(a) - lo[a];
            // Just under kBinCount so the largest centroid lands in the last bin.
            scale[a] = extent > 0 ? float(kBinCount) * 0.99999f / extent : 0.0f;
        }
    }
    int bin(float c, int axis) const {
        int b = int((c - lo[axis]) * scale[axis]);
        return std::min(std::max(b, 0), kBinCount - 1);
    }
};

struct Bins {
    Box4 box[3][kBinCount];
    uint32_t count[3][kBinCount] = {};

    void add(const BuildPrimitive &p, const BinMapping &m) {
#ifdef __SSE4_1__
        // The three bins at once, with the same arithmetic as BinMapping::bin.
        __m128i b = _mm_cvttps_epi32(_mm_mul_ps(_mm_sub_ps(centroid2(p), _mm_loadu_ps(m.lo)), _mm_loadu_ps(m.scale)));
        b = _mm_min_epi32(_mm_max_epi32(b, _mm_setzero_si128()), _mm_set1_epi32(kBinCount - 1));
        int bins[3] = {_mm_cvtsi128_si32(b), _mm_extract_epi32(b, 1), _mm_extract_epi32(b, 2)};
#else
        int bins[3] = {m.bin(centroidAxis(p, 0), 0), m.bin(centroidAxis(p, 1), 1), m.bin(centroidAxis(p, 2), 2)};
#endif
        for (int a = 0; a < 3; ++a) {
            extendBox(box[a][bins[a]], p);
            ++count[a][bins[a]];
        }
    }
    static Bins of(const std::vector<BuildPrimitive> &prims, size_t begin, size_t end, const BinMapping &m) {
        Bins bins;
        for (size_t i = begin; i < end; ++i) bins.add(prims[i], m);
        return bins;
    }
    void merge(const Bins &o) {
        for (int a = 0; a < 3; ++a)
            for (int b = 0; b < kBinCount; ++b) {
                box[a][b].extend(o.box[a][b]);
                count[a][b] += o.count[a][b];
            }
    }
};

struct Split {
    int axis = -1;
    int bin = -1;  // primitives in bins <= bin go left
    float cost = HUGE_VALF;
};

class SahBuilder {
public:
    SahBuilder(std::vector<BuildPrimitive> &prims, std::vector<BinaryNode> &nodes, uint32_t firstOtherItem)
        : prims_(prims), nodes_(nodes), firstOther_(firstOtherItem) {}

    void buildRoot() {
        Box4 bounds, centroids;
        for (const BuildPrimitive &p : prims_) {
            extendBox(bounds, p);
            extendCentroid(centroids, p);
        }
        nodeCount_ = 1;
        build(0, 0, prims_.size(), bounds, centroids, 0);
        nodes_.resize(nodeCount_.load());
    }

private:
    void build(uint32_t node, size_t begin, size_t end, const Box4 &bounds, const Box4 &centroids, int depth) {
        uint32_t count = uint32_t(end - begin);
        // Spheres and cylinders are tested one by one, each costing more
        // than a packet of four triangles, while a box more in a wide node
        // costs next to nothing: each gets a leaf of its own. (Sharing a leaf,
        // every ray that entered the leaf's box tested all of them; on
        // mirror_image, two spheres and a cylinder in one leaf.)
        const bool onlyTriangles = !hasOthers(begin, end);
        float leafCost = blocks(count) * kIntersectionCost;
        // No split costs less than one node visit: no need to look for one.
        if (onlyTriangles && count <= uint32_t(kMaxLeafSize) && leafCost <= kTraversalCost) {
            makeLeaf(node, begin, end, bounds, depth);
            return;
        }
        Split split;
        bool median = depth >= kMedianSplitDepth;
        if (!median && count > 1) split = findSplit(begin, end, centroids);
        float area = bounds.area();
        float splitCost = kTraversalCost + (area > 0 ? split.cost / area : 0) * kIntersectionCost;
        if (count <= 1 ||
            (onlyTriangles && count <= uint32_t(kMaxLeafSize) && (split.axis < 0 || leafCost <= splitCost))) {
            makeLeaf(node, begin, end, bounds, depth);
            return;
        }
        size_t mid;
        Box4 leftBounds, leftCentroids, rightBounds, rightCentroids;
        if (split.axis >= 0) {
            mid = partition(begin, end, split, BinMapping(centroids), &leftBounds, &leftCentroids, &rightBounds,
                            &rightCentroids);
        } else {
            mid = medianSplit(begin, end, centroids);
            boundsOf(begin, mid, &leftBounds, &leftCentroids);
            boundsOf(mid, end, &rightBounds, &rightCentroids);
        }
        if (mid == begin || mid == end) {  // cannot happen, but never recurse forever
            mid = begin + count / 2;
            leftBounds = leftCentroids = rightBounds = rightCentroids = Box4();
            boundsOf(begin, mid, &leftBounds, &leftCentroids);
            boundsOf(mid, end, &rightBounds, &rightCentroids);
        }
        uint32_t children = nodeCount_.fetch_add(2);
        setInterior(node, bounds, children);
        if (count >= kParallelMinPrimitives && depth < kParallelMaxDepth) {
            std::thread left([&] { build(children, begin, mid, leftBounds, leftCentroids, depth + 1); });
            build(children + 1, mid, end, rightBounds, rightCentroids, depth + 1);
            left.join();
        } else {
            build(children, begin, mid, leftBounds, leftCentroids, depth + 1);
            build(children + 1, mid, end, rightBounds, rightCentroids, depth + 1);
        }
    }

    // The cheapest binned SAH split over all three axes; axis < 0 when the
    // centroids coincide.
    Split findSplit(size_t begin, size_t end, const Box4 &centroids) const {
        BinMapping mapping(centroids);
        Bins bins;
        size_t count = end - begin;
        if (count >= kParallelMinPrimitives * 4) {
            // Big nodes near the root: bin the two halves on two threads.
            size_t mid = begin + count / 2;
            Bins other;
            std::thread helper([&] {
                other = Bins::of(prims_, mid, end, mapping);
            });
            bins = Bins::of(prims_, begin, mid, mapping);
            helper.join();
            bins.merge(other);
        } else {
            bins = Bins::of(prims_, begin, end, mapping);
        }
        Split best;
        for (int a = 0; a < 3; ++a) {
            if (!(mapping.scale[a] > 0)) continue;
            float rightArea[kBinCount];
            uint32_t rightCount[kBinCount];
            Box4 acc;
            uint32_t n = 0;
            for (int b = kBinCount - 1; b > 0; --b) {
                acc.extend(bins.box[a][b]);
                n += bins.count[a][b];
                rightArea[b] = acc.area();
                rightCount[b] = n;
            }
            acc = Box4();
            n = 0;
            for (int b = 0; b < kBinCount - 1; ++b) {
                acc.extend(bins.box[a][b]);
                n += bins.count[a][b];
                if (n == 0 || rightCount[b + 1] == 0) continue;
                float cost = acc.area() * blocks(n) + rightArea[b + 1] * blocks(rightCount[b + 1]);
                if (cost < best.cost) {
                    best.cost = cost;
                    best.axis = a;
                    best.bin = b;
                }
            }
        }
        return best;
    }

    // Hoare partition by the split's bin, collecting both sides' boxes and
    // centroid boxes on the way.
    size_t partition(size_t begin, size_t end, const Split &split, const BinMapping &mapping, Box4 *lb, Box4 *lc,
                     Box4 *rb, Box4 *rc) {
        auto isLeft = [&](const BuildPrimitive &p) {
            return mapping.bin(centroidAxis(p, split.axis), split.axis) <= split.bin;
        };
        size_t i = begin, j = end;
        for (;;) {
            while (i < j && isLeft(prims_[i])) {
                extendBox(*lb, prims_[i]);
                extendCentroid(*lc, prims_[i]);
                ++i;
            }
            while (i < j && !isLeft(prims_[j - 1])) {
                extendBox(*rb, prims_[j - 1]);
                extendCentroid(*rc, prims_[j - 1]);
                --j;
            }
            if (i >= j) break;
            std::swap(prims_[i], prims_[j - 1]);
        }
        return i;
    }

    // Object median along the widest centroid axis (or the middle of the
    // range when the centroids coincide).
    size_t medianSplit(size_t begin, size_t end, const Box4 &centroids) {
        size_t mid = begin + (end - begin) / 2;
        int axis = 0;
        float widest = 0;
        for (int a = 0; a < 3; ++a) {
            float extent = centroids.upper(a) - centroids.lower(a);
            if (extent > widest) { widest = extent; axis = a; }
        }
        if (widest > 0) {
            std::nth_element(prims_.begin() + long(begin), prims_.begin() + long(mid), prims_.begin() + long(end),
                             [axis](const BuildPrimitive &a, const BuildPrimitive &b) {
                                 return centroidAxis(a, axis) < centroidAxis(b, axis);
                             });
        }
        return mid;
    }

    // Whether the range holds any primitive that is not a triangle.
    bool hasOthers(size_t begin, size_t end) const {
        if (firstOther_ >= prims_.size()) return false;  // triangles only: nothing to look for
        for (size_t i = begin; i < end; ++i)
            if (prims_[i].item >= firstOther_) return true;
        return false;
    }

    void boundsOf(size_t begin, size_t end, Box4 *bounds, Box4 *centroids) const {
        for (size_t i = begin; i < end; ++i) {
            extendBox(*bounds, prims_[i]);
            extendCentroid(*centroids, prims_[i]);
        }
    }

    void makeLeaf(uint32_t node, size_t begin, size_t end, const Box4 &bounds, int depth) {
        // A leaf holds one kind of primitive: triangles (tested in packets)
        // or others (tested one by one). A mixed range becomes two leaves.
        auto first = prims_.begin() + long(begin), last = prims_.begin() + long(end);
        auto mid = std::partition(first, last, [&](const BuildPrimitive &p) { return p.item < firstOther_; });
        if (mid == first || mid == last) {
            setLeaf(node, bounds, begin, end);
            return;
        }
        size_t split = size_t(mid - prims_.begin());
        Box4 lb, lc, rb, rc;
        boundsOf(begin, split, &lb, &lc);
        boundsOf(split, end, &rb, &rc);
        uint32_t children = nodeCount_.fetch_add(2);
        setInterior(node, bounds, children);
        setLeaf(children, lb, begin, split);
        setLeaf(children + 1, rb, split, end);
        (void)depth;
    }

    void setBounds(BinaryNode &n, const Box4 &b) {
        for (int a = 0; a < 3; ++a) {
            n.lo[a] = b.lower(a);
            n.hi[a] = b.upper(a);
        }
    }
    void setInterior(uint32_t node, const Box4 &bounds, uint32_t children) {
        BinaryNode &n = nodes_[node];
        setBounds(n, bounds);
        n.first = children;
        n.count = 0;
    }
    void setLeaf(uint32_t node, const Box4 &bounds, size_t begin, size_t end) {
        BinaryNode &n = nodes_[node];
        setBounds(n, bounds);
        n.first = uint32_t(begin);
        n.count = uint32_t(end - begin);
    }

    std::vector<BuildPrimitive> &prims_;
    std::vector<BinaryNode> &nodes_;
    uint32_t firstOther_;
    std::atomic<uint32_t> nodeCount_{0};
};

}  // namespace

std::vector<BinaryNode> buildSahTree(std::vector<BuildPrimitive> &prims, uint32_t firstOtherItem) {
    std::vector<BinaryNode> nodes;
    if (prims.empty()) return nodes;
    // A binary tree over n leaves of >= 1 primitive has at most 2n - 1 nodes.
    nodes.resize(2 * prims.size());
    SahBuilder(prims, nodes, firstOtherItem).buildRoot();
    return nodes;
}

}  // namespace rt
