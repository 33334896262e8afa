#include "ref/light/light_paths.h"

#include "ref/core/rng.h"
#include "ref/core/sampling.h"

namespace bdpm {

void traceLightPaths(const SceneGeometry& geometry, uint64_t seed, uint64_t iteration, uint32_t firstPath,
                     uint32_t pathCount, std::vector<Photon>& photons, LightTraceCounters& counters) {
    const PointLight& light = geometry.scene().light;
    for (uint32_t pathIndex = firstPath; pathIndex < firstPath + pathCount; ++pathIndex) {
        PathRng rng(seed, iteration, RngRole::LightPath, pathIndex);
        // Emit isotropically from the point light.
        const double u0 = rng.uniform(), u1 = rng.uniform();
        Ray ray;
        ray.origin = light.position;
        ray.direction = sampleUniformSphere(u0, u1);
        for (int generation = 1; generation <= kMaxLightPathDepth; ++generation) {
            ++counters.rays;
            SurfacePoint surface;
            if (!geometry.intersect(ray, surface)) break;
            // Leave a photon with the full power of the path.
            Photon photon;
            photon.position = surface.position;
            photon.incidentDirection = ray.direction;
            photon.power = light.power;
            photon.lightPathIndex = pathIndex;
            photon.generation = static_cast<uint16_t>(generation);
            photons.push_back(photon);
            ++counters.photons;
            // Russian roulette with the albedo, then a cosine-distributed bounce.
            const double survive = rng.uniform();
            const double v0 = rng.uniform(), v1 = rng.uniform();
            if (survive >= surface.albedo) break;
            ray = spawnRay(surface.position, surface.frontNormal,
                           sampleCosineHemisphere(surface.frontNormal, v0, v1), surface.triangle);
        }
    }
}

}  // namespace bdpm
