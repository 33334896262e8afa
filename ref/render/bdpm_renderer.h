// The BDPM iteration loop: N_L light paths, grid build, N_C(p) camera paths per pixel, merging;
// per-phase timing and per-pixel accumulation across iterations. Each job of pixels first traces all its
// camera paths (T_C), recording where they merge, then runs their grid queries (T_M): the phases are timed
// per job, not per query, and the queries of neighbouring pixels run back to back on a warm cache.
#pragma once

#include <cstdint>
#include <vector>

#include "ref/camera/camera_paths.h"
#include "ref/camera/camera_wavefront.h"
#include "ref/camera/pinhole.h"
#include "ref/io/run_schema.h"
#include "ref/light/light_paths.h"
#include "ref/optimiser/ray_rounding.h"
#include "ref/photon/photon_grid.h"
#include "ref/render/thread_pool.h"
#include "ref/scene/scene_geometry.h"
#include "ref/statistics/running_stats.h"

namespace bdpm {

// How the camera and light paths meet the ray caster. Paths: one path at a time, one ray at a time (the
// reference, and the default: the verifier's time model was validated on it). Wavefront: a job's paths
// advanced together one bounce at a time, their rays cast in 16-ray packets; the same photons, merge vertices
// and images bit for bit, faster, with t_C(p) from counted rays (paper_notes.md section 8).
enum class RenderPipeline { Paths, Wavefront };

struct RenderSettings {
    uint32_t lightPathCount = 10000;                 // N_L
    double radiusFraction = 0.0083;                  // R as a fraction of the scene size
    int diffuseDepth = 1;                            // BDD
    DirectLight directLight = DirectLight::Photons;  // direct light at x_1..x_BDD
    uint64_t seed = 1;
    // Real camera rays per pixel N_C(p) (one value per pixel), turned into integers by rounding.
    std::vector<double> cameraRays;
    RoundingRule rounding = RoundingRule::Paper;
    bool timePixels = false;  // per-pixel timers t_C(p), t_M(p) (the section-7 cross-check)
    RenderPipeline pipeline = RenderPipeline::Paths;
};

// What one iteration measured. Phase times are per-thread timers summed over threads.
struct IterationRecord {
    int iteration = 0;
    double lightSeconds = 0;   // T_L: tracing light paths and building the grid
    double cameraSeconds = 0;  // T_C: camera paths without merging
    double mergeSeconds = 0;   // T_M: grid queries and merging
    // The same phases in thread CPU time (CLOCK_THREAD_CPUTIME_ID), summed over threads: what the phases
    // cost whatever else the machine runs (the verifier's paired timing).
    double lightCpuSeconds = 0, cameraCpuSeconds = 0, mergeCpuSeconds = 0;
    double wallSeconds = 0;
    uint64_t lightRays = 0, photons = 0;
    uint64_t cameraPaths = 0, cameraRays = 0, shadowRays = 0, queries = 0, photonsTested = 0,
             photonsFound = 0;
};

// Receives the nonzero F(l_i, c_j) of every pixel, for the variance decomposition.
// Calls for one pixel come from one thread, in camera-path order.
class ContributionObserver {
public:
    virtual ~ContributionObserver() = default;
    virtual void beginPixel(int threadIndex, int pixelIndex, int cameraPathCount) = 0;
    virtual void addContribution(int threadIndex, uint32_t lightPathIndex, double value) = 0;
    // A part of F(l_i, c_j) that is the same for every light path i (direct light by a shadow ray).
    virtual void addToCameraPath(int threadIndex, double value) = 0;
    virtual void endCameraPath(int threadIndex) = 0;
    virtual void endPixel(int threadIndex, int pixelIndex) = 0;
};

using run_schema::kVarianceBatches;

// Per-pixel results accumulated over the iterations rendered so far.
struct PixelAccumulators {
    std::vector<double> pathLuminanceSum;         // sum of L(c) over all camera paths
    std::vector<uint64_t> cameraPathCount;        // camera paths traced
    std::vector<RunningStats> iterationEstimate;  // I_k(p) across iterations (pixels with N_C > 0)
    // I_k(p) weighted by its N_k(p) camera paths: the variance per camera path, also when N_k changes between
    // iterations (fractional allocation); per pixel, and per variance batch run_schema::varianceBatchOf(k)
    // (index batch * pixelCount + p).
    std::vector<WeightedRunningStats> pathEstimate;
    std::vector<WeightedRunningStats> batchEstimate;
    std::vector<double> cameraSeconds;  // per pixel when timed: its camera paths' thread CPU time
    std::vector<double> mergeSeconds;   // per pixel when timed: its grid queries' thread CPU time

    void reset(int pixelCount);
    // The image: each pixel averaged per camera path [paper_notes.md 1.5, "The pixel estimate and the
    // image"].
    std::vector<double> meanLuminance() const;
};

class BdpmRenderer {
public:
    // Job sizes: large enough that the per-job clocks cost little, small enough for load balance on a few
    // threads. A job reads the thread CPU clock 2 (light) or 4 (camera, merge) times, a system call of 1.6 us
    // on the 2-core VM: 1.8 ms of a 33 ms iteration at the speed settings with jobs of 1024 paths and 256
    // pixels, 0.9 ms with 4096 and 512 (paper_notes.md section 8). With per-pixel timers camera jobs stay at
    // 512 pixels: with 1024 the wavefront's counted t_C(p) maps predicted 0.8 of the camera time in "camera
    // time per pixel: maps from one camera map predict ..." (0.95-1.11 with 512). Without them they are 1024
    // pixels, half the clock readings and merge lookahead starts: wall 1.018 at 1 thread, 1.011 on 2. Results
    // do not depend on the sizes: photons are concatenated in path order and pixels are independent.
    static constexpr uint32_t kLightPathsPerJob = 4096;
    static constexpr int kPixelsPerTimedJob = 512;
    static constexpr int kPixelsPerJob = 1024;
    static int pixelsPerJob(bool timePixels) { return timePixels ? kPixelsPerTimedJob : kPixelsPerJob; }
    // The photon buffers hold this much more than 1 / (1 - rho_max) photons per light path.
    static constexpr double kPhotonMargin = 1.1;

    BdpmRenderer(const SceneGeometry& geometry, const RenderSettings& settings, ThreadPool& pool);

    // The most camera paths one job of pixelsPerJob pixels can have with the real rays cameraRays: what the
    // camera buffers are reserved for.
    static size_t largestJobCameraPaths(const std::vector<double>& cameraRays, int pixelsPerJob);
    // The photons reserved per light path: kPhotonMargin / (1 - rho_max), capped at 8.8.
    static double reservedPhotonsPerLightPath(const Scene& scene);

    // Renders iteration k (its random numbers depend on k only) and adds it to the accumulators.
    IterationRecord renderIteration(int iteration, ContributionObserver* observer = nullptr);

    const PixelAccumulators& accumulators() const { return accumulators_; }
    // For a caller that takes each iteration's part out of them (a render split over MPI ranks,
    // iteration_pixels.h); the renderer only ever adds to them.
    PixelAccumulators& mutableAccumulators() { return accumulators_; }
    double radius() const { return merge_.radius; }
    int cameraPathsOfPixel(int pixelIndex, int iteration) const;

private:
    // The camera paths of one job, one path at a time, into the job's outputs; with per-pixel timers, each
    // pixel's camera paths clocked.
    void traceCameraPathsOneByOne(int iteration, int firstPixel, CameraJob& job,
                                  CameraTraceCounters& counters);

    const SceneGeometry& geometry_;
    RenderSettings settings_;
    ThreadPool& pool_;
    PinholeModel camera_;
    MergeSettings merge_;
    PhotonGrid grid_;
    PhotonGrid::Frame gridFrame_;
    std::vector<std::vector<Photon>> photonChunks_;
    std::vector<std::vector<uint32_t>> photonKeys_;  // the cell keys of photonChunks_ in gridFrame_
    std::vector<uint8_t> chunkInFrame_;              // whether gridFrame_ admits every photon of the chunk
    std::vector<CameraJob> cameraJobs_;              // one per thread: a job's camera paths and their outputs
    PixelAccumulators accumulators_;
    std::vector<int> paperPathCounts_;  // N_C(p) under RoundingRule::Paper (empty under the other rules)
    double cpuClockCost_ = 0;           // taken off every per-pixel CPU time
};

}  // namespace bdpm
