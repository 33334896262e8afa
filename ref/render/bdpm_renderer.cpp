#include "ref/render/bdpm_renderer.h"

#include <time.h>

#include <algorithm>
#include <chrono>
#include <stdexcept>

namespace bdpm {
namespace {

using Clock = std::chrono::steady_clock;

double secondsBetween(Clock::time_point start, Clock::time_point end) {
    return std::chrono::duration<double>(end - start).count();
}

// CPU time of the calling thread: read at job boundaries only (a system call, ~0.3 us).
double threadCpuSeconds() {
    timespec now;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &now);
    return static_cast<double>(now.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec);
}

// What two consecutive readings of threadCpuSeconds() measure: the median of 101 pairs.
double measureCpuClockCost() {
    std::vector<double> costs;
    for (int k = 0; k < 101; ++k) {
        const double start = threadCpuSeconds();
        costs.push_back(threadCpuSeconds() - start);
    }
    std::nth_element(costs.begin(), costs.begin() + 50, costs.end());
    return costs[50];
}

// Fixed job sizes: the split of work into jobs, unlike their schedule, is part of the result's definition.
constexpr uint32_t kLightPathsPerJob = 256;
constexpr int kPixelsPerJob = 32;

struct ThreadTally {
    double lightSeconds = 0, cameraSeconds = 0;
    double lightCpuSeconds = 0, cameraCpuSeconds = 0, mergeCpuSeconds = 0;
    LightTraceCounters light;
    CameraTraceCounters camera;
    uint64_t cameraPaths = 0;
};

}  // namespace

void PixelAccumulators::reset(int pixelCount) {
    pathLuminanceSum.assign(pixelCount, 0.0);
    cameraPathCount.assign(pixelCount, 0);
    iterationEstimate.assign(pixelCount, RunningStats());
    pathEstimate.assign(pixelCount, WeightedRunningStats());
    batchEstimate.assign(static_cast<size_t>(kVarianceBatches) * pixelCount, WeightedRunningStats());
    cameraSeconds.assign(pixelCount, 0.0);
    mergeSeconds.assign(pixelCount, 0.0);
}

std::vector<double> PixelAccumulators::meanLuminance() const {
    std::vector<double> mean(pathLuminanceSum.size(), 0.0);
    for (size_t p = 0; p < mean.size(); ++p)
        if (cameraPathCount[p] > 0) mean[p] = pathLuminanceSum[p] / static_cast<double>(cameraPathCount[p]);
    return mean;
}

BdpmRenderer::BdpmRenderer(const SceneGeometry& geometry, const RenderSettings& settings, ThreadPool& pool)
    : geometry_(geometry), settings_(settings), pool_(pool), camera_(geometry.scene().camera) {
    const int pixelCount = geometry.scene().pixelCount();
    if (static_cast<int>(settings_.cameraRays.size()) != pixelCount)
        throw std::invalid_argument("camera ray map has " + std::to_string(settings_.cameraRays.size()) +
                                    " values for " + std::to_string(pixelCount) + " pixels");
    if (settings_.lightPathCount == 0) throw std::invalid_argument("zero light paths");
    merge_.diffuseDepth = settings_.diffuseDepth;
    merge_.directLight = settings_.directLight;
    merge_.radius = settings_.radiusFraction * geometry.scene().sceneSize();
    if (!(merge_.radius > 0)) throw std::invalid_argument("merge radius must be positive");
    accumulators_.reset(pixelCount);
    if (settings_.timePixels) cpuClockCost_ = measureCpuClockCost();
}

int BdpmRenderer::cameraPathsOfPixel(int pixelIndex, int iteration) const {
    return static_cast<int>(roundCameraRays(settings_.rounding, settings_.cameraRays[pixelIndex],
                                            settings_.seed, static_cast<uint64_t>(iteration),
                                            static_cast<uint64_t>(pixelIndex)));
}

IterationRecord BdpmRenderer::renderIteration(int iteration, ContributionObserver* observer) {
    const Clock::time_point wallStart = Clock::now();
    const Scene& scene = geometry_.scene();
    std::vector<ThreadTally> tallies(pool_.threadCount());

    // Light paths: fixed chunks of paths, photons concatenated in path order.
    const uint32_t lightPathCount = settings_.lightPathCount;
    const size_t lightJobs = (lightPathCount + kLightPathsPerJob - 1) / kLightPathsPerJob;
    photonChunks_.resize(lightJobs);
    pool_.run(lightJobs, [&](size_t job, int thread) {
        const Clock::time_point start = Clock::now();
        const double cpuStart = threadCpuSeconds();
        const uint32_t first = static_cast<uint32_t>(job) * kLightPathsPerJob;
        const uint32_t count = std::min(kLightPathsPerJob, lightPathCount - first);
        photonChunks_[job].clear();
        traceLightPaths(geometry_, settings_.seed, static_cast<uint64_t>(iteration), first, count,
                        photonChunks_[job], tallies[thread].light);
        tallies[thread].lightSeconds += secondsBetween(start, Clock::now());
        tallies[thread].lightCpuSeconds += threadCpuSeconds() - cpuStart;
    });

    // Photon grid over all photons of the iteration.
    const Clock::time_point gridStart = Clock::now();
    const double gridCpuStart = threadCpuSeconds();
    photons_.clear();
    for (size_t job = 0; job < lightJobs; ++job)
        photons_.insert(photons_.end(), photonChunks_[job].begin(), photonChunks_[job].end());
    grid_.build(photons_, merge_.radius);
    const double gridSeconds = secondsBetween(gridStart, Clock::now());
    const double gridCpuSeconds = threadCpuSeconds() - gridCpuStart;

    // Camera paths and merging, pixel by pixel.
    const int width = scene.camera.width;
    const int pixelCount = scene.pixelCount();
    const double inverseLightPaths = 1.0 / static_cast<double>(lightPathCount);
    const size_t cameraJobs = (pixelCount + kPixelsPerJob - 1) / kPixelsPerJob;
    pool_.run(cameraJobs, [&](size_t job, int thread) {
        const Clock::time_point jobStart = Clock::now();
        const double cpuStart = threadCpuSeconds();
        ThreadTally& tally = tallies[thread];
        const double mergeBefore = tally.camera.mergeSeconds;
        const int firstPixel = static_cast<int>(job) * kPixelsPerJob;
        const int endPixel = std::min(pixelCount, firstPixel + kPixelsPerJob);
        for (int pixel = firstPixel; pixel < endPixel; ++pixel) {
            const int pathCount = cameraPathsOfPixel(pixel, iteration);
            if (observer) observer->beginPixel(thread, pixel, pathCount);
            // The per-pixel timers cover the pixel's camera paths only: what a pixel costs whatever its rays
            // (rounding, accumulating) is the fixed cost of an iteration, not a cost per camera path.
            const bool timePixel = settings_.timePixels && pathCount > 0;
            const Clock::time_point pixelStart = timePixel ? Clock::now() : Clock::time_point();
            const double pixelCpuStart = timePixel ? threadCpuSeconds() : 0.0;
            const double pixelMergeBefore = tally.camera.mergeSeconds;
            double pixelSum = 0.0;
            for (int path = 0; path < pathCount; ++path) {
                PathRng rng(settings_.seed, static_cast<uint64_t>(iteration), RngRole::CameraPath,
                            (static_cast<uint64_t>(pixel) << 32) | static_cast<uint64_t>(path));
                const double jitterX = rng.uniform(), jitterY = rng.uniform();
                const Ray primary = camera_.generateRay((pixel % width) + jitterX, (pixel / width) + jitterY);
                double pathSum;
                if (observer) {
                    pathSum = traceCameraPath(
                        geometry_, grid_, merge_, primary, rng, tally.camera, lightPathCount,
                        [&](uint32_t lightPath, double value) {
                            observer->addContribution(thread, lightPath, value);
                        },
                        [&](double value) { observer->addToCameraPath(thread, value); });
                    observer->endCameraPath(thread);
                } else {
                    pathSum = traceCameraPath(
                        geometry_, grid_, merge_, primary, rng, tally.camera, lightPathCount,
                        [](uint32_t, double) {}, [](double) {});
                }
                // L(c) = (1/N_L) sum_i F(l_i, c).
                pixelSum += pathSum * inverseLightPaths;
            }
            if (timePixel) {
                // The pixel's thread CPU time, which a busy machine does not inflate (less what reading the
                // clock costs), split between camera paths and merging as the phase timers split its elapsed
                // time.
                const double pixelSeconds = secondsBetween(pixelStart, Clock::now());
                const double pixelCpu = std::max(0.0, threadCpuSeconds() - pixelCpuStart - cpuClockCost_);
                const double pixelMerge = tally.camera.mergeSeconds - pixelMergeBefore;
                const double share = pixelSeconds > 0 ? std::min(1.0, pixelMerge / pixelSeconds) : 0.0;
                accumulators_.mergeSeconds[pixel] += pixelCpu * share;
                accumulators_.cameraSeconds[pixel] += pixelCpu * (1 - share);
            }
            if (observer) observer->endPixel(thread, pixel);
            tally.cameraPaths += pathCount;
            accumulators_.pathLuminanceSum[pixel] += pixelSum;
            accumulators_.cameraPathCount[pixel] += pathCount;
            // I(p) = (1/N_C(p)) sum_j L(c_j), recorded where the pixel had camera paths.
            if (pathCount > 0) {
                const double estimate = pixelSum / pathCount;
                accumulators_.iterationEstimate[pixel].add(estimate);
                accumulators_.pathEstimate[pixel].add(estimate, pathCount);
                accumulators_
                    .batchEstimate[static_cast<size_t>(run_schema::varianceBatchOf(iteration)) * pixelCount + pixel]
                    .add(estimate, pathCount);
            }
        }
        // The job's CPU time is split between T_C and T_M as its phase timers split it.
        const double jobSeconds = secondsBetween(jobStart, Clock::now());
        const double jobMergeSeconds = tally.camera.mergeSeconds - mergeBefore;
        const double jobCpuSeconds = threadCpuSeconds() - cpuStart;
        const double mergeShare = jobSeconds > 0 ? std::min(1.0, jobMergeSeconds / jobSeconds) : 0.0;
        tally.cameraSeconds += jobSeconds - jobMergeSeconds;
        tally.cameraCpuSeconds += jobCpuSeconds * (1 - mergeShare);
        tally.mergeCpuSeconds += jobCpuSeconds * mergeShare;
    });

    // Sum the per-thread timers and counters.
    IterationRecord record;
    record.iteration = iteration;
    record.lightSeconds = gridSeconds;
    record.lightCpuSeconds = gridCpuSeconds;
    for (const ThreadTally& tally : tallies) {
        record.lightSeconds += tally.lightSeconds;
        record.lightCpuSeconds += tally.lightCpuSeconds;
        record.cameraCpuSeconds += tally.cameraCpuSeconds;
        record.mergeCpuSeconds += tally.mergeCpuSeconds;
        record.cameraSeconds += tally.cameraSeconds;
        record.mergeSeconds += tally.camera.mergeSeconds;
        record.lightRays += tally.light.rays;
        record.photons += tally.light.photons;
        record.cameraPaths += tally.cameraPaths;
        record.cameraRays += tally.camera.rays;
        record.shadowRays += tally.camera.shadowRays;
        record.queries += tally.camera.queries;
        record.photonsTested += tally.camera.photonsTested;
        record.photonsFound += tally.camera.photonsFound;
    }
    record.wallSeconds = secondsBetween(wallStart, Clock::now());
    return record;
}

}  // namespace bdpm
