// Camera paths (BMCRT, backward) with diffuse depth BDD and their merging with the photons
// [paper_notes.md section 1, "Camera paths" and "Merging"], in two steps so that a batch of paths is traced
// (T_C) before its grid queries run (T_M): traceCameraVertices records where a path merges (one path at a
// time; traceCameraJob of camera_wavefront.h does the same for a job's paths as a wavefront), mergeAtVertex
// runs one such query.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "ref/camera/pinhole.h"
#include "ref/core/rng.h"
#include "ref/core/sampling.h"
#include "ref/light/direct_light.h"
#include "ref/photon/photon_grid.h"
#include "ref/scene/scene_geometry.h"

namespace bdpm {

// Where the direct light at the camera vertices x_1..x_BDD comes from [paper_notes.md section 1, "Direct
// light at x_1..x_BDD, the alternative"].
enum class DirectLight {
    Photons,    // first-generation photons in the integration sphere (the default reading)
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
};

// Photons merged at camera vertex k (1-based) of a path with diffuse depth bdd: the last vertex x_{BDD+1}
// takes every generation, earlier vertices only direct light (generation 1), so every light transport path
// is counted exactly once.
inline bool mergesWithGeneration(int vertex, int diffuseDepth, int generation) {
    return vertex == diffuseDepth + 1 || generation == 1;
}

// A camera vertex where the path merges with the photons: the query's centre and front normal, and the
// factor W_k (rho(x_k) / pi) / (pi R^2) that turns a photon's power into its part of F(l_i, c).
struct MergeVertex {
    Vec3 position;
    Vec3 frontNormal;
    double scale = 0;
    int vertex = 1;  // k, 1-based
};

// The start of camera path `path` of pixel `pixel` (row-major in an image `width` wide): its random stream,
// keyed by (seed, iteration, CameraPath, pixel << 32 | path), and its primary ray through the pixel at the
// jitter of the stream's first two numbers. The one-path renderer starts its paths with startCameraPath, the
// wavefront with the same two pieces in lanes (cameraPathIndex, primaryRayDirection).
struct CameraPathStart {
    PathRng rng;
    Ray ray;
};
// The stream index of camera path `path` of pixel `pixel`.
inline uint64_t cameraPathIndex(int pixel, uint32_t path) {
    return (static_cast<uint64_t>(pixel) << 32) | static_cast<uint64_t>(path);
}
// The numbers a primary ray draws from its stream (the jitter).
constexpr uint64_t kRandomNumbersPerPrimaryRay = 2;
// The direction of the primary ray of the path with stream key `key` through the pixel at column x, row y.
inline Vec3 primaryRayDirection(const PinholeModel& camera, uint64_t key, double x, double y) {
    const double jitterX = PathRng::uniformOf(key, 0), jitterY = PathRng::uniformOf(key, 1);
    return camera.directionThrough(x + jitterX, y + jitterY);
}
inline CameraPathStart startCameraPath(const PinholeModel& camera, int width, uint64_t seed,
                                       uint64_t iteration, int pixel, uint32_t path) {
    const uint64_t key = PathRng::keyOf(PathRng::streamsPrefix(seed, iteration, RngRole::CameraPath),
                                        cameraPathIndex(pixel, path));
    Ray ray;
    ray.origin = camera.eye();
    ray.direction = primaryRayDirection(camera, key, pixel % width, pixel / width);
    return {PathRng::fromKey(key, kRandomNumbersPerPrimaryRay), ray};
}

// The merge vertex at x_k of a path with throughput W_k: the photons around it are weighted by
// W_k (rho/pi) times the kernel 1/(pi R^2). Written field by field where it is kept: a vertex built on the
// stack and appended is read back whole, by a load that its narrower stores cannot forward to (a stall,
// paper_notes.md section 8).
inline void setMergeVertex(MergeVertex& merge, const SurfacePoint& surface, double throughput, double kernel,
                           int vertex) {
    merge.position = surface.position;
    merge.frontNormal = surface.frontNormal;
    merge.scale = throughput * surface.albedo * kInvPi * kernel;
    merge.vertex = vertex;
}

// Traces the camera path starting at ray (its primary ray, which becomes each bounce in turn: taken by
// reference, as a copy of it from the stack stalls as above) up to x_{BDD+1}, appending its merge vertices in
// vertex order to `merges`. Returns the direct light of x_1..x_BDD by shadow rays (DirectLight::NextEvent; 0
// with photons): a part of every F(l_i, c) alike, W_k (rho/pi) (Phi/(4 pi)) cos / d^2 summed over k.
inline double traceCameraVertices(const SceneGeometry& geometry, const MergeSettings& settings, Ray& ray,
                                  PathRng& rng, CameraTraceCounters& counters,
                                  std::vector<MergeVertex>& merges) {
    const double kernel = 1.0 / (kPi * settings.radius * settings.radius);
    const bool directByShadowRay = settings.directLight == DirectLight::NextEvent;
    double throughput = 1.0;
    double direct = 0.0;
    for (int vertex = 1; vertex <= settings.diffuseDepth + 1; ++vertex) {
        // Find the next vertex x_k.
        ++counters.rays;
        SurfacePoint surface;
        if (!geometry.intersect(ray, surface)) break;
        const bool lastVertex = vertex == settings.diffuseDepth + 1;
        if (directByShadowRay && !lastVertex) {
            // Direct light at x_k by a shadow ray: the same for every light path.
            direct += throughput * directRadiance(geometry, surface, counters.shadowRays);
        } else {
            // Merge with the photons in the integration sphere around x_k (later, in mergeAtVertex).
            setMergeVertex(merges.emplace_back(), surface, throughput, kernel, vertex);
        }
        if (lastVertex) break;
        // Scatter diffusely: the cosine-weighted Lambert bounce multiplies the throughput by rho.
        const double u0 = rng.uniform(), u1 = rng.uniform();
        throughput *= surface.albedo;
        ray = diffuseBounce(surface, u0, u1);
    }
    return direct;
}

// The cells of a run of merge vertices queried in order (0, 1, 2, ...). Run ahead, it locates them ahead of
// the queries with the memory they read requested: the bucket starts kStartsAhead vertices ahead, the
// photons, whose addresses are those starts, kPhotonsAhead ahead. The queries' random spread over a grid
// larger than the caches makes them wait on memory otherwise; a grid the caches hold gains nothing and pays
// for the prefetches. What each query visits, and in what order, is the same either way.
class MergeLookahead {
public:
    // Grids from this size up run ahead. The crossover, measured with scripts/ab_render.sh at 1 thread (merge
    // CPU without / with, paper_notes.md section 8): 0.82 at N_L = 10^4 (1.0 MB of photons and bucket starts)
    // and 0.87 at 2 x 10^4 (2.1 MB), both with 2 camera paths per pixel; 1.15 at 4 x 10^4 (4.2 MB) and
    // 1.2-1.4 at 65536 (7.0 MB), with 1.
    static constexpr size_t kRunAheadBytes = size_t(3) << 20;
    static bool worthRunningAhead(const PhotonGrid& grid) { return grid.footprintBytes() >= kRunAheadBytes; }

    MergeLookahead(const PhotonGrid& grid, const std::vector<MergeVertex>& merges, bool runAhead)
        : grid_(grid), merges_(merges), runAhead_(runAhead) {
        if (!runAhead_) return;
        for (size_t m = 0; m < std::min(kStartsAhead, merges.size()); ++m) locate(m);
        for (size_t m = 0; m < std::min(kPhotonsAhead, merges.size()); ++m) grid_.prefetchPhotons(slot(m));
    }
    // The cells of merge vertex m; m must be one more than at the last call (0 at the first).
    PhotonGrid::Cells cells(size_t m) {
        if (!runAhead_) return grid_.cellsAround(merges_[m].position);
        const PhotonGrid::Cells current = slot(m);
        if (m + kStartsAhead < merges_.size()) locate(m + kStartsAhead);
        if (m + kPhotonsAhead < merges_.size()) grid_.prefetchPhotons(slot(m + kPhotonsAhead));
        return current;
    }

private:
    static constexpr size_t kStartsAhead = 16, kPhotonsAhead = 8;
    PhotonGrid::Cells& slot(size_t m) { return ring_[m % kStartsAhead]; }
    void locate(size_t m) {
        slot(m) = grid_.cellsAround(merges_[m].position);
        grid_.prefetchBucketStarts(slot(m));
    }
    const PhotonGrid& grid_;
    const std::vector<MergeVertex>& merges_;
    const bool runAhead_;
    PhotonGrid::Cells ring_[kStartsAhead];
};

// The grid query of one merge vertex, whose cells the grid located. Calls onContribution(lightPathIndex,
// value) for every merged photon, value = scale * power being its part of F(l_i, c); returns the sum of the
// values.
template <class OnContribution>
double mergeAtVertex(const PhotonGrid& grid, const PhotonGrid::Cells& cells, const MergeSettings& settings,
                     const MergeVertex& merge, CameraTraceCounters& counters,
                     OnContribution&& onContribution) {
    double sum = 0.0;
    ++counters.queries;
    counters.photonsTested +=
        grid.query(cells, merge.position, merge.frontNormal, settings.radius, [&](const Photon& photon) {
            if (!mergesWithGeneration(merge.vertex, settings.diffuseDepth, photon.generation)) return;
            const double value = merge.scale * photon.power;
            sum += value;
            ++counters.photonsFound;
            onContribution(photon.lightPathIndex, value);
        });
    return sum;
}

}  // namespace bdpm
