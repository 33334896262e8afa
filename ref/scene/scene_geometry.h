// The scene ready for tracing: the BVH plus per-triangle normals and albedos.
#pragma once

#include <vector>

#include "ref/geometry/bvh.h"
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
    explicit SceneGeometry(const Scene& scene);

    const Scene& scene() const { return scene_; }
    const Bvh& bvh() const { return bvh_; }

    // Closest hit along ray; fills the surface point with the normal facing against ray.direction.
    bool intersect(const Ray& ray, SurfacePoint& surface) const;

private:
    const Scene& scene_;
    Bvh bvh_;
    std::vector<Vec3> normals_;
    std::vector<double> albedos_;
};

}  // namespace bdpm
