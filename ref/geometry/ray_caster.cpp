#include "ref/geometry/ray_caster.h"

namespace bdpm {

RayCaster::RayCaster(const std::vector<Triangle>& triangles, RayCasterKind kind) {
    if (kind == RayCasterKind::Automatic)
        kind = triangles.size() <= kFlatTriangleLimit ? RayCasterKind::Flat : RayCasterKind::WideBvh;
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

}  // namespace bdpm
