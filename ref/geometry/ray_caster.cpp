#include "ref/geometry/ray_caster.h"

#include <algorithm>

namespace bdpm {

namespace {
// 8 double lanes: the flat scan's blocks fill an AVX-512 register; with narrower ones it loses.
constexpr bool kWideLanes = simd::kVectorLanes >= 8;
}  // namespace

RayCasterKind RayCaster::automaticClosestHitKind(size_t triangleCount) {
    if (!kWideLanes)
        return triangleCount <= kNarrowBinaryLimit ? RayCasterKind::BinaryBvh : RayCasterKind::WideBvh;
    return triangleCount <= kFlatClosestHitLimit ? RayCasterKind::Flat : RayCasterKind::WideBvh;
}

RayCasterKind RayCaster::automaticAnyHitKind(size_t triangleCount) {
    if (!kWideLanes) return automaticClosestHitKind(triangleCount);
    if (triangleCount <= kFlatAnyHitLimit) return RayCasterKind::Flat;
    return triangleCount <= kBinaryAnyHitLimit ? RayCasterKind::BinaryBvh : RayCasterKind::WideBvh;
}

RayCasterKind RayCaster::automaticArrayKind(size_t triangleCount) {
    if (kWideLanes && triangleCount <= kPacketFlatTriangleLimit) return RayCasterKind::Flat;
    // Otherwise the arrays go one ray at a time through the single rays' kinds (this names their closest
    // hits' kind).
    return automaticClosestHitKind(triangleCount);
}

RayCaster::RayCaster(const std::vector<Triangle>& triangles, RayCasterKind kind) {
    const bool automatic = kind == RayCasterKind::Automatic;
    const size_t count = triangles.size();
    closestHitKind_ = automatic ? automaticClosestHitKind(count) : kind;
    anyHitKind_ = automatic ? automaticAnyHitKind(count) : kind;
    arrayKind_ = automatic ? automaticArrayKind(count) : kind;
    // Build each structure in use once.
    const auto inUse = [&](RayCasterKind k) {
        return closestHitKind_ == k || anyHitKind_ == k || arrayKind_ == k;
    };
    if (inUse(RayCasterKind::Flat)) flat_ = FlatTriangles(triangles);
    if (inUse(RayCasterKind::WideBvh)) wide_ = WideBvh(Bvh(triangles, WideBvh::kLeafOptions));
    if (inUse(RayCasterKind::BinaryBvh)) binary_ = Bvh(triangles);
}

void RayCaster::intersect(const Ray* rays, int count, Hit* hits, uint8_t* found) const {
    if (arrayKind_ == RayCasterKind::Flat) {
        for (int first = 0; first < count; first += kPacketSize)
            flat_.intersectPacket(rays + first, std::min(kPacketSize, count - first), hits + first,
                                  found + first);
        return;
    }
    for (int k = 0; k < count; ++k) {
        // Through a copy, so that a miss leaves hits[k] as it was whatever the BVH writes on the way.
        Hit hit;
        found[k] = intersect(rays[k], hit);
        if (found[k]) hits[k] = hit;
    }
}

void RayCaster::occluded(const Ray* rays, int count, uint8_t* occluded) const {
    if (arrayKind_ == RayCasterKind::Flat) {
        for (int first = 0; first < count; first += kPacketSize)
            flat_.occludedPacket(rays + first, std::min(kPacketSize, count - first), occluded + first);
        return;
    }
    for (int k = 0; k < count; ++k) occluded[k] = this->occluded(rays[k]);
}

}  // namespace bdpm
