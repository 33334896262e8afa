// Collapse of the binary tree into 8-wide nodes, and the ordered traversal with a conservative float slab
// test.
#include "ref/geometry/wide_bvh.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>

#ifdef __AVX__
#include <immintrin.h>
#endif

#include "ref/geometry/watertight.h"

namespace bdpm {
namespace {

using namespace watertight;

constexpr float kFloatInfinity = std::numeric_limits<float>::infinity();
constexpr float kFloatRoundoff = std::numeric_limits<float>::epsilon() * 0.5f;
// A slab distance (plane - origin) * (1 / d) carries four float roundings (the subtraction, 1 / d in double
// and its conversion to float, the product): pbrt's gamma(4), doubled as pbrt does for the interval's ends.
constexpr float kSlabGamma = 4 * kFloatRoundoff / (1 - 4 * kFloatRoundoff);
constexpr float kSlabEntryScale = 1 - 2 * kSlabGamma;
constexpr float kSlabExitScale = 1 + 2 * kSlabGamma;
// Each level pushes at most kWidth - 1 subtrees and the binary tree is at most 64 deep.
constexpr int kStackSize = 64 * (WideBvh::kWidth - 1) + 1;

// The float adjacent to f towards -inf / +inf (finite f; inf stays), without the library call.
float floatBelow(float f) {
    if (f == -kFloatInfinity) return f;
    if (f == 0) return -std::numeric_limits<float>::denorm_min();
    uint32_t bits;
    std::memcpy(&bits, &f, sizeof bits);
    bits = f > 0 ? bits - 1 : bits + 1;
    std::memcpy(&f, &bits, sizeof f);
    return f;
}

float floatAbove(float f) {
    if (f == kFloatInfinity) return f;
    if (f == 0) return std::numeric_limits<float>::denorm_min();
    uint32_t bits;
    std::memcpy(&bits, &f, sizeof bits);
    bits = f > 0 ? bits + 1 : bits - 1;
    std::memcpy(&f, &bits, sizeof f);
    return f;
}

// The largest float <= value and the smallest float >= value.
inline float roundDown(double value) {
    const float f = static_cast<float>(value);
    return static_cast<double>(f) > value ? floatBelow(f) : f;
}

inline float roundUp(double value) {
    const float f = static_cast<float>(value);
    return static_cast<double>(f) < value ? floatAbove(f) : f;
}

// A child of the binary tree as the collapse sees it.
struct BinaryChild {
    Bounds3 bounds;
    uint32_t index = 0;  // node or first triangle
    uint32_t count = 0;  // 0 for an interior node
};

class Collapser {
public:
    Collapser(const Bvh& binary, std::vector<WideBvh::Node>& nodes, std::vector<TriangleBlock>& blocks)
        : binary_(binary), nodes_(nodes), blocks_(blocks) {}

    // Builds the wide node that replaces binary node `index` and everything below it; returns its index.
    uint32_t collapse(uint32_t index) {
        // Open the interior child with the largest surface area until kWidth children or only leaves.
        std::vector<BinaryChild> children = childrenOf(index);
        while (static_cast<int>(children.size()) < WideBvh::kWidth) {
            int widest = -1;
            for (int c = 0; c < static_cast<int>(children.size()); ++c)
                if (children[c].count == 0 &&
                    (widest < 0 || children[c].bounds.surfaceArea() > children[widest].bounds.surfaceArea()))
                    widest = c;
            if (widest < 0) break;
            const std::vector<BinaryChild> opened = childrenOf(children[widest].index);
            children.erase(children.begin() + widest);
            children.insert(children.end(), opened.begin(), opened.end());
        }
        const uint32_t wideIndex = static_cast<uint32_t>(nodes_.size());
        nodes_.emplace_back();
        WideBvh::Node node;
        for (int axis = 0; axis < 3; ++axis) {
            std::fill(node.lower[axis], node.lower[axis] + WideBvh::kWidth, kFloatInfinity);
            std::fill(node.upper[axis], node.upper[axis] + WideBvh::kWidth, -kFloatInfinity);
        }
        std::fill(node.child, node.child + WideBvh::kWidth, 0u);
        std::fill(node.count, node.count + WideBvh::kWidth, 0u);
        for (size_t c = 0; c < children.size(); ++c) {
            for (int axis = 0; axis < 3; ++axis) {
                node.lower[axis][c] = roundDown(children[c].bounds.lower[axis]);
                node.upper[axis][c] = roundUp(children[c].bounds.upper[axis]);
            }
            if (children[c].count > 0) {
                // A leaf: its triangles packed into blocks of 8.
                node.child[c] = static_cast<uint32_t>(blocks_.size());
                for (uint32_t first = 0; first < children[c].count; first += TriangleBlock::kLanes) {
                    const uint32_t position = children[c].index + first;
                    blocks_.push_back(packTriangles(
                        binary_.triangles().data() + position, binary_.originalIndices().data() + position,
                        std::min<uint32_t>(TriangleBlock::kLanes, children[c].count - first)));
                }
                node.count[c] = static_cast<uint32_t>(blocks_.size()) - node.child[c];
            } else {
                node.count[c] = 0;
                node.child[c] = collapse(children[c].index);
            }
        }
        nodes_[wideIndex] = node;
        return wideIndex;
    }

private:
    // The non-empty children of a binary node (the root of a one-leaf scene has an empty right box).
    std::vector<BinaryChild> childrenOf(uint32_t index) const {
        std::vector<BinaryChild> children;
        const BvhNode& node = binary_.nodes()[index];
        for (int c = 0; c < 2; ++c) {
            const Bounds3 box = node.childBox(c);
            if (box.lower.x > box.upper.x) continue;
            children.push_back({box, node.child[c], node.childCount[c]});
        }
        return children;
    }

    const Bvh& binary_;
    std::vector<WideBvh::Node>& nodes_;
    std::vector<TriangleBlock>& blocks_;
};

// Per-ray constants of the float slab test.
struct SlabFrame {
    // Origins rounded up (used with lower planes) and down (with upper planes): (plane - origin) then errs
    // towards a larger box.
    float originForEntry[3], originForExit[3];
    float inverseDirection[3];  // +-inf for a zero component: a parallel ray on a plane gives 0 * inf = NaN
    // Byte offsets in Node of the planes each axis enters and leaves by: upper first where d < 0.
    size_t enterOffset[3], leaveOffset[3];
};

inline SlabFrame makeSlabFrame(const Ray& ray) {
    SlabFrame frame;
    for (int axis = 0; axis < 3; ++axis) {
        const double d = ray.direction[axis];
        frame.inverseDirection[axis] = static_cast<float>(1 / d);
        const bool upperFirst = std::signbit(d);
        const float up = roundUp(ray.origin[axis]), down = roundDown(ray.origin[axis]);
        frame.originForEntry[axis] = upperFirst ? down : up;
        frame.originForExit[axis] = upperFirst ? up : down;
        const size_t lower = offsetof(WideBvh::Node, lower) + axis * WideBvh::kWidth * sizeof(float);
        const size_t upper = offsetof(WideBvh::Node, upper) + axis * WideBvh::kWidth * sizeof(float);
        frame.enterOffset[axis] = upperFirst ? upper : lower;
        frame.leaveOffset[axis] = upperFirst ? lower : upper;
    }
    return frame;
}

// Eight floats processed together, one per child of a node (GCC/Clang vector extension: one AVX register,
// or two SSE registers without AVX).
typedef float Float8 __attribute__((vector_size(32)));
typedef int32_t Int8 __attribute__((vector_size(32)));

// Through an output parameter: returning a 32-byte vector by value changes the ABI without AVX (-Wpsabi).
inline void loadChildren(const char* planes, Float8& v) { std::memcpy(&v, planes, sizeof v); }

// Entry distances of all children whose box the ray enters within [0, tLimit], as a bit mask; a NaN slab
// (ray parallel to it, on one of its planes) does not restrict the interval, as in the binary BVH.
inline uint32_t enterChildren(const WideBvh::Node& node, const SlabFrame& r, float tLimit, Float8& tEntry) {
    const char* base = reinterpret_cast<const char*>(&node);
    Float8 tNear = Float8{} + 0.0f, tFar = Float8{} + kFloatInfinity;
    for (int axis = 0; axis < 3; ++axis) {
        Float8 enterPlanes, leavePlanes;
        loadChildren(base + r.enterOffset[axis], enterPlanes);
        loadChildren(base + r.leaveOffset[axis], leavePlanes);
        const Float8 enter = (enterPlanes - r.originForEntry[axis]) * r.inverseDirection[axis];
        const Float8 leave = (leavePlanes - r.originForExit[axis]) * r.inverseDirection[axis];
        tNear = enter > tNear ? enter : tNear;
        tFar = leave < tFar ? leave : tFar;
    }
    tEntry = tNear * kSlabEntryScale;
    const Float8 exit = tFar * kSlabExitScale;
    const Float8 limit = exit < tLimit ? exit : Float8{} + tLimit;
    const Int8 entered = tEntry <= limit;
#ifdef __AVX__
    return static_cast<uint32_t>(_mm256_movemask_ps(reinterpret_cast<__m256>(entered)));
#else
    uint32_t mask = 0;
    for (int c = 0; c < WideBvh::kWidth; ++c) mask |= static_cast<uint32_t>(entered[c] & 1) << c;
    return mask;
#endif
}

}  // namespace

WideBvh::WideBvh(const Bvh& binary) {
    if (binary.nodes().empty()) return;
    Collapser collapser(binary, nodes_, blocks_);
    rootIndex_ = collapser.collapse(0);
    nodes_.shrink_to_fit();
}

template <int Kz, bool AnyHit>
bool WideBvh::traverse(const Ray& ray, Hit& hit) const {
    // A subtree waiting to be visited, with the distance at which the ray enters its box.
    struct Pending {
        uint32_t index;
        uint32_t count;
        float tEntry;
    };
    Pending stack[kStackSize];
    int stackSize = 0;

    const SlabFrame slabs = makeSlabFrame(ray);
    const simd::BlockRay<Kz> blockRay(ray);
    double bestT = ray.tMax;
    float boxLimit = roundUp(bestT);  // bestT rounded up: boxes entered up to the closest hit so far
    int64_t bestIndex = 0;  // input index of the closest hit; 0 before any, so a tie at tMax never wins
    bool found = false;
    EdgeFunctions best{};

    Pending current{rootIndex_, 0, 0.0f};
    for (;;) {
        if (current.count == 0) {
            const Node& node = nodes_[current.index];
            Float8 tEntry;
            uint32_t mask = enterChildren(node, slabs, boxLimit, tEntry);
            if (mask != 0) {
                // Hit children sorted near to far; the nearest is visited next, the others wait.
                Pending hits[kWidth];
                int hitCount = 0;
                for (; mask != 0; mask &= mask - 1) {
                    const int c = __builtin_ctz(mask);
                    const Pending entry{node.child[c], node.count[c], tEntry[c]};
                    int slot = hitCount++;
                    while (slot > 0 && hits[slot - 1].tEntry > entry.tEntry) {
                        hits[slot] = hits[slot - 1];
                        --slot;
                    }
                    hits[slot] = entry;
                }
                for (int k = hitCount - 1; k > 0; --k) stack[stackSize++] = hits[k];
                current = hits[0];
                continue;
            }
        } else {
            // A leaf: each block's lanes at once; the few lanes that hit closer update the best one by one.
            for (uint32_t b = current.index; b < current.index + current.count; ++b) {
                for (int first = 0; first < TriangleBlock::kLanes; first += simd::kVectorLanes) {
                    simd::DoubleV t, v, w, det;
                    simd::IntV index;
                    const simd::IntV hits =
                        simd::testLanes<Kz>(blocks_[b], first, blockRay, t, v, w, det, index) &
                        ((t < bestT) | ((t == bestT) & (index < bestIndex)));
                    if (!simd::anyLane(hits)) continue;
                    if constexpr (AnyHit) return true;
                    for (int lane = 0; lane < simd::kVectorLanes; ++lane) {
                        // Equal t: the lower input index wins, as in the linear scan.
                        if (!hits[lane] ||
                            !(t[lane] < bestT || (t[lane] == bestT && index[lane] < bestIndex)))
                            continue;
                        bestT = t[lane];
                        bestIndex = index[lane];
                        best = EdgeFunctions{0, v[lane], w[lane], det[lane], t[lane]};
                    }
                    boxLimit = roundUp(bestT);
                    found = true;
                }
            }
        }
        // Resume with the next waiting subtree that starts before the closest hit so far.
        while (stackSize > 0 && static_cast<double>(stack[stackSize - 1].tEntry) > bestT) --stackSize;
        if (stackSize == 0) break;
        current = stack[--stackSize];
    }
    if (found) fillHit(best, static_cast<uint32_t>(bestIndex), hit);
    return found;
}

bool WideBvh::intersect(const Ray& ray, Hit& hit) const {
    if (nodes_.empty()) return false;
    return withDominantAxis(ray.direction,
                            [&](auto axis) { return traverse<decltype(axis)::value, false>(ray, hit); });
}

bool WideBvh::occluded(const Ray& ray) const {
    if (nodes_.empty()) return false;
    Hit unused;
    return withDominantAxis(ray.direction,
                            [&](auto axis) { return traverse<decltype(axis)::value, true>(ray, unused); });
}

}  // namespace bdpm
