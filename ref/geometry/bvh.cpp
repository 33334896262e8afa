// Binned SAH build, ordered stack traversal and the watertight ray-triangle test.
#include "ref/geometry/bvh.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "ref/geometry/watertight.h"

// Watertightness needs a * b - c * d rounded as written, so that a shared edge gives exactly opposite edge
// functions: no FMA contraction, whatever -march or -std=gnu++17 would allow.
#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#elif defined(__GNUC__)
#pragma GCC optimize("fp-contract=off")
#endif

namespace bdpm {
namespace {

using namespace watertight;

constexpr double kUnitRoundoff = std::numeric_limits<double>::epsilon() * 0.5;
// pbrt's gamma(n): bound on the relative error of n chained floating-point operations.
constexpr double gamma(int n) { return n * kUnitRoundoff / (1 - n * kUnitRoundoff); }
// Widening of the slab interval so that rounding of (plane - origin) * (1 / d) never culls a box the ray
// hits, nor one holding a triangle whose t ties with the closest hit so far.
constexpr double kSlabEntryScale = 1 - 2 * gamma(3);
constexpr double kSlabExitScale = 1 + 2 * gamma(3);
constexpr double kInfinity = std::numeric_limits<double>::infinity();
constexpr int kStackSize = 64;
// Deeper ranges are split at the median, so the depth stays below kMedianSplitDepth + 32 <= kStackSize.
constexpr int kMedianSplitDepth = 30;
// SAH cost of testing the two child boxes of an interior node, relative to one triangle test.
constexpr double kTraversalCost = 1.0;

// Two doubles processed together, one per child of a node (GCC/Clang vector extension: SSE2 on x86-64).
typedef double Double2 __attribute__((vector_size(16)));

// Per-ray constants of the slab test and of the watertight test; Kz is the dominant axis of the direction.
struct RayFrame {
    ShearFrame shear;
    Double2 slabOrigin[3];        // origin coordinate, once per child
    Double2 inverseDirection[3];  // +-inf for a zero component: the slab test then sees 0 * inf = NaN
    // Byte offsets in BvhNode::childBounds of the planes each axis enters and leaves by: the upper plane is
    // entered first where the direction is negative.
    size_t enterOffset[3], leaveOffset[3];
};

template <int Kz>
RayFrame makeRayFrame(const Ray& ray) {
    const Vec3& d = ray.direction;
    RayFrame frame;
    frame.shear = makeShearFrame<Kz>(ray);
    for (int axis = 0; axis < 3; ++axis) {
        const double inverse = 1 / d[axis];
        frame.slabOrigin[axis] = Double2{ray.origin[axis], ray.origin[axis]};
        frame.inverseDirection[axis] = Double2{inverse, inverse};
        const size_t upperFirst = std::signbit(d[axis]) ? 1 : 0;
        frame.enterOffset[axis] = (2 * axis + upperFirst) * sizeof(Double2);
        frame.leaveOffset[axis] = (2 * axis + 1 - upperFirst) * sizeof(Double2);
    }
    return frame;
}

Double2 loadPair(const char* pair) {
    Double2 v;
    std::memcpy(&v, pair, sizeof v);
    return v;
}

// Slab test of both children of a node against [0, tLimit]: the distances at which the ray enters their
// boxes, +inf for a box it misses. A ray parallel to a slab and lying on one of its planes gives 0 * inf =
// NaN there; the comparisons keep the accumulated value for NaN, so that slab does not restrict the interval
// (the ray lies in the closed slab).
inline Double2 enterChildren(const BvhNode& node, const RayFrame& r, double tLimit) {
    const char* planes = reinterpret_cast<const char*>(node.childBounds);
    Double2 tNear = {0, 0}, tFar = {kInfinity, kInfinity};
    auto clip = [&](int axis) {
        const Double2 enter =
            (loadPair(planes + r.enterOffset[axis]) - r.slabOrigin[axis]) * r.inverseDirection[axis];
        const Double2 leave =
            (loadPair(planes + r.leaveOffset[axis]) - r.slabOrigin[axis]) * r.inverseDirection[axis];
        tNear = enter > tNear ? enter : tNear;
        tFar = leave < tFar ? leave : tFar;
    };
    clip(0);
    clip(1);
    clip(2);
    const Double2 tEntry = tNear * kSlabEntryScale;
    const Double2 tExit = tFar * kSlabExitScale;
    const Double2 limit = tExit < tLimit ? tExit : Double2{tLimit, tLimit};
    return tEntry <= limit ? tEntry : Double2{kInfinity, kInfinity};
}

template <int Kz, bool AnyHit>
bool scanLinear(const std::vector<Triangle>& triangles, const Ray& ray, Hit& hit) {
    const RayFrame frame = makeRayFrame<Kz>(ray);
    double bestT = ray.tMax;
    bool found = false;
    EdgeFunctions best{}, e{};
    uint32_t bestIndex = kNoTriangle;
    for (uint32_t i = 0; i < triangles.size(); ++i) {
        if (i == ray.originTriangle || !hitTriangle<Kz>(frame.shear, triangles[i], e)) continue;
        // Strictly closer: among equal t the lowest index wins.
        if (e.t < bestT) {
            if constexpr (AnyHit) return true;
            bestT = e.t;
            best = e;
            bestIndex = i;
            found = true;
        }
    }
    if (found) fillHit(best, bestIndex, hit);
    return found;
}

template <bool AnyHit>
bool dispatchLinear(const std::vector<Triangle>& triangles, const Ray& ray, Hit& hit) {
    return withDominantAxis(ray.direction, [&](auto axis) {
        return scanLinear<decltype(axis)::value, AnyHit>(triangles, ray, hit);
    });
}

struct BuildPrimitive {
    Bounds3 bounds;
    Vec3 centroid;
    uint32_t index;
};

struct Bin {
    Bounds3 bounds;
    uint32_t count = 0;
};

class BvhBuilder {
public:
    BvhBuilder(std::vector<BuildPrimitive>& primitives, const BvhBuildOptions& options,
               std::vector<BvhNode>& nodes)
        : primitives_(primitives),
          nodes_(nodes),
          binCount_(std::max(2, options.binCount)),
          maxLeafSize_(static_cast<uint32_t>(std::max(1, options.maxLeafSize))),
          triangleCost_(options.triangleCost),
          bins_(binCount_),
          rightBounds_(binCount_),
          rightCounts_(binCount_) {}

    // A subtree as its parent sees it: its box and either a leaf range or an interior node.
    struct Subtree {
        Bounds3 bounds;
        uint32_t index = 0;  // first primitive of a leaf, or node index
        uint32_t count = 0;  // primitives of a leaf, 0 for an interior node
    };

    // Builds the subtree of primitives [begin, end) depth-first, the left child right after its parent.
    Subtree build(uint32_t begin, uint32_t end, int depth) {
        Subtree subtree;
        Bounds3 centroidBounds;
        for (uint32_t i = begin; i < end; ++i) {
            subtree.bounds.extend(primitives_[i].bounds);
            centroidBounds.extend(primitives_[i].centroid);
        }
        const uint32_t count = end - begin;
        const uint32_t mid =
            count == 1 ? begin : choosePartition(begin, end, depth, subtree.bounds, centroidBounds);
        if (mid == begin) {
            subtree.index = begin;
            subtree.count = count;
            return subtree;
        }
        subtree.index = static_cast<uint32_t>(nodes_.size());
        nodes_.emplace_back();
        const Subtree left = build(begin, mid, depth + 1);
        const Subtree right = build(mid, end, depth + 1);
        setChild(nodes_[subtree.index], 0, left);
        setChild(nodes_[subtree.index], 1, right);
        return subtree;
    }

    static void setChild(BvhNode& node, int c, const Subtree& subtree) {
        for (int axis = 0; axis < 3; ++axis) {
            node.childBounds[axis][0][c] = subtree.bounds.lower[axis];
            node.childBounds[axis][1][c] = subtree.bounds.upper[axis];
        }
        node.child[c] = subtree.index;
        node.childCount[c] = subtree.count;
    }

private:
    // Reorders [begin, end) and returns the split position, or begin for a leaf.
    uint32_t choosePartition(uint32_t begin, uint32_t end, int depth, const Bounds3& bounds,
                             const Bounds3& centroidBounds) {
        const uint32_t count = end - begin;
        const Vec3 extent = centroidBounds.extent();
        const int widestAxis =
            extent.x >= extent.y ? (extent.x >= extent.z ? 0 : 2) : (extent.y >= extent.z ? 1 : 2);
        // Coincident centroids: no plane separates them.
        if (extent[widestAxis] <= 0) return count <= maxLeafSize_ ? begin : begin + count / 2;
        if (depth >= kMedianSplitDepth) return medianSplit(begin, end, widestAxis);

        int bestAxis = -1, bestBin = 0;
        double bestCost = kInfinity;
        const double area = bounds.surfaceArea();
        const double inverseArea = area > 0 ? 1 / area : 0;
        for (int axis = 0; axis < 3; ++axis) {
            if (extent[axis] <= 0) continue;
            const double lower = centroidBounds.lower[axis];
            const double scale = binCount_ / extent[axis];
            std::fill(bins_.begin(), bins_.end(), Bin{});
            for (uint32_t i = begin; i < end; ++i) {
                Bin& bin = bins_[binOf(primitives_[i].centroid[axis], lower, scale)];
                bin.bounds.extend(primitives_[i].bounds);
                ++bin.count;
            }
            // Sweep from the right: bounds and counts of bins [k, binCount).
            Bounds3 rightSweep;
            uint32_t rightCount = 0;
            for (int k = binCount_ - 1; k > 0; --k) {
                rightSweep.extend(bins_[k].bounds);
                rightCount += bins_[k].count;
                rightBounds_[k] = rightSweep;
                rightCounts_[k] = rightCount;
            }
            // Sweep from the left: SAH cost of splitting between bins k-1 and k.
            Bounds3 leftSweep;
            uint32_t leftCount = 0;
            for (int k = 1; k < binCount_; ++k) {
                leftSweep.extend(bins_[k - 1].bounds);
                leftCount += bins_[k - 1].count;
                if (leftCount == 0 || rightCounts_[k] == 0) continue;
                const double cost = kTraversalCost + triangleCost_ *
                                                         (leftCount * leftSweep.surfaceArea() +
                                                          rightCounts_[k] * rightBounds_[k].surfaceArea()) *
                                                         inverseArea;
                if (cost < bestCost) {
                    bestCost = cost;
                    bestAxis = axis;
                    bestBin = k;
                }
            }
        }
        // Leaf when small enough and testing all its triangles is cheaper than splitting.
        if (count <= maxLeafSize_ && triangleCost_ * count <= bestCost) return begin;
        if (bestAxis < 0) return medianSplit(begin, end, widestAxis);
        const double lower = centroidBounds.lower[bestAxis];
        const double scale = binCount_ / extent[bestAxis];
        const auto first = primitives_.begin() + begin;
        const auto split = std::partition(first, primitives_.begin() + end, [&](const BuildPrimitive& p) {
            return binOf(p.centroid[bestAxis], lower, scale) < bestBin;
        });
        return begin + static_cast<uint32_t>(split - first);
    }

    int binOf(double coordinate, double lower, double scale) const {
        return std::min(binCount_ - 1, static_cast<int>((coordinate - lower) * scale));
    }

    uint32_t medianSplit(uint32_t begin, uint32_t end, int axis) {
        const uint32_t mid = begin + (end - begin) / 2;
        std::nth_element(primitives_.begin() + begin, primitives_.begin() + mid, primitives_.begin() + end,
                         [axis](const BuildPrimitive& a, const BuildPrimitive& b) {
                             return a.centroid[axis] < b.centroid[axis];
                         });
        return mid;
    }

    std::vector<BuildPrimitive>& primitives_;
    std::vector<BvhNode>& nodes_;
    const int binCount_;
    const uint32_t maxLeafSize_;
    const double triangleCost_;
    std::vector<Bin> bins_;
    std::vector<Bounds3> rightBounds_;
    std::vector<uint32_t> rightCounts_;
};

}  // namespace

Bvh::Bvh(const std::vector<Triangle>& triangles, const BvhBuildOptions& options) {
    if (triangles.empty()) return;
    std::vector<BuildPrimitive> primitives(triangles.size());
    for (size_t i = 0; i < triangles.size(); ++i) {
        BuildPrimitive& p = primitives[i];
        p.bounds.extend(triangles[i].p0);
        p.bounds.extend(triangles[i].p1);
        p.bounds.extend(triangles[i].p2);
        p.centroid = p.bounds.centre();
        p.index = static_cast<uint32_t>(i);
    }
    nodes_.reserve(triangles.size());
    BvhBuilder builder(primitives, options, nodes_);
    const BvhBuilder::Subtree root = builder.build(0, static_cast<uint32_t>(primitives.size()), 0);
    if (root.count > 0) {
        // The whole scene is one leaf: a single node with it as the left child and an empty right box, which
        // no ray enters (its lower planes are +inf and its upper planes -inf).
        nodes_.emplace_back();
        BvhBuilder::setChild(nodes_[0], 0, root);
        BvhBuilder::setChild(nodes_[0], 1, BvhBuilder::Subtree{});
    }
    nodes_.shrink_to_fit();

    triangles_.resize(triangles.size());
    originalIndex_.resize(triangles.size());
    reorderedIndex_.resize(triangles.size());
    for (size_t k = 0; k < primitives.size(); ++k) {
        triangles_[k] = triangles[primitives[k].index];
        originalIndex_[k] = primitives[k].index;
        reorderedIndex_[primitives[k].index] = static_cast<uint32_t>(k);
    }
}

template <int Kz, bool AnyHit>
bool Bvh::traverse(const Ray& ray, Hit& hit) const {
    // A subtree waiting to be visited: interior node (count 0) or leaf range, with its entry distance.
    struct Pending {
        uint32_t index;
        uint32_t count;
        double tEntry;
    };
    Pending stack[kStackSize];
    int stackSize = 0;

    const RayFrame frame = makeRayFrame<Kz>(ray);
    const BvhNode* nodes = nodes_.data();
    const Triangle* triangles = triangles_.data();
    const uint32_t skipped =
        ray.originTriangle < reorderedIndex_.size() ? reorderedIndex_[ray.originTriangle] : kNoTriangle;
    double bestT = ray.tMax;
    // Input index of the closest hit; 0 before any hit, so a tie at tMax is never accepted.
    uint32_t bestIndex = 0;
    bool found = false;
    EdgeFunctions best{}, e{};

    Pending current{0, 0, 0.0};
    for (;;) {
        if (current.count == 0) {
            const BvhNode& node = nodes[current.index];
            const Double2 tEntry = enterChildren(node, frame, bestT);
            const bool hitLeft = tEntry[0] != kInfinity, hitRight = tEntry[1] != kInfinity;
            if (hitLeft && hitRight) {
                // Visit the nearer child first; the farther one waits with its entry distance.
                if (tEntry[1] < tEntry[0]) {
                    stack[stackSize++] = {node.child[0], node.childCount[0], tEntry[0]};
                    current = {node.child[1], node.childCount[1], tEntry[1]};
                } else {
                    stack[stackSize++] = {node.child[1], node.childCount[1], tEntry[1]};
                    current = {node.child[0], node.childCount[0], tEntry[0]};
                }
                continue;
            }
            if (hitLeft) {
                current = {node.child[0], node.childCount[0], tEntry[0]};
                continue;
            }
            if (hitRight) {
                current = {node.child[1], node.childCount[1], tEntry[1]};
                continue;
            }
        } else {
            const uint32_t end = current.index + current.count;
            for (uint32_t i = current.index; i < end; ++i) {
                if (i == skipped || !hitTriangle<Kz>(frame.shear, triangles[i], e)) continue;
                if constexpr (AnyHit) {
                    if (e.t < bestT) return true;
                } else if (e.t < bestT || (e.t == bestT && originalIndex_[i] < bestIndex)) {
                    // Equal t: the lower input index wins, as in the linear scan.
                    bestT = e.t;
                    bestIndex = originalIndex_[i];
                    best = e;
                    found = true;
                }
            }
        }
        // Resume with the next waiting subtree that starts before the closest hit so far.
        while (stackSize > 0 && stack[stackSize - 1].tEntry > bestT) --stackSize;
        if (stackSize == 0) break;
        current = stack[--stackSize];
    }
    if (found) fillHit(best, bestIndex, hit);
    return found;
}

bool Bvh::intersect(const Ray& ray, Hit& hit) const {
    if (nodes_.empty()) return false;
    return withDominantAxis(ray.direction,
                            [&](auto axis) { return traverse<decltype(axis)::value, false>(ray, hit); });
}

bool Bvh::occluded(const Ray& ray) const {
    if (nodes_.empty()) return false;
    Hit unused;
    return withDominantAxis(ray.direction,
                            [&](auto axis) { return traverse<decltype(axis)::value, true>(ray, unused); });
}

bool intersectTriangle(const Ray& ray, const Triangle& triangle, double& t, double& b1, double& b2) {
    EdgeFunctions e{};
    const bool hit = withDominantAxis(ray.direction, [&](auto axis) {
        constexpr int Kz = decltype(axis)::value;
        return hitTriangle<Kz>(makeShearFrame<Kz>(ray), triangle, e);
    });
    if (!hit || !(e.t < ray.tMax)) return false;
    Hit result;
    fillHit(e, 0, result);
    t = result.t;
    b1 = result.b1;
    b2 = result.b2;
    return true;
}

bool intersectLinear(const std::vector<Triangle>& triangles, const Ray& ray, Hit& hit) {
    return dispatchLinear<false>(triangles, ray, hit);
}

bool occludedLinear(const std::vector<Triangle>& triangles, const Ray& ray) {
    Hit unused;
    return dispatchLinear<true>(triangles, ray, unused);
}

Vec3 geometricNormal(const Triangle& triangle) {
    return normalize(cross(triangle.p1 - triangle.p0, triangle.p2 - triangle.p0));
}

}  // namespace bdpm
