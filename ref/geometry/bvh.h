// Bounding volume hierarchy over the scene's triangles: binned SAH build, flat node array,
// ordered stack traversal for the closest hit, and a separate any-hit (shadow) query.
#pragma once

#include <cstdint>
#include <vector>

#include "ref/geometry/ray.h"
#include "ref/geometry/spawn_ray.h"
#include "ref/scene/scene.h"

namespace bdpm {

// An interior node holding the boxes of both children, so one pass of paired (SIMD) arithmetic tests both;
// nodes()[0] is the root. Double bounds: the scene may sit far from the origin, where float boxes would be
// loose. 112 bytes.
struct BvhNode {
    // childBounds[axis][0] are the two children's lower planes, childBounds[axis][1] their upper planes.
    alignas(16) double childBounds[3][2][2] = {};
    // Per child: a leaf's first primitive (childCount > 0), or a node index (childCount == 0); an interior
    // left child is always the next node.
    uint32_t child[2] = {0, 0};
    uint32_t childCount[2] = {0, 0};

    bool isLeaf(int c) const { return childCount[c] != 0; }
    Bounds3 childBox(int c) const {
        Bounds3 b;
        b.lower = {childBounds[0][0][c], childBounds[1][0][c], childBounds[2][0][c]};
        b.upper = {childBounds[0][1][c], childBounds[1][1][c], childBounds[2][1][c]};
        return b;
    }
};

struct BvhBuildOptions {
    int binCount = 16;
    int maxLeafSize = 4;
    // SAH cost of testing one triangle, relative to testing a node's two child boxes: below 1 where leaves
    // are tested several triangles at once (the wide BVH's blocks of 8).
    double triangleCost = 1.0;
};

class Bvh {
public:
    Bvh() = default;
    Bvh(const std::vector<Triangle>& triangles, const BvhBuildOptions& options = {});

    // Closest hit with t in (0, ray.tMax); ray.originTriangle is skipped. Equal t: the lower input index
    // wins, as in intersectLinear.
    bool intersect(const Ray& ray, Hit& hit) const;
    // True when any triangle is hit with t in (0, ray.tMax); ray.originTriangle is skipped.
    bool occluded(const Ray& ray) const;

    const std::vector<BvhNode>& nodes() const { return nodes_; }
    const std::vector<Triangle>& triangles() const { return triangles_; }
    // Reordered position -> index in the input.
    const std::vector<uint32_t>& originalIndices() const { return originalIndex_; }

private:
    template <int Kz, bool AnyHit>
    bool traverse(const Ray& ray, Hit& hit) const;

    std::vector<BvhNode> nodes_;
    std::vector<Triangle> triangles_;       // reordered copy, leaves index into it
    std::vector<uint32_t> originalIndex_;   // reordered position -> index in the input
    std::vector<uint32_t> reorderedIndex_;  // index in the input -> reordered position
};

// Watertight ray-triangle test (Woop, Benthin, Wald 2013) in double precision, two-sided.
// Returns true and fills t, b1, b2 when the ray hits with 0 < t < tMax.
bool intersectTriangle(const Ray& ray, const Triangle& triangle, double& t, double& b1, double& b2);

// Brute-force references for tests and benchmarks.
bool intersectLinear(const std::vector<Triangle>& triangles, const Ray& ray, Hit& hit);
bool occludedLinear(const std::vector<Triangle>& triangles, const Ray& ray);

// The unit geometric normal of a triangle.
Vec3 geometricNormal(const Triangle& triangle);

}  // namespace bdpm
