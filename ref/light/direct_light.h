// Direct light from the point light at a surface point by a shadow ray: the one implementation used by the
// camera paths (--direct shadow) and by the path tracer's next-event estimation.
#pragma once

#include <cmath>
#include <cstdint>

#include "ref/scene/scene_geometry.h"

namespace bdpm {

// The shadow ray of a surface point towards the isotropic point light and the outgoing radiance it carries
// when unoccluded [paper_notes.md section 1, "Direct light at x_1..x_BDD"]: (rho / pi) (Phi / (4 pi))
// cos(theta) / d^2 of a Lambert surface. False, with nothing to cast, when the light is behind the surface.
inline bool shadowRayToLight(const SceneGeometry& geometry, const SurfacePoint& surface, Ray& shadow,
                             double& unoccludedRadiance) {
    const PointLight& light = geometry.scene().light;
    const Vec3 toLight = light.position - surface.position;
    const double distanceSquared = lengthSquared(toLight);
    const double cosine = dot(surface.frontNormal, toLight) / std::sqrt(distanceSquared);
    if (!(cosine > 0)) return false;
    shadow = spawnRayTo(surface.position, surface.frontNormal, light.position, surface.triangle);
    unoccludedRadiance = surface.albedo * kInvPi * (light.power / (4.0 * kPi)) * cosine / distanceSquared;
    return true;
}

// The direct light of one surface point, its shadow ray cast at once; counts the ray when there is one.
inline double directRadiance(const SceneGeometry& geometry, const SurfacePoint& surface,
                             uint64_t& shadowRays) {
    Ray shadow;
    double radiance = 0.0;
    if (!shadowRayToLight(geometry, surface, shadow, radiance)) return 0.0;
    ++shadowRays;
    return geometry.occluded(shadow) ? 0.0 : radiance;
}

}  // namespace bdpm
