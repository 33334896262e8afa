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

// The first ray of a light path: emitted isotropically from the point light.
Ray emittedRay(const PointLight& light, PathRng& rng) {
    const double u0 = rng.uniform(), u1 = rng.uniform();
    Ray ray;
    ray.origin = light.position;
    ray.direction = sampleUniformSphere(u0, u1);
    return ray;
}

// What a light path does at a hit: leaves a photon with the full power of the path, then survives Russian
// roulette with the albedo and bounces cosine-distributed into `next`; false when it ends.
bool photonAndBounce(const PointLight& light, const SurfacePoint& surface, const Ray& ray, uint32_t pathIndex,
                     int generation, PathRng& rng, Photon& photon, Ray& next) {
    photon.position = surface.position;
    photon.incidentDirection = ray.direction;
    photon.power = light.power;
    photon.lightPathIndex = pathIndex;
    photon.generation = static_cast<uint16_t>(generation);
    const double survive = rng.uniform();
    const double v0 = rng.uniform(), v1 = rng.uniform();
    if (survive >= surface.albedo) return false;
    next = diffuseBounce(surface, v0, v1);
    return true;
}

}  // namespace

void traceLightPaths(const SceneGeometry& geometry, uint64_t seed, uint64_t iteration, uint32_t firstPath,
                     uint32_t pathCount, std::vector<Photon>& photons, LightTraceCounters& counters) {
    const PointLight& light = geometry.scene().light;
    for (uint32_t pathIndex = firstPath; pathIndex < firstPath + pathCount; ++pathIndex) {
        PathRng rng(seed, iteration, RngRole::LightPath, pathIndex);
        Ray ray = emittedRay(light, rng);
        for (int generation = 1; generation <= kMaxLightPathDepth; ++generation) {
            ++counters.rays;
            SurfacePoint surface;
            if (!geometry.intersect(ray, surface)) break;
            Photon photon;
            Ray next;
            const bool survives =
                photonAndBounce(light, surface, ray, pathIndex, generation, rng, photon, next);
            photons.push_back(photon);
            ++counters.photons;
            if (!survives) break;
            ray = next;
        }
    }
}

void traceLightPathsAsWavefront(const SceneGeometry& geometry, uint64_t seed, uint64_t iteration,
                                uint32_t firstPath, uint32_t pathCount, std::vector<Photon>& photons,
                                LightTraceCounters& counters) {
    const PointLight& light = geometry.scene().light;
    LightWavefront& w = wavefront;
    w.active.clear();
    w.rays.clear();
    w.photonsByGeneration.clear();
    w.photonOffset.assign(pathCount + 1, 0);
    // Emit every path isotropically from the point light.
    for (uint32_t pathIndex = firstPath; pathIndex < firstPath + pathCount; ++pathIndex) {
        PathRng rng(seed, iteration, RngRole::LightPath, pathIndex);
        const Ray ray = emittedRay(light, rng);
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
            Photon photon;
            Ray next;
            const bool survives = photonAndBounce(light, surface, w.rays[k], path.pathIndex, generation,
                                                  path.rng, photon, next);
            w.photonsByGeneration.push_back(photon);
            ++w.photonOffset[path.pathIndex - firstPath + 1];
            ++counters.photons;
            if (!survives) continue;
            w.surviving.push_back(path);
            w.survivingRays.push_back(next);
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
