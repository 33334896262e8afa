#include "ref/scene/scene_geometry.h"

namespace bdpm {

SceneGeometry::SceneGeometry(const Scene& scene, RayCasterKind casterKind)
    : scene_(scene), caster_(scene.triangles, casterKind) {
    normals_.reserve(scene.triangles.size());
    albedos_.reserve(scene.triangles.size());
    for (const Triangle& triangle : scene.triangles) {
        normals_.push_back(geometricNormal(triangle));
        albedos_.push_back(scene.objects[triangle.objectIndex].albedo);
    }
}

bool SceneGeometry::intersect(const Ray& ray, SurfacePoint& surface) const {
    Hit hit;
    if (!caster_.intersect(ray, hit)) return false;
    const Triangle& triangle = scene_.triangles[hit.triangle];
    surface.position = hitPoint(triangle, hit);
    const Vec3& normal = normals_[hit.triangle];
    surface.frontNormal = dot(normal, ray.direction) < 0 ? normal : -normal;
    surface.albedo = albedos_[hit.triangle];
    surface.triangle = hit.triangle;
    surface.objectIndex = triangle.objectIndex;
    return true;
}

}  // namespace bdpm
