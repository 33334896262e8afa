// Ray casting without a hierarchy for small scenes: each ray is tested against every triangle, kLanes
// triangles at a time, in a structure-of-arrays layout the compiler vectorises (one AVX-512 register of
// doubles per coordinate). The arithmetic is the watertight test's, so the hits are those of the scalar
// linear scan (intersectLinear) bit for bit.
#pragma once

#include <cstdint>
#include <vector>

#include "ref/geometry/ray.h"
#include "ref/scene/scene.h"

namespace bdpm {

class FlatTriangles {
public:
    // Triangles tested together: the SIMD width (8 doubles = 512 bits).
    static constexpr int kLanes = 8;

    FlatTriangles() = default;
    explicit FlatTriangles(const std::vector<Triangle>& triangles);

    // Closest hit with t in (0, ray.tMax); ray.originTriangle is skipped; equal t: the lower index wins.
    bool intersect(const Ray& ray, Hit& hit) const;
    // True when any triangle is hit with t in (0, ray.tMax); ray.originTriangle is skipped.
    bool occluded(const Ray& ray) const;

    size_t triangleCount() const { return triangleCount_; }

private:
    // kLanes triangles: coordinate[vertex][axis][lane]. Padding lanes hold a point triangle (det = 0: never
    // hit).
    struct alignas(64) Block {
        double coordinate[3][3][kLanes];
    };

    template <int Kz, bool AnyHit>
    bool scan(const Ray& ray, Hit& hit) const;

    std::vector<Block> blocks_;
    size_t triangleCount_ = 0;
};

}  // namespace bdpm
