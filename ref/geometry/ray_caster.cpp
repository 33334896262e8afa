#include "ref/geometry/ray_caster.h"

#include <algorithm>

namespace bdpm {

RayCasterKind RayCaster::automaticKind(size_t triangleCount) {
    if (triangleCount > kFlatTriangleLimit) return RayCasterKind::WideBvh;
    // With fewer than 8 double lanes (no AVX-512) the flat scan loses to the binary BVH on small scenes
    // (measured on the Cornell box, SSE2 build: flat 5.6, wide 6.6, binary 19 Mrays/s).
    return simd::kVectorLanes >= 8 ? RayCasterKind::Flat : RayCasterKind::BinaryBvh;
}

RayCasterKind RayCaster::automaticArrayKind(size_t triangleCount) {
    if (simd::kVectorLanes >= 8 && triangleCount <= kPacketFlatTriangleLimit) return RayCasterKind::Flat;
    return automaticKind(triangleCount);
}

RayCaster::RayCaster(const std::vector<Triangle>& triangles, RayCasterKind kind) {
    const bool automatic = kind == RayCasterKind::Automatic;
    kind_ = automatic ? automaticKind(triangles.size()) : kind;
    arrayKind_ = automatic ? automaticArrayKind(triangles.size()) : kind;
    // Build each structure in use once.
    const auto inUse = [&](RayCasterKind k) { return kind_ == k || arrayKind_ == k; };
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
