// Ray casting without a hierarchy for small scenes: each ray is tested against every triangle, a block of 8
// at a time (triangle_block.h: structure-of-arrays doubles, one AVX-512 register per coordinate). The
// arithmetic is the watertight test's, so the hits are those of the scalar linear scan (intersectLinear) bit
// for bit.
#pragma once

#include <cstdint>
#include <vector>

#include "ref/geometry/ray.h"
#include "ref/geometry/triangle_block.h"
#include "ref/scene/scene.h"

namespace bdpm {

class FlatTriangles {
public:
    FlatTriangles() = default;
    explicit FlatTriangles(const std::vector<Triangle>& triangles);

    // Closest hit with t in (0, ray.tMax); ray.originTriangle is skipped; equal t: the lower index wins.
    bool intersect(const Ray& ray, Hit& hit) const;
    // True when any triangle is hit with t in (0, ray.tMax); ray.originTriangle is skipped.
    bool occluded(const Ray& ray) const;

private:
    template <int Kz, bool AnyHit>
    bool scan(const Ray& ray, Hit& hit) const;

    std::vector<TriangleBlock> blocks_;
};

}  // namespace bdpm
