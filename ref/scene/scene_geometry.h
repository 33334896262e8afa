// The scene ready for tracing: the ray caster (sized to the scene) plus per-triangle normals and albedos.
#pragma once

#include <vector>

#include "ref/core/rng.h"
#include "ref/core/sampling.h"
#include "ref/geometry/ray_caster.h"
#include "ref/geometry/spawn_ray.h"
#include "ref/scene/scene.h"

namespace bdpm {

struct SurfacePoint {
    Vec3 position;
    Vec3 frontNormal;  // unit geometric normal on the side the ray came from
    double albedo = 0;
    uint32_t triangle = kNoTriangle;
    uint32_t objectIndex = 0;
};

// The cosine-weighted Lambert bounce at a surface point from two uniform numbers: what every path (light,
// camera, the path tracer's) does after a diffuse hit.
inline Ray diffuseBounce(const SurfacePoint& surface, double u0, double u1) {
    return spawnRay(surface.position, surface.frontNormal,
                    sampleCosineHemisphere(surface.frontNormal, u0, u1), surface.triangle);
}

// The same bounce's origin and direction at a point with its unit normal, from the numbers of a stream at
// dimensions dimension and dimension + 1, in the selecting forms of the cos/sin and of the rounding away (the
// same values): for loops over many paths, one lane each, which then vectorise.
inline void diffuseBounceLane(uint64_t key, uint64_t dimension, const Vec3& point, const Vec3& normal,
                              Vec3& origin, Vec3& direction) {
    const double u0 = PathRng::uniformOf(key, dimension), u1 = PathRng::uniformOf(key, dimension + 1);
    direction = cosineHemisphereDirection(normal, u0, cosSinOfTurnSelected(u1));
    origin = spawn::offsetRayOriginSelected(point, normal, direction);
}

class SceneGeometry {
public:
    explicit SceneGeometry(const Scene& scene, RayCasterKind casterKind = RayCasterKind::Automatic);

    const Scene& scene() const { return scene_; }
    const RayCaster& rayCaster() const { return caster_; }

    // Closest hit along ray; fills the surface point with the normal facing against ray.direction.
    bool intersect(const Ray& ray, SurfacePoint& surface) const;
    // Any hit along the segment (a shadow ray).
    bool occluded(const Ray& ray) const { return caster_.occluded(ray); }
    // The same for rays[0, count), cast in packets: found[k] / occluded[k] = 1 or 0, surfaces[k] filled
    // where found.
    void intersect(const Ray* rays, int count, SurfacePoint* surfaces, uint8_t* found) const;
    void occluded(const Ray* rays, int count, uint8_t* occluded) const {
        caster_.occluded(rays, count, occluded);
    }

private:
    void fillSurface(const Ray& ray, const Hit& hit, SurfacePoint& surface) const;

    const Scene& scene_;
    RayCaster caster_;
    std::vector<Vec3> normals_;
    std::vector<double> albedos_;
};

}  // namespace bdpm
