// Light paths (FMCRT, forward) [paper_notes.md section 1, "Light paths"]: photons at every surface hit.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "ref/photon/photon.h"
#include "ref/scene/scene_geometry.h"

namespace bdpm {

// Safety net only: with Russian roulette at rho <= 0.9 a path this long has probability < 1e-11.
constexpr int kMaxLightPathDepth = 256;

struct LightTraceCounters {
    uint64_t rays = 0;
    uint64_t photons = 0;
};

// Traces light paths [firstPath, firstPath + pathCount) of the iteration and appends their photons
// in path order. Each path starts at the point light with power Phi, leaves a photon at every hit
// (generation 1 at the first) and survives each bounce with probability rho, power unchanged. One path at a
// time, one ray at a time: the reference.
void traceLightPaths(const SceneGeometry& geometry, uint64_t seed, uint64_t iteration, uint32_t firstPath,
                     uint32_t pathCount, std::vector<Photon>& photons, LightTraceCounters& counters);

// The same photons, in the same order, bit for bit, with the paths advanced together one bounce at a time
// and their rays cast in packets (a wavefront).
void traceLightPathsAsWavefront(const SceneGeometry& geometry, uint64_t seed, uint64_t iteration,
                                uint32_t firstPath, uint32_t pathCount, std::vector<Photon>& photons,
                                LightTraceCounters& counters);

// Reserves the calling thread's wavefront buffers (kept across calls) for calls of up to pathCount paths
// leaving up to photonCount photons, so that the thread's first call grows none of them.
void reserveLightWavefront(uint32_t pathCount, size_t photonCount);

}  // namespace bdpm
