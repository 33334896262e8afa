#include "ref/camera/camera_wavefront.h"

#include <algorithm>
#include <limits>
#include <utility>

#include "ref/core/grow_only.h"
#include "ref/core/sampling.h"
#include "ref/core/thread_cpu_clock.h"
#include "ref/light/direct_light.h"

namespace bdpm {

void CameraJob::reserve(size_t paths, size_t pixels, int diffuseDepth, bool withWavefrontState) {
    pixelPathCount.reserve(pixels);
    merges.reserve(paths * static_cast<size_t>(diffuseDepth + 1));
    pathMergeEnd.reserve(paths);
    pathDirect.reserve(paths);
    pixelRays.reserve(pixels);
    pixelShadowRays.reserve(pixels);
    pixelSum.reserve(pixels);
    if (!withWavefrontState) return;
    const size_t state = std::min<size_t>(paths, kWavefrontPaths);
    for (auto* buffer : {&active, &surviving}) buffer->reserve(state);
    for (auto* buffer : {&rays, &survivingRays, &shadowRays}) buffer->reserve(state);
    surfaces.reserve(state);
    found.reserve(state);
    occluded.reserve(state);
    pendingMerges.reserve(state * static_cast<size_t>(diffuseDepth + 1));
    pendingShadows.reserve(state);
    mergeCursor.reserve(state + 1);
    bouncing.reserve(state);
    for (auto* lanes : {&key, &dimension}) roomFor(*lanes, state);
    for (auto* lanes : {&px, &py, &pz, &nx, &ny, &nz, &ox, &oy, &oz, &dx, &dy, &dz}) roomFor(*lanes, state);
    pathPixel.reserve(paths);
    pathInPixel.reserve(paths);
}

namespace {

// A ray copied field by field into the wavefront's buffers (the shadow rays; the others are written from
// their lanes). A push_back of a ray just built on the stack reads it back whole, in one 64-byte load that
// the narrower stores which built it cannot forward to: a store-to-load forwarding stall, on every ray (with
// the merge vertices', 8 % of a 1-thread iteration at the speed settings, paper_notes.md section 8).
static_assert(sizeof(Ray) == 64, "copyFields copies every field of a Ray");
void copyFields(Ray& copy, const Ray& ray) {
    copy.origin = ray.origin;
    copy.direction = ray.direction;
    copy.tMax = ray.tMax;
    copy.originTriangle = ray.originTriangle;
}

// The diffuse bounce of `count` paths, one lane each, from arrays that alias nothing (the loop vectorises):
// diffuseBounce's rays from the streams' next two numbers.
void bounceLanes(size_t count, const uint64_t* __restrict key, const uint64_t* __restrict dimension,
                 const double* __restrict px, const double* __restrict py, const double* __restrict pz,
                 const double* __restrict nx, const double* __restrict ny, const double* __restrict nz,
                 double* __restrict ox, double* __restrict oy, double* __restrict oz, double* __restrict dx,
                 double* __restrict dy, double* __restrict dz) {
    for (size_t m = 0; m < count; ++m) {
        Vec3 origin, direction;
        diffuseBounceLane(key[m], dimension[m], {px[m], py[m], pz[m]}, {nx[m], ny[m], nz[m]}, origin,
                          direction);
        ox[m] = origin.x, oy[m] = origin.y, oz[m] = origin.z;
        dx[m] = direction.x, dy[m] = direction.y, dz[m] = direction.z;
    }
}

// diffuseBounceLane draws this many numbers.
constexpr uint64_t kRandomNumbersPerBounce = 2;

// The primary rays of `count` paths, one lane each, from arrays that alias nothing (the loop vectorises):
// each path's stream key from its index (cameraPathIndex, replaced by the key), and primaryRayDirection
// through its pixel's column x and row y: startCameraPath's stream and ray.
// Not inlined: in the caller the loop loses its restrict pointers, and GCC 12 does not vectorise it.
__attribute__((noinline)) void primaryLanes(size_t count, const PinholeModel& camera, uint64_t prefix,
                                            const double* __restrict x, const double* __restrict y,
                                            uint64_t* __restrict key, double* __restrict dx,
                                            double* __restrict dy, double* __restrict dz) {
    for (size_t m = 0; m < count; ++m) {
        key[m] = PathRng::keyOf(prefix, key[m]);
        const Vec3 direction = primaryRayDirection(camera, key[m], x[m], y[m]);
        dx[m] = direction.x, dy[m] = direction.y, dz[m] = direction.z;
    }
}

// The paths [firstPath, endPath) of the job: traced vertex by vertex, their
// merges appended to w.merges in path order.
void traceWavefront(const SceneGeometry& geometry, const MergeSettings& settings, const PinholeModel& camera,
                    uint64_t seed, uint64_t iteration, int firstPixel, uint32_t firstPath, uint32_t endPath,
                    bool measureCpu, CameraJob& w, CameraTraceCounters& counters) {
    const int width = geometry.scene().camera.width;
    const double kernel = 1.0 / (kPi * settings.radius * settings.radius);
    const bool directByShadowRay = settings.directLight == DirectLight::NextEvent;
    w.active.clear();
    w.rays.clear();
    w.pendingMerges.clear();
    // Each path's merges, counted as they come (mergeCursor[path - firstPath + 1]).
    const uint32_t base = static_cast<uint32_t>(w.merges.size());
    w.mergeCursor.assign(endPath - firstPath + 1, 0);
    // Every path's primary ray through its jittered pixel position, in lanes: startCameraPath's stream and
    // ray.
    const size_t pathCount = endPath - firstPath;
    roomFor(w.key, pathCount);
    for (auto* lanes : {&w.px, &w.py, &w.dx, &w.dy, &w.dz}) roomFor(*lanes, pathCount);
    for (size_t m = 0; m < pathCount; ++m) {
        const uint32_t path = firstPath + static_cast<uint32_t>(m);
        const int pixel = firstPixel + static_cast<int>(w.pathPixel[path]);
        w.key[m] = cameraPathIndex(pixel, w.pathInPixel[path]);
        w.px[m] = pixel % width;
        w.py[m] = pixel / width;
    }
    primaryLanes(pathCount, camera, PathRng::streamsPrefix(seed, iteration, RngRole::CameraPath), w.px.data(),
                 w.py.data(), w.key.data(), w.dx.data(), w.dy.data(), w.dz.data());
    for (size_t m = 0; m < pathCount; ++m) {
        const uint32_t path = firstPath + static_cast<uint32_t>(m);
        Ray& ray = w.rays.emplace_back();
        ray.origin = camera.eye();
        ray.direction = {w.dx[m], w.dy[m], w.dz[m]};
        ray.tMax = std::numeric_limits<double>::infinity();
        ray.originTriangle = kNoTriangle;
        w.active.emplace_back(PathRng::fromKey(w.key[m], kRandomNumbersPerPrimaryRay), 1.0, path,
                              w.pathPixel[path]);
    }
    for (int vertex = 1; vertex <= settings.diffuseDepth + 1 && !w.active.empty(); ++vertex) {
        // Find the next vertex x_k of every path.
        const int count = static_cast<int>(w.rays.size());
        counters.rays += static_cast<uint64_t>(count);
        w.surfaces.resize(w.rays.size());
        w.found.resize(w.rays.size());
        geometry.intersect(w.rays.data(), count, w.surfaces.data(), w.found.data());
        const bool lastVertex = vertex == settings.diffuseDepth + 1;
        w.bouncing.clear();
        w.shadowRays.clear();
        w.pendingShadows.clear();
        for (int k = 0; k < count; ++k) {
            const CameraJob::ActivePath& path = w.active[k];
            ++w.pixelRays[path.pixel];
            if (!w.found[k]) continue;
            const SurfacePoint& surface = w.surfaces[k];
            if (directByShadowRay && !lastVertex) {
                // Direct light at x_k by a shadow ray (cast below with the others of this vertex).
                Ray shadow;
                double radiance = 0.0;
                if (shadowRayToLight(geometry, surface, shadow, radiance)) {
                    copyFields(w.shadowRays.emplace_back(), shadow);
                    w.pendingShadows.emplace_back(path.path, path.pixel, path.throughput * radiance);
                }
            } else if (directByShadowRay) {
                // Merge with the photons in the integration sphere around x_k (later, in mergeAtVertex). Only
                // the last vertex merges, and the wavefront keeps its paths in path order: straight into the
                // output.
                setMergeVertex(w.merges.emplace_back(), surface, path.throughput, kernel, vertex);
                ++w.mergeCursor[path.path - firstPath + 1];
            } else {
                // The same at every vertex: put in path order below.
                CameraJob::PendingMerge& pending = w.pendingMerges.emplace_back();
                pending.path = path.path;
                setMergeVertex(pending.vertex, surface, path.throughput, kernel, vertex);
                ++w.mergeCursor[path.path - firstPath + 1];
            }
            if (!lastVertex) w.bouncing.push_back(static_cast<uint32_t>(k));
        }
        // The paths that carry on into the lanes.
        const size_t bounces = w.bouncing.size();
        for (auto* lanes : {&w.key, &w.dimension}) roomFor(*lanes, bounces);
        for (auto* lanes :
             {&w.px, &w.py, &w.pz, &w.nx, &w.ny, &w.nz, &w.ox, &w.oy, &w.oz, &w.dx, &w.dy, &w.dz})
            roomFor(*lanes, bounces);
        for (size_t m = 0; m < bounces; ++m) {
            const SurfacePoint& surface = w.surfaces[w.bouncing[m]];
            const PathRng& rng = w.active[w.bouncing[m]].rng;
            w.key[m] = rng.key();
            w.dimension[m] = rng.dimension();
            w.px[m] = surface.position.x, w.py[m] = surface.position.y, w.pz[m] = surface.position.z;
            w.nx[m] = surface.frontNormal.x, w.ny[m] = surface.frontNormal.y, w.nz[m] = surface.frontNormal.z;
        }
        // Scatter diffusely, in lanes: the cosine-weighted Lambert bounce multiplies the throughput by rho.
        bounceLanes(bounces, w.key.data(), w.dimension.data(), w.px.data(), w.py.data(), w.pz.data(),
                    w.nx.data(), w.ny.data(), w.nz.data(), w.ox.data(), w.oy.data(), w.oz.data(), w.dx.data(),
                    w.dy.data(), w.dz.data());
        w.surviving.clear();
        w.survivingRays.clear();
        for (size_t m = 0; m < bounces; ++m) {
            const CameraJob::ActivePath& path = w.active[w.bouncing[m]];
            const SurfacePoint& surface = w.surfaces[w.bouncing[m]];
            w.surviving.emplace_back(PathRng::fromKey(w.key[m], w.dimension[m] + kRandomNumbersPerBounce),
                                     path.throughput * surface.albedo, path.path, path.pixel);
            Ray& ray = w.survivingRays.emplace_back();
            ray.origin = {w.ox[m], w.oy[m], w.oz[m]};
            ray.direction = {w.dx[m], w.dy[m], w.dz[m]};
            ray.tMax = std::numeric_limits<double>::infinity();
            ray.originTriangle = surface.triangle;
        }
        // The shadow rays of x_k: the direct light is added in vertex order, as one path alone would.
        if (!w.shadowRays.empty()) {
            const double shadowStart = measureCpu ? threadCpuSeconds() : 0.0;
            const int shadowCount = static_cast<int>(w.shadowRays.size());
            counters.shadowRays += static_cast<uint64_t>(shadowCount);
            w.occluded.resize(w.shadowRays.size());
            geometry.occluded(w.shadowRays.data(), shadowCount, w.occluded.data());
            for (int k = 0; k < shadowCount; ++k) {
                const CameraJob::PendingShadow& shadow = w.pendingShadows[k];
                ++w.pixelShadowRays[shadow.pixel];
                if (!w.occluded[k]) w.pathDirect[shadow.path] += shadow.value;
            }
            if (measureCpu) w.shadowCpuSeconds += threadCpuSeconds() - shadowStart;
        }
        std::swap(w.active, w.surviving);
        std::swap(w.rays, w.survivingRays);
    }
    // The merges in path order: a path's merges are its vertices in turn (at most one each), after those of
    // the paths before it.
    w.mergeCursor[0] = base;
    for (uint32_t path = firstPath; path < endPath; ++path) {
        w.mergeCursor[path - firstPath + 1] += w.mergeCursor[path - firstPath];
        w.pathMergeEnd.push_back(w.mergeCursor[path - firstPath + 1]);
    }
    if (directByShadowRay) return;
    w.merges.resize(base + w.pendingMerges.size());
    for (const CameraJob::PendingMerge& merge : w.pendingMerges)
        w.merges[w.mergeCursor[merge.path - firstPath]++] = merge.vertex;
}

}  // namespace

void traceCameraJob(const SceneGeometry& geometry, const MergeSettings& settings, const PinholeModel& camera,
                    uint64_t seed, uint64_t iteration, int firstPixel, bool measureCpu, CameraJob& w,
                    CameraTraceCounters& counters) {
    const double start = measureCpu ? threadCpuSeconds() : 0.0;
    w.shadowCpuSeconds = 0.0;
    const size_t pixels = w.pixelPathCount.size();
    w.merges.clear();
    w.pathMergeEnd.clear();
    w.pixelRays.assign(pixels, 0);
    w.pixelShadowRays.assign(pixels, 0);
    // Each path's pixel and its index within the pixel, in pixel and path order.
    w.pathPixel.clear();
    w.pathInPixel.clear();
    for (size_t pixel = 0; pixel < pixels; ++pixel)
        for (int path = 0; path < w.pixelPathCount[pixel]; ++path) {
            w.pathPixel.push_back(static_cast<uint32_t>(pixel));
            w.pathInPixel.push_back(static_cast<uint32_t>(path));
        }
    const uint32_t pathCount = static_cast<uint32_t>(w.pathPixel.size());
    w.pathDirect.assign(pathCount, 0.0);
    // The paths in consecutive groups of kWavefrontPaths, so the state stays small.
    for (uint32_t first = 0; first < pathCount; first += kWavefrontPaths)
        traceWavefront(geometry, settings, camera, seed, iteration, firstPixel, first,
                       std::min(pathCount, first + kWavefrontPaths), measureCpu, w, counters);
    if (measureCpu) w.cpuSeconds = threadCpuSeconds() - start;
}

}  // namespace bdpm
