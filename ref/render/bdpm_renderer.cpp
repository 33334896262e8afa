#include "ref/render/bdpm_renderer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "ref/core/thread_cpu_clock.h"
#include "ref/render/phase_timer.h"

namespace bdpm {
namespace {

using Clock = std::chrono::steady_clock;

double secondsBetween(Clock::time_point start, Clock::time_point end) {
    return std::chrono::duration<double>(end - start).count();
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

constexpr uint32_t kLightPathsPerJob = BdpmRenderer::kLightPathsPerJob;

// One cache line per thread at least: the threads write their own tallies in the hot loops, and two tallies
// on one line made an identical render up to 35 % slower, depending on where the allocation fell.
struct alignas(64) ThreadTally {
    PhaseTimer light, camera, merge;
    ThreadClock clock;
    LightTraceCounters lightCounters;
    CameraTraceCounters cameraCounters;
    uint64_t cameraPaths = 0;
};

// Adds to each pixel of the job its share of the job's camera time: its closest-hit rays times the job's CPU
// time per closest-hit ray (the time outside the shadow stages: primary rays, bounces, hit points, merge
// vertices) plus its shadow rays times the shadow stages' time per shadow ray.
void apportionCameraTime(const CameraJob& job, int firstPixel, std::vector<double>& cameraSeconds) {
    uint64_t rays = 0, shadowRays = 0;
    for (size_t k = 0; k < job.pixelRays.size(); ++k) {
        rays += job.pixelRays[k];
        shadowRays += job.pixelShadowRays[k];
    }
    const double shadowSeconds = std::max(0.0, job.shadowCpuSeconds);
    const double hitSeconds = std::max(0.0, job.cpuSeconds - shadowSeconds);
    const double perRay = rays > 0 ? hitSeconds / static_cast<double>(rays) : 0.0;
    const double perShadowRay = shadowRays > 0 ? shadowSeconds / static_cast<double>(shadowRays) : 0.0;
    for (size_t k = 0; k < job.pixelRays.size(); ++k)
        cameraSeconds[firstPixel + k] += perRay * job.pixelRays[k] + perShadowRay * job.pixelShadowRays[k];
}

// A box that holds every photon: they lie on the scene's triangles, at hit points computed with a few
// roundings, so the scene's box widened by 2^-20 of its size and 64 ulps of its coordinates.
Bounds3 photonBox(const Scene& scene) {
    Bounds3 box = scene.bounds();
    if (box.empty()) return box;
    const double magnitude = maxComponent(componentMax(absolute(box.lower), absolute(box.upper)));
    const double margin =
        0x1p-20 * box.largestEdge() + 64 * std::numeric_limits<double>::epsilon() * magnitude;
    box.lower = box.lower - Vec3(margin, margin, margin);
    box.upper = box.upper + Vec3(margin, margin, margin);
    return box;
}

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
    // One frame for every iteration's grid, so that the light jobs key their photons (photon_grid.h, Frame).
    gridFrame_ = PhotonGrid::frameAround(photonBox(geometry.scene()), merge_.radius);
    accumulators_.reset(pixelCount);
    // The paper's rounding gives each pixel the same N_C in every iteration: rounded once, here.
    if (settings_.rounding == RoundingRule::Paper)
        for (double cameraRays : settings_.cameraRays)
            paperPathCounts_.push_back(static_cast<int>(paperRound(cameraRays)));
    if (settings_.timePixels) cpuClockCost_ = measureCpuClockCost();
    // The camera buffers' steady size, reserved now so the first iteration does not pay for their growth: a
    // job's paths with up to BDD + 1 merges each.
    const int jobPixels = pixelsPerJob(settings_.timePixels);
    const size_t pathsPerJob = largestJobCameraPaths(settings_.cameraRays, jobPixels);
    // Likewise the photon buffers, so few chunks grow in the first iteration.
    const double photonsPerPath = reservedPhotonsPerLightPath(geometry.scene());
    const size_t lightJobs = (settings_.lightPathCount + kLightPathsPerJob - 1) / kLightPathsPerJob;
    photonChunks_.resize(lightJobs);
    photonKeys_.resize(lightJobs);
    chunkInFrame_.resize(lightJobs);
    size_t expectedPhotons = 0;
    for (size_t job = 0; job < lightJobs; ++job) {
        const uint32_t paths = std::min(
            kLightPathsPerJob, settings_.lightPathCount - static_cast<uint32_t>(job) * kLightPathsPerJob);
        const size_t photons = static_cast<size_t>(paths * photonsPerPath);
        photonChunks_[job].resize(photons);  // touched now, then emptied: the capacity stays
        photonChunks_[job].clear();
        photonKeys_[job].resize(photons);
        photonKeys_[job].clear();
        expectedPhotons += photons;
    }
    grid_.reserve(expectedPhotons, static_cast<size_t>(pool_.threadCount()));
    // And each thread's light wavefront, which would otherwise grow its buffers in the first iteration (its
    // light phase took twice the CPU of a steady one on 2 threads).
    if (settings_.pipeline == RenderPipeline::Wavefront) {
        const uint32_t lightPathsPerJob = std::min(kLightPathsPerJob, settings_.lightPathCount);
        const size_t photonsPerJob = static_cast<size_t>(lightPathsPerJob * photonsPerPath);
        pool_.runOnEveryThread([&](int) { reserveLightWavefront(lightPathsPerJob, photonsPerJob); });
    }
    cameraJobs_.resize(pool_.threadCount());
    for (CameraJob& job : cameraJobs_)
        job.reserve(pathsPerJob, static_cast<size_t>(jobPixels), settings_.diffuseDepth,
                    settings_.pipeline == RenderPipeline::Wavefront);
}

void BdpmRenderer::traceCameraPathsOneByOne(int iteration, int firstPixel, CameraJob& job,
                                            CameraTraceCounters& counters) {
    const int width = geometry_.scene().camera.width;
    job.merges.clear();
    job.pathMergeEnd.clear();
    job.pathDirect.clear();
    for (size_t k = 0; k < job.pixelPathCount.size(); ++k) {
        const int pixel = firstPixel + static_cast<int>(k);
        const int pathCount = job.pixelPathCount[k];
        // The per-pixel timers cover the pixel's camera paths (here) and its queries (in the merge step) in
        // thread CPU time, which a busy machine does not inflate, less what reading the clock costs; what a
        // pixel costs whatever its rays (rounding, accumulating) is the iteration's fixed cost.
        const bool timePixel = settings_.timePixels && pathCount > 0;
        const double pixelStart = timePixel ? threadCpuSeconds() : 0.0;
        for (int path = 0; path < pathCount; ++path) {
            CameraPathStart start =
                startCameraPath(camera_, width, settings_.seed, static_cast<uint64_t>(iteration), pixel,
                                static_cast<uint32_t>(path));
            job.pathDirect.push_back(
                traceCameraVertices(geometry_, merge_, start.ray, start.rng, counters, job.merges));
            job.pathMergeEnd.push_back(static_cast<uint32_t>(job.merges.size()));
        }
        if (timePixel)
            accumulators_.cameraSeconds[pixel] +=
                std::max(0.0, threadCpuSeconds() - pixelStart - cpuClockCost_);
    }
}

size_t BdpmRenderer::largestJobCameraPaths(const std::vector<double>& cameraRays, int pixelsPerJob) {
    // Each pixel rounds up at most to ceil(N_C(p)), and the paper's rounding to at least 1.
    size_t largest = 0;
    const size_t jobPixels = static_cast<size_t>(pixelsPerJob);
    for (size_t first = 0; first < cameraRays.size(); first += jobPixels) {
        size_t paths = 0;
        for (size_t p = first; p < std::min(cameraRays.size(), first + jobPixels); ++p)
            paths += static_cast<size_t>(std::max(1.0, std::ceil(cameraRays[p])));
        largest = std::max(largest, paths);
    }
    return largest;
}

double BdpmRenderer::reservedPhotonsPerLightPath(const Scene& scene) {
    // A light path leaves on average at most 1 / (1 - rho_max) photons (every bounce survives with
    // probability rho), capped at 8; with a margin of 10 %.
    return kPhotonMargin * std::min(8.0, 1.0 / (1.0 - std::min(scene.largestAlbedo(), 0.875)));
}

int BdpmRenderer::cameraPathsOfPixel(int pixelIndex, int iteration) const {
    if (!paperPathCounts_.empty()) return paperPathCounts_[pixelIndex];
    return static_cast<int>(roundCameraRays(settings_.rounding, settings_.cameraRays[pixelIndex],
                                            settings_.seed, static_cast<uint64_t>(iteration),
                                            static_cast<uint64_t>(pixelIndex)));
}

IterationRecord BdpmRenderer::renderIteration(int iteration, ContributionObserver* observer) {
    const Clock::time_point wallStart = Clock::now();
    const Scene& scene = geometry_.scene();
    std::vector<ThreadTally> tallies(pool_.threadCount());
    IterationProgress& progress = pool_.iterationProgress();
    progress.beginIteration(iteration);

    // Light paths: fixed chunks of paths, photons in path order.
    const uint32_t lightPathCount = settings_.lightPathCount;
    const size_t lightJobs = (lightPathCount + kLightPathsPerJob - 1) / kLightPathsPerJob;
    photonChunks_.resize(lightJobs);
    photonKeys_.resize(lightJobs);
    chunkInFrame_.resize(lightJobs);
    // Each run of the pool has its number, so that a thread's timers chain only within one run.
    uint64_t run = 1;
    progress.beginPhase(IterationProgress::Phase::LightPaths, lightJobs);
    pool_.runInBlocks(lightJobs, [&](size_t job, int thread) {
        ThreadTally& tally = tallies[thread];
        tally.light.time(tally.clock, run, [&] {
            const uint32_t first = static_cast<uint32_t>(job) * kLightPathsPerJob;
            const uint32_t count = std::min(kLightPathsPerJob, lightPathCount - first);
            photonChunks_[job].clear();
            if (settings_.pipeline == RenderPipeline::Wavefront)
                traceLightPathsAsWavefront(geometry_, settings_.seed, static_cast<uint64_t>(iteration), first,
                                           count, photonChunks_[job], tally.lightCounters);
            else
                traceLightPaths(geometry_, settings_.seed, static_cast<uint64_t>(iteration), first, count,
                                photonChunks_[job], tally.lightCounters);
            // The photons' cells, while the chunk is in this core's cache.
            chunkInFrame_[job] = PhotonGrid::cellKeys(gridFrame_, photonChunks_[job], photonKeys_[job]);
        });
        progress.finishJob();
    });

    // Photon grid over all photons of the iteration, one part per thread (part of T_L).
    const ParallelFor parallelFor = [&](size_t partCount, const std::function<void(size_t)>& body) {
        ++run;
        pool_.runInBlocks(partCount, [&](size_t part, int thread) {
            ThreadTally& tally = tallies[thread];
            tally.light.time(tally.clock, run, [&] { body(part); });
        });
    };
    progress.beginPhase(IterationProgress::Phase::PhotonGrid, 0);
    // In the fixed frame from the keys; should a photon fall outside the frame, in the frame of the photons'
    // own bounds (the result differs only in the cells, so the image only in the order of its sums).
    const size_t parts = static_cast<size_t>(pool_.threadCount());
    if (std::all_of(chunkInFrame_.begin(), chunkInFrame_.end(), [](uint8_t inFrame) { return inFrame != 0; }))
        grid_.build(photonChunks_, photonKeys_, gridFrame_, parts, parallelFor);
    else
        grid_.build(photonChunks_, merge_.radius, parts, parallelFor);

    // Camera paths and merging, a job of pixels at a time: first every camera path of the job up to its merge
    // vertices (T_C), then the grid queries in pixel and path order (T_M). The jobs run in blocks, so that a
    // pixel's accumulators stay with one core from iteration to iteration: with jobs handed out one at a
    // time, half of them were lines the other core had written (a load of one costs 87-132 ns here, against
    // 17-20 from this core's L3; paper_notes.md section 8).
    const int pixelCount = scene.pixelCount();
    const bool timePixels = settings_.timePixels;
    const bool asWavefront = settings_.pipeline == RenderPipeline::Wavefront;
    const double inverseLightPaths = 1.0 / static_cast<double>(lightPathCount);
    const int jobPixels = pixelsPerJob(timePixels);
    const size_t cameraJobs = (pixelCount + jobPixels - 1) / jobPixels;
    // The variance batch this iteration's estimates go into (a permutation of its block of 32: once, not
    // per job).
    const size_t batch = static_cast<size_t>(run_schema::varianceBatchOf(iteration));
    progress.beginPhase(IterationProgress::Phase::CameraPaths, cameraJobs);
    ++run;
    pool_.runInBlocks(cameraJobs, [&](size_t job, int thread) {
        ThreadTally& tally = tallies[thread];
        CameraJob& paths = cameraJobs_[thread];
        const int firstPixel = static_cast<int>(job) * jobPixels;
        const int endPixel = std::min(pixelCount, firstPixel + jobPixels);
        tally.camera.time(tally.clock, run, [&] {
            paths.pixelPathCount.clear();
            for (int pixel = firstPixel; pixel < endPixel; ++pixel)
                paths.pixelPathCount.push_back(cameraPathsOfPixel(pixel, iteration));
            paths.pixelSum.resize(paths.pixelPathCount.size());
            if (asWavefront)
                traceCameraJob(geometry_, merge_, camera_, settings_.seed, static_cast<uint64_t>(iteration),
                               firstPixel, timePixels, paths, tally.cameraCounters);
            else
                traceCameraPathsOneByOne(iteration, firstPixel, paths, tally.cameraCounters);
        });
        // The wavefront's t_C(p) from counted work: a pixel's rays cross the job in packets with other
        // pixels' rays, so they cannot be clocked one pixel at a time. Each pixel takes its closest-hit and
        // its shadow rays times the job's measured thread CPU time per ray of each kind.
        if (timePixels && asWavefront) {
            apportionCameraTime(paths, firstPixel, accumulators_.cameraSeconds);
            tally.clock.run = 0;  // the merge's stretch starts after this untimed one
        }
        tally.merge.time(tally.clock, run, [&] {
            const bool directByShadowRay = merge_.directLight == DirectLight::NextEvent;
            size_t path = 0;
            uint32_t merge = 0;
            // Only the wavefront runs ahead: with it the one-path renderer's merge cost steps down at the 3
            // MB grid, a change in the time per unit of work between N_L* and 3 N_L* that the paper's time
            // model (2) does not have and claim 4b saw (paper_notes.md section 8).
            MergeLookahead lookahead(grid_, paths.merges,
                                     asWavefront && MergeLookahead::worthRunningAhead(grid_));
            for (int pixel = firstPixel; pixel < endPixel; ++pixel) {
                const int pathCount = paths.pixelPathCount[pixel - firstPixel];
                if (observer) observer->beginPixel(thread, pixel, pathCount);
                const bool timePixel = timePixels && pathCount > 0;
                const double pixelStart = timePixel ? threadCpuSeconds() : 0.0;
                double pixelSum = 0.0;
                for (int k = 0; k < pathCount; ++k, ++path) {
                    // sum_i F(l_i, c): the direct light is a part of every F(l_i, c) alike.
                    const double direct = paths.pathDirect[path];
                    double pathSum = lightPathCount * direct;
                    if (observer && directByShadowRay) observer->addToCameraPath(thread, direct);
                    for (; merge < paths.pathMergeEnd[path]; ++merge) {
                        const PhotonGrid::Cells cells = lookahead.cells(merge);
                        if (observer) {
                            pathSum +=
                                mergeAtVertex(grid_, cells, merge_, paths.merges[merge], tally.cameraCounters,
                                              [&](uint32_t lightPath, double value) {
                                                  observer->addContribution(thread, lightPath, value);
                                              });
                        } else {
                            pathSum += mergeAtVertex(grid_, cells, merge_, paths.merges[merge],
                                                     tally.cameraCounters, [](uint32_t, double) {});
                        }
                    }
                    if (observer) observer->endCameraPath(thread);
                    // L(c) = (1/N_L) sum_i F(l_i, c).
                    pixelSum += pathSum * inverseLightPaths;
                }
                if (timePixel)
                    accumulators_.mergeSeconds[pixel] +=
                        std::max(0.0, threadCpuSeconds() - pixelStart - cpuClockCost_);
                if (observer) observer->endPixel(thread, pixel);
                tally.cameraPaths += pathCount;
                paths.pixelSum[pixel - firstPixel] = pixelSum;
            }
            // The job's pixels into the accumulators, in a loop of their own: without the queries between
            // them, the divisions and the stores of different pixels overlap.
            for (int pixel = firstPixel; pixel < endPixel; ++pixel) {
                const int pathCount = paths.pixelPathCount[pixel - firstPixel];
                const double pixelSum = paths.pixelSum[pixel - firstPixel];
                accumulators_.pathLuminanceSum[pixel] += pixelSum;
                accumulators_.cameraPathCount[pixel] += pathCount;
                // I(p) = (1/N_C(p)) sum_j L(c_j), recorded where the pixel had camera paths.
                if (pathCount > 0) {
                    const double estimate = pixelSum / pathCount;
                    accumulators_.iterationEstimate[pixel].add(estimate);
                    accumulators_.pathEstimate[pixel].add(estimate, pathCount);
                    accumulators_.batchEstimate[batch * pixelCount + pixel].add(estimate, pathCount);
                }
            }
        });
        progress.finishJob();
    });
    progress.endIteration();

    // Sum the per-thread timers and counters.
    IterationRecord record;
    record.iteration = iteration;
    for (const ThreadTally& tally : tallies) {
        record.lightSeconds += tally.light.wall;
        record.cameraSeconds += tally.camera.wall;
        record.mergeSeconds += tally.merge.wall;
        record.lightCpuSeconds += tally.light.cpu;
        record.cameraCpuSeconds += tally.camera.cpu;
        record.mergeCpuSeconds += tally.merge.cpu;
        record.lightRays += tally.lightCounters.rays;
        record.photons += tally.lightCounters.photons;
        record.cameraPaths += tally.cameraPaths;
        record.cameraRays += tally.cameraCounters.rays;
        record.shadowRays += tally.cameraCounters.shadowRays;
        record.queries += tally.cameraCounters.queries;
        record.photonsTested += tally.cameraCounters.photonsTested;
        record.photonsFound += tally.cameraCounters.photonsFound;
    }
    record.wallSeconds = secondsBetween(wallStart, Clock::now());
    return record;
}

}  // namespace bdpm
