#include "ref/geometry/ray_caster.h"

#include <algorithm>

namespace bdpm {

RayCasterKind RayCaster::automaticKind(size_t triangleCount) {
    if (triangleCount > kFlatTriangleLimit) return RayCasterKind::WideBvh;
    // With fewer than 8 double lanes (no AVX-512) the flat scan loses to the binary BVH on small scenes
    // (measured on the Cornell box, SSE2 build: flat 5.6, wide 6.6, binary 19 Mrays/s).
    return simd::kVectorLanes >= 8 ? RayCasterKind::Flat : RayCasterKind::BinaryBvh;
}

RayCaster::RayCaster(const std::vector<Triangle>& triangles, RayCasterKind kind) {
    if (kind == RayCasterKind::Automatic) kind = automaticKind(triangles.size());
    kind_ = kind;
    switch (kind) {
        case RayCasterKind::Flat:
            flat_ = FlatTriangles(triangles);
            break;
        case RayCasterKind::WideBvh:
            wide_ = WideBvh(Bvh(triangles, WideBvh::kLeafOptions));
            break;
        default:
            binary_ = Bvh(triangles);
            break;
    }
}

void RayCaster::intersect(const Ray* rays, int count, Hit* hits, uint8_t* found) const {
    if (kind_ == RayCasterKind::Flat) {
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
    if (kind_ == RayCasterKind::Flat) {
        for (int first = 0; first < count; first += kPacketSize)
            flat_.occludedPacket(rays + first, std::min(kPacketSize, count - first), occluded + first);
        return;
    }
    for (int k = 0; k < count; ++k) occluded[k] = this->occluded(rays[k]);
}

}  // namespace bdpm
