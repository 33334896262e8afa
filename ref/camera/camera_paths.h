// Camera paths (BMCRT, backward) with diffuse depth BDD and their merging with the photons,
// METHOD.md section 2 steps 3 and 4.
#pragma once

#include <chrono>
#include <cstdint>

#include "ref/core/rng.h"
#include "ref/core/sampling.h"
#include "ref/photon/photon_grid.h"
#include "ref/scene/scene_geometry.h"

namespace bdpm {

// Where the direct light at the camera vertices x_1..x_BDD comes from [METHOD.md 2.4, reading and
// alternative].
enum class DirectLight {
    Photons,    // first-generation photons in the integration sphere (METHOD.md's reading)
    NextEvent,  // a shadow ray to the point light; photons are then merged only at x_{BDD+1}
};

struct MergeSettings {
    int diffuseDepth = 1;  // BDD: diffuse events of a camera path before the last merge
    double radius = 1;     // R of the integration sphere, in scene units
    DirectLight directLight = DirectLight::Photons;
};

struct CameraTraceCounters {
    uint64_t rays = 0;
    uint64_t shadowRays = 0;
    uint64_t queries = 0;
    uint64_t photonsTested = 0;
    uint64_t photonsFound = 0;
    double mergeSeconds = 0;  // time inside grid queries (T_M); the rest of the camera phase is T_C
};

// Photons merged at camera vertex k (1-based) of a path with diffuse depth bdd [METHOD.md 2.4, reading]:
// the last vertex x_{BDD+1} takes every generation, earlier vertices only direct light (generation 1),
// so every light transport path is counted exactly once.
inline bool mergesWithGeneration(int vertex, int diffuseDepth, int generation) {
    return vertex == diffuseDepth + 1 || generation == 1;
}

// Direct radiance from the point light at a surface point by a shadow ray: (rho/pi) (Phi/(4 pi)) cos / d^2.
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

// One camera path starting with primaryRay, merged with the N_L light paths of the iteration. Returns
// sum_i F(l_i, c) (that is N_L * L(c)). Calls onContribution(lightPathIndex, value) for every merged photon,
// value being its part of F(l_i, c): W_k * (rho(x_k) / pi) * power / (pi R^2); and, with
// DirectLight::NextEvent, onDirect(value) for the direct light of x_1..x_BDD, a part of every F(l_i, c)
// alike.
template <class OnContribution, class OnDirect>
double traceCameraPath(const SceneGeometry& geometry, const PhotonGrid& grid, const MergeSettings& settings,
                       Ray ray, PathRng& rng, CameraTraceCounters& counters, uint32_t lightPathCount,
                       OnContribution&& onContribution, OnDirect&& onDirect) {
    using Clock = std::chrono::steady_clock;
    const double kernel = 1.0 / (kPi * settings.radius * settings.radius);
    const bool directByShadowRay = settings.directLight == DirectLight::NextEvent;
    double throughput = 1.0;
    double pathSum = 0.0;
    for (int vertex = 1; vertex <= settings.diffuseDepth + 1; ++vertex) {
        // Find the next vertex x_k.
        ++counters.rays;
        SurfacePoint surface;
        if (!geometry.intersect(ray, surface)) break;
        const bool lastVertex = vertex == settings.diffuseDepth + 1;
        if (directByShadowRay && !lastVertex) {
            // Direct light at x_k by a shadow ray: the same for every light path.
            const double direct = throughput * directRadiance(geometry, surface, counters.shadowRays);
            pathSum += lightPathCount * direct;
            onDirect(direct);
        } else {
            // Merge with the photons in the integration sphere around x_k.
            const double scale = throughput * surface.albedo * kInvPi * kernel;
            const Clock::time_point mergeStart = Clock::now();
            ++counters.queries;
            counters.photonsTested +=
                grid.query(surface.position, surface.frontNormal, settings.radius, [&](const Photon& photon) {
                    if (!mergesWithGeneration(vertex, settings.diffuseDepth, photon.generation)) return;
                    const double value = scale * photon.power;
                    pathSum += value;
                    ++counters.photonsFound;
                    onContribution(photon.lightPathIndex, value);
                });
            counters.mergeSeconds += std::chrono::duration<double>(Clock::now() - mergeStart).count();
        }
        if (lastVertex) break;
        // Scatter diffusely: the cosine-weighted Lambert bounce multiplies the throughput by rho.
        const double u0 = rng.uniform(), u1 = rng.uniform();
        throughput *= surface.albedo;
        ray = spawnRay(surface.position, surface.frontNormal,
                       sampleCosineHemisphere(surface.frontNormal, u0, u1), surface.triangle);
    }
    return pathSum;
}

}  // namespace bdpm
