// The scene ready for tracing: the ray caster (sized to the scene) plus per-triangle normals and albedos.
#pragma once

#include <vector>

#include "ref/geometry/ray_caster.h"
#include "ref/scene/scene.h"

namespace bdpm {

struct SurfacePoint {
    Vec3 position;
    Vec3 frontNormal;  // unit geometric normal on the side the ray came from
    double albedo = 0;
    uint32_t triangle = kNoTriangle;
    uint32_t objectIndex = 0;
};

class SceneGeometry {
public:
    explicit SceneGeometry(const Scene& scene, RayCasterKind casterKind = RayCasterKind::Automatic);

    const Scene& scene() const { return scene_; }
    const RayCaster& rayCaster() const { return caster_; }

    // Closest hit along ray; fills the surface point with the normal facing against ray.direction.
    bool intersect(const Ray& ray, SurfacePoint& surface) const;
    // Any hit along the segment (a shadow ray).
    bool occluded(const Ray& ray) const { return caster_.occluded(ray); }

private:
    const Scene& scene_;
    RayCaster caster_;
    std::vector<Vec3> normals_;
    std::vector<double> albedos_;
};

}  // namespace bdpm
