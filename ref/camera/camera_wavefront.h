// The camera paths of one job of pixels traced as a wavefront: every path's next ray is cast in packets,
// one vertex x_k of all paths at a time, then the shadow rays of that vertex. What each path records (its
// merge vertices, its direct light) and the order it is recorded in are those of tracing the paths one by
// one, so the image does not change; only the rays meet in packets.
#pragma once

#include <cstdint>
#include <vector>

#include "ref/camera/camera_paths.h"
#include "ref/camera/pinhole.h"
#include "ref/core/rng.h"

namespace bdpm {

// Paths traced together: enough to fill the packets at every vertex, few enough that the wavefront's state
// (about 600 bytes a path at BDD = 1, 1.2 MB) stays in the caches whatever N_C a job has.
constexpr uint32_t kWavefrontPaths = 2048;

// A job's camera paths, their pixels and what they traced (filled by traceCameraJob, or by the one-path
// renderer, which leaves the wavefront's state empty). One per thread, kept across jobs: the steady state
// allocates nothing.
struct alignas(64) CameraJob {
    // Input: N_C of each pixel of the job in this iteration (pixels firstPixel, firstPixel + 1, ...).
    std::vector<int> pixelPathCount;
    // Output, per camera path in pixel and path order: its merge vertices (merges[pathMergeEnd[j - 1],
    // pathMergeEnd[j])), in vertex order, and its direct light by shadow rays (0 with photons).
    std::vector<MergeVertex> merges;
    std::vector<uint32_t> pathMergeEnd;
    std::vector<double> pathDirect;
    // Output, per pixel of the job: its closest-hit rays and shadow rays (the counted work of t_C(p)).
    std::vector<uint32_t> pixelRays, pixelShadowRays;
    // Of the merge step, per pixel of the job: the sum of L(c) over its camera paths.
    std::vector<double> pixelSum;
    // Output when measured: thread CPU time of the whole job and of its shadow-ray stages.
    double cpuSeconds = 0, shadowCpuSeconds = 0;

    // The wavefront between vertices.
    struct ActivePath {
        ActivePath(PathRng stream, double weight, uint32_t pathIndex, uint32_t pixelIndex)
            : rng(stream), throughput(weight), path(pathIndex), pixel(pixelIndex) {}
        PathRng rng;
        double throughput;
        uint32_t path;   // index among the job's paths
        uint32_t pixel;  // index among the job's pixels
    };
    struct PendingMerge {
        uint32_t path;
        MergeVertex vertex;
    };
    struct PendingShadow {
        PendingShadow(uint32_t pathIndex, uint32_t pixelIndex, double radiance)
            : path(pathIndex), pixel(pixelIndex), value(radiance) {}
        uint32_t path, pixel;
        double value;  // throughput times the unoccluded radiance
    };
    std::vector<ActivePath> active, surviving;
    std::vector<Ray> rays, survivingRays, shadowRays;
    std::vector<SurfacePoint> surfaces;
    std::vector<uint8_t> found, occluded;
    std::vector<PendingMerge> pendingMerges;  // vertex-major
    std::vector<PendingShadow> pendingShadows;
    std::vector<uint32_t> mergeCursor;
    std::vector<uint32_t> pathPixel, pathInPixel;  // per path of the job: its pixel, its index in the pixel
    // Lanes, structures of arrays for the loops that vectorise, sized up and never shrunk (roomFor). For the
    // primary rays: each path's pixel column and row in px and py, its stream index in key (replaced by the
    // key), its direction out. For one vertex's bounces: each bouncing path's index in active (bouncing), its
    // stream (key, dimension), point and normal in, its next ray out.
    std::vector<uint32_t> bouncing;
    std::vector<uint64_t> key, dimension;
    std::vector<double> px, py, pz, nx, ny, nz, ox, oy, oz, dx, dy, dz;

    // Reserves the outputs of a job of up to `paths` camera paths and `pixels` pixels with diffuse depth
    // BDD, and with withWavefrontState the wavefront's state (the one-path renderer fills only the outputs).
    void reserve(size_t paths, size_t pixels, int diffuseDepth, bool withWavefrontState);
};

// Traces every camera path of the job starting at firstPixel (N_C from wavefront.pixelPathCount) up to
// x_{BDD+1}, with the random numbers of (seed, iteration, CameraPath, pixel << 32 | path), and fills the
// wavefront's outputs [paper_notes.md section 1, "Camera paths"]. measureCpu: also fill cpuSeconds and
// shadowCpuSeconds.
void traceCameraJob(const SceneGeometry& geometry, const MergeSettings& settings, const PinholeModel& camera,
                    uint64_t seed, uint64_t iteration, int firstPixel, bool measureCpu, CameraJob& wavefront,
                    CameraTraceCounters& counters);

}  // namespace bdpm
