#include "ref/geometry/ray_caster.h"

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
    for (int k = 0; k < count; ++k) found[k] = intersect(rays[k], hits[k]) ? 1 : 0;
}

void RayCaster::occluded(const Ray* rays, int count, uint8_t* occluded) const {
    for (int k = 0; k < count; ++k) occluded[k] = this->occluded(rays[k]) ? 1 : 0;
}

}  // namespace bdpm
