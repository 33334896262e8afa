// Direct light from the point light at a surface point by a shadow ray: the one implementation used by the
// camera paths (--direct shadow) and by the path tracer's next-event estimation.
#pragma once

#include <cmath>
#include <cstdint>

#include "ref/scene/scene_geometry.h"

namespace bdpm {

// Outgoing radiance of a Lambert surface lit by the isotropic point light [paper_notes.md section 1, "Direct
// light at x_1..x_BDD"]: (rho / pi) (Phi / (4 pi)) cos(theta) / d^2 when the light is on the front side and
// unoccluded, else 0. Counts the shadow ray it casts (none when the light is behind the surface).
inline double directRadiance(const SceneGeometry& geometry, const SurfacePoint& surface,
                             uint64_t& shadowRays) {
    const PointLight& light = geometry.scene().light;
    const Vec3 toLight = light.position - surface.position;
    const double distanceSquared = lengthSquared(toLight);
    const double cosine = dot(surface.frontNormal, toLight) / std::sqrt(distanceSquared);
    if (!(cosine > 0)) return 0.0;
    ++shadowRays;
    const Ray shadow = spawnRayTo(surface.position, surface.frontNormal, light.position, surface.triangle);
    if (geometry.occluded(shadow)) return 0.0;
    return surface.albedo * kInvPi * (light.power / (4.0 * kPi)) * cosine / distanceSquared;
}

}  // namespace bdpm
