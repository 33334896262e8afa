#include "ref/light/light_paths.h"

#include <utility>

#include "ref/core/rng.h"
#include "ref/core/sampling.h"

namespace bdpm {
namespace {

// A light path between two bounces: its random stream carries on where the last bounce left it.
struct ActiveLightPath {
    PathRng rng;
    uint32_t pathIndex;
};

// The per-thread buffers of the wavefront, kept across calls so that steady iterations allocate nothing.
struct LightWavefront {
    std::vector<ActiveLightPath> active, surviving;
    std::vector<Ray> rays, survivingRays;
    std::vector<SurfacePoint> surfaces;
    std::vector<uint8_t> found;
    std::vector<Photon>
        photonsByGeneration;             // generation-major: every path's first photon, then the second...
    std::vector<uint32_t> photonOffset;  // per path of the call: where its photons go, then a cursor
    std::vector<uint32_t> pathOrder;     // photonsByGeneration's indices in path order
};

thread_local LightWavefront wavefront;

}  // namespace

void traceLightPaths(const SceneGeometry& geometry, uint64_t seed, uint64_t iteration, uint32_t firstPath,
                     uint32_t pathCount, std::vector<Photon>& photons, LightTraceCounters& counters) {
    const PointLight& light = geometry.scene().light;
    LightWavefront& w = wavefront;
    w.active.clear();
    w.rays.clear();
    w.photonsByGeneration.clear();
    w.photonOffset.assign(pathCount + 1, 0);
    // Emit every path isotropically from the point light.
    for (uint32_t pathIndex = firstPath; pathIndex < firstPath + pathCount; ++pathIndex) {
        PathRng rng(seed, iteration, RngRole::LightPath, pathIndex);
        const double u0 = rng.uniform(), u1 = rng.uniform();
        Ray ray;
        ray.origin = light.position;
        ray.direction = sampleUniformSphere(u0, u1);
        w.active.push_back({rng, pathIndex});
        w.rays.push_back(ray);
    }
    // One bounce of every surviving path at a time, the rays cast in packets (a wavefront).
    for (int generation = 1; generation <= kMaxLightPathDepth && !w.active.empty(); ++generation) {
        const int count = static_cast<int>(w.rays.size());
        counters.rays += static_cast<uint64_t>(count);
        w.surfaces.resize(w.rays.size());
        w.found.resize(w.rays.size());
        geometry.intersect(w.rays.data(), count, w.surfaces.data(), w.found.data());
        w.surviving.clear();
        w.survivingRays.clear();
        for (int k = 0; k < count; ++k) {
            if (!w.found[k]) continue;
            const SurfacePoint& surface = w.surfaces[k];
            ActiveLightPath& path = w.active[k];
            // Leave a photon with the full power of the path.
            Photon photon;
            photon.position = surface.position;
            photon.incidentDirection = w.rays[k].direction;
            photon.power = light.power;
            photon.lightPathIndex = path.pathIndex;
            photon.generation = static_cast<uint16_t>(generation);
            w.photonsByGeneration.push_back(photon);
            ++w.photonOffset[path.pathIndex - firstPath + 1];
            ++counters.photons;
            // Russian roulette with the albedo, then a cosine-distributed bounce.
            const double survive = path.rng.uniform();
            const double v0 = path.rng.uniform(), v1 = path.rng.uniform();
            if (survive >= surface.albedo) continue;
            w.surviving.push_back(path);
            w.survivingRays.push_back(spawnRay(surface.position, surface.frontNormal,
                                               sampleCosineHemisphere(surface.frontNormal, v0, v1),
                                               surface.triangle));
        }
        std::swap(w.active, w.surviving);
        std::swap(w.rays, w.survivingRays);
    }
    // Back to path order: a path's photons are its generations 1, 2, ... in turn, after the photons of the
    // paths before it (the prefix sum of the counts). The order is built as indices first, so that the
    // photons are copied once, appended without being constructed before.
    for (uint32_t path = 0; path < pathCount; ++path) w.photonOffset[path + 1] += w.photonOffset[path];
    w.pathOrder.resize(w.photonsByGeneration.size());
    for (uint32_t k = 0; k < w.photonsByGeneration.size(); ++k)
        w.pathOrder[w.photonOffset[w.photonsByGeneration[k].lightPathIndex - firstPath]++] = k;
    for (uint32_t k : w.pathOrder) photons.push_back(w.photonsByGeneration[k]);
}

}  // namespace bdpm
