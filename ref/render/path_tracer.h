// Ground truth that is not BDPM: a path tracer with next-event estimation to the point light.
// Used only for reference images and for tests.
#pragma once

#include <cstdint>
#include <vector>

#include "ref/camera/pinhole.h"
#include "ref/core/rng.h"
#include "ref/render/thread_pool.h"
#include "ref/scene/scene_geometry.h"
#include "ref/statistics/running_stats.h"

namespace bdpm {

// A cache line of its own: each thread counts into its own in the hot loop (no false sharing).
struct alignas(64) ReferenceCounters {
    uint64_t rays = 0;
};

// Radiance of one path through the image point (x, y): direct light by a shadow ray at every vertex,
// Russian roulette with the albedo (which keeps the throughput at exactly 1 for Lambert surfaces).
double tracePath(const SceneGeometry& geometry, const PinholeModel& camera, double x, double y, PathRng& rng,
                 ReferenceCounters& counters);

class PathTracer {
public:
    PathTracer(const SceneGeometry& geometry, uint64_t seed, ThreadPool& pool);

    // Adds samplesPerPixel paths to every pixel (samples numbered on from those already taken).
    ReferenceCounters renderPass(int samplesPerPixel);

    // Per-pixel statistics of the one-path estimates.
    const std::vector<RunningStats>& pixels() const { return pixels_; }
    int samplesTaken() const { return samplesTaken_; }

private:
    const SceneGeometry& geometry_;
    uint64_t seed_;
    ThreadPool& pool_;
    PinholeModel camera_;
    std::vector<RunningStats> pixels_;
    int samplesTaken_ = 0;
};

}  // namespace bdpm
