// An 8-wide BVH for large scenes: the binary SAH tree (Bvh, built with leaves of up to 8 triangles)
// collapsed so that each node holds up to 8 children, their boxes in float and structure-of-arrays, so one
// pass of SIMD arithmetic tests all 8 (one AVX register). Boxes are rounded outwards and the slab test's
// rounding is bounded, so traversal never culls a box the ray enters. A leaf is a block of 8 triangles tested
// at once in double by the watertight test (triangle_block.h), so the hits are those of Bvh::intersect bit
// for bit.
#pragma once

#include <cstdint>
#include <vector>

#include "ref/geometry/bvh.h"
#include "ref/geometry/triangle_block.h"

namespace bdpm {

class WideBvh {
public:
    static constexpr int kWidth = 8;

    struct alignas(64) Node {
        // Child boxes: lower[axis][child], upper[axis][child]; an empty slot has lower = +inf, upper = -inf,
        // which every ray misses.
        float lower[3][kWidth];
        float upper[3][kWidth];
        // Per child: a leaf's first triangle block and its block count (count > 0), or a node index
        // (count == 0).
        uint32_t child[kWidth];
        uint32_t count[kWidth];
    };

    // The binary tree for it: leaves of up to 8 triangles (one block; larger ones take several), and a
    // triangle cost of 1/4 of a box test in the SAH, since a block tests 8 at once (measured on a 3 x
    // 10^5-triangle height field: 1/2 gives 0.85, 1/4 1.1, 1/8 1.05 Mrays/s).
    static constexpr BvhBuildOptions kLeafOptions{16, TriangleBlock::kLanes, 0.25};

    WideBvh() = default;
    explicit WideBvh(const Bvh& binary);

    // Same contracts as Bvh::intersect and Bvh::occluded.
    bool intersect(const Ray& ray, Hit& hit) const;
    bool occluded(const Ray& ray) const;

    const std::vector<Node>& nodes() const { return nodes_; }
    const std::vector<TriangleBlock>& blocks() const { return blocks_; }

private:
    template <int Kz, bool AnyHit>
    bool traverse(const Ray& ray, Hit& hit) const;

    std::vector<Node> nodes_;
    std::vector<TriangleBlock> blocks_;  // the leaves' triangles
    uint32_t rootIndex_ = 0;
};

}  // namespace bdpm
