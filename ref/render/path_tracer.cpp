#include "ref/render/path_tracer.h"

#include <algorithm>

#include "ref/core/sampling.h"
#include "ref/light/direct_light.h"

namespace bdpm {
namespace {

// Paths are cut here only as a safety net; survival to this depth has probability rho^depth.
constexpr int kMaxReferenceDepth = 256;
constexpr int kPixelsPerJob = 32;

}  // namespace

double tracePath(const SceneGeometry& geometry, const PinholeModel& camera, double x, double y, PathRng& rng,
                 ReferenceCounters& counters) {
    Ray ray = camera.generateRay(x, y);
    double radiance = 0.0;
    for (int depth = 0; depth < kMaxReferenceDepth; ++depth) {
        ++counters.rays;
        SurfacePoint surface;
        if (!geometry.intersect(ray, surface)) break;
        // Next-event estimation: the point light seen from x, if on the front side and unoccluded.
        radiance += directRadiance(geometry, surface, counters.rays);
        // Russian roulette with the albedo, then a cosine-weighted bounce: throughput stays 1.
        const double survive = rng.uniform();
        const double u0 = rng.uniform(), u1 = rng.uniform();
        if (survive >= surface.albedo) break;
        ray = diffuseBounce(surface, u0, u1);
    }
    return radiance;
}

PathTracer::PathTracer(const SceneGeometry& geometry, uint64_t seed, ThreadPool& pool)
    : geometry_(geometry),
      seed_(seed),
      pool_(pool),
      camera_(geometry.scene().camera),
      pixels_(geometry.scene().pixelCount()) {}

ReferenceCounters PathTracer::renderPass(int samplesPerPixel) {
    const int width = geometry_.scene().camera.width;
    const int pixelCount = geometry_.scene().pixelCount();
    std::vector<ReferenceCounters> tallies(pool_.threadCount());
    const size_t jobs = (pixelCount + kPixelsPerJob - 1) / kPixelsPerJob;
    pool_.run(jobs, [&](size_t job, int thread) {
        const int firstPixel = static_cast<int>(job) * kPixelsPerJob;
        const int endPixel = std::min(pixelCount, firstPixel + kPixelsPerJob);
        for (int pixel = firstPixel; pixel < endPixel; ++pixel) {
            for (int sample = samplesTaken_; sample < samplesTaken_ + samplesPerPixel; ++sample) {
                PathRng rng(seed_, static_cast<uint64_t>(sample), RngRole::ReferencePath,
                            static_cast<uint64_t>(pixel));
                const double jitterX = rng.uniform(), jitterY = rng.uniform();
                pixels_[pixel].add(tracePath(geometry_, camera_, (pixel % width) + jitterX,
                                             (pixel / width) + jitterY, rng, tallies[thread]));
            }
        }
    });
    samplesTaken_ += samplesPerPixel;
    ReferenceCounters total;
    for (const ReferenceCounters& tally : tallies) total.rays += tally.rays;
    return total;
}

}  // namespace bdpm
