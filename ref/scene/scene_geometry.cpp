#include "ref/scene/scene_geometry.h"

#include <algorithm>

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
    fillSurface(ray, hit, surface);
    return true;
}

void SceneGeometry::intersect(const Ray* rays, int count, SurfacePoint* surfaces, uint8_t* found) const {
    constexpr int kPacket = RayCaster::kPacketSize;
    Hit hits[kPacket];
    for (int first = 0; first < count; first += kPacket) {
        const int size = std::min(kPacket, count - first);
        caster_.intersect(rays + first, size, hits, found + first);
        for (int k = 0; k < size; ++k)
            if (found[first + k]) fillSurface(rays[first + k], hits[k], surfaces[first + k]);
    }
}

void SceneGeometry::fillSurface(const Ray& ray, const Hit& hit, SurfacePoint& surface) const {
    const Triangle& triangle = scene_.triangles[hit.triangle];
    surface.position = hitPoint(triangle, hit);
    const Vec3& normal = normals_[hit.triangle];
    surface.frontNormal = dot(normal, ray.direction) < 0 ? normal : -normal;
    surface.albedo = albedos_[hit.triangle];
    surface.triangle = hit.triangle;
    surface.objectIndex = triangle.objectIndex;
}

}  // namespace bdpm
