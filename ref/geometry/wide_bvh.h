// An 8-wide BVH for large scenes: the binary SAH tree (Bvh) collapsed so that each node holds up to 8
// children, their boxes in float and structure-of-arrays, so one pass of SIMD arithmetic tests all 8 (one
// AVX register). Boxes are rounded outwards and the slab test's rounding is bounded, so traversal never
// culls a box the ray enters; leaf triangles are tested in double by the watertight test, so the hits are
// those of Bvh::intersect bit for bit.
#pragma once

#include <cstdint>
#include <vector>

#include "ref/geometry/bvh.h"

namespace bdpm {

class WideBvh {
public:
    static constexpr int kWidth = 8;

    struct alignas(64) Node {
        // Child boxes: lower[axis][child], upper[axis][child]; an empty slot has lower = +inf, upper = -inf,
        // which every ray misses.
        float lower[3][kWidth];
        float upper[3][kWidth];
        // Per child: a leaf's first triangle (count > 0) or a node index (count == 0).
        uint32_t child[kWidth];
        uint32_t count[kWidth];
    };

    WideBvh() = default;
    explicit WideBvh(const Bvh& binary);

    // Same contracts as Bvh::intersect and Bvh::occluded.
    bool intersect(const Ray& ray, Hit& hit) const;
    bool occluded(const Ray& ray) const;

    const std::vector<Node>& nodes() const { return nodes_; }

private:
    template <int Kz, bool AnyHit>
    bool traverse(const Ray& ray, Hit& hit) const;

    std::vector<Node> nodes_;
    std::vector<Triangle> triangles_;       // in leaf order
    std::vector<uint32_t> originalIndex_;   // leaf order -> input index
    std::vector<uint32_t> reorderedIndex_;  // input index -> leaf order
    uint32_t rootIndex_ = 0;
};

}  // namespace bdpm
