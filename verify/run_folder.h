// Reading a verifier run folder (only what bdpm wrote) and checking that every render is what its role in
// the profile says: a folder that does not match is an input error naming it.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "ref/io/exr_io.h"
#include "ref/io/json.h"
#include "ref/optimiser/fixed_cost.h"
#include "ref/optimiser/paper_formulas.h"
#include "verify/statistics.h"

namespace bdpm::verify {

// OUT/profile.json.
struct Manifest {
    std::string profile, scene;
    unsigned seed = 0;
    std::vector<double> radii, paperSweep, fractionalSweep;
    double eps = 0;
};
Manifest loadManifest(const std::string& out);

// One iteration as render.json records it.
struct IterationTime {
    int iteration = 0;
    double cpu = 0;    // cpu_L + cpu_C + cpu_M: thread CPU time of the phases, summed over threads
    double phase = 0;  // T_L + T_C + T_M: the phase timers
    double wall = 0;
    double cpuLight = 0, cpuCamera = 0, cpuMerge = 0;
};

// The image of a render after `iterations` of its iterations, and what they cost.
struct CheckpointData {
    int iterations = 0;
    double cpuSeconds = 0, wallSeconds = 0;
    std::vector<float> mean;
};

// What one render wrote: render.exr, render.json and (if asked) checkpoints.exr, checked for NaN and sizes.
struct RenderRun {
    std::string folder, name;
    int width = 0, height = 0;
    std::vector<float> mean, meanStderr, cameraPaths, cameraPathsTarget, objectId;
    std::vector<std::vector<float>> batchVariance;  // one map per variance batch
    std::vector<std::string> objects;
    double lightPaths = 0, radiusFraction = 0, meanRaysTarget = 0;
    double seed = 0;
    std::string rounding, scene, cameraMap;
    std::vector<IterationTime> iterations;
    std::vector<CheckpointData> checkpoints;

    // Per iteration, averaged: camera paths, camera rays, shadow rays, grid queries, photons tested.
    std::vector<double> counters;
    // The work of the camera and merge phases as counted-work models it: camera rays (the shadow rays and
    // queries go with them, about one each per path, too alike across renders to tell apart) and photons
    // tested (which grow with N_L).
    static constexpr size_t kCounters = 2;
    std::vector<double> meanCounters() const { return {counters[1], counters[4]}; }

    bool valid(size_t p) const { return objectId[p] >= 0 && cameraPaths[p] > 0; }
    // The measured variance of one iteration's worth of pixel p: the mean of its batch variances.
    double variance(size_t p) const;
};
RenderRun loadRender(const std::string& folder, bool withCheckpoints);

// The mean over the masked pixels of the measured variance, with its leave-one-batch-out replicates.
Replicated maskedVariance(const RenderRun& run, const std::vector<char>& mask);
// The mean CPU time per iteration (cpu_L + cpu_C + cpu_M), with replicates that leave out the iterations of
// one variance batch; and the same of one phase (0 = light, 1 = camera, 2 = merge).
Replicated cpuPerIteration(const RenderRun& run);
Replicated phaseCpuPerIteration(const RenderRun& run, int phase);

// Everything of one radius that the claims need.
struct RadiusRun {
    double radius = 0;
    std::string dir;
    ExrImage coeffs, checkCoeffs;  // the estimate that chose the rays; the independent one that predicts
    std::vector<double> A, B;    // the coefficients that chose the rays (coeffs smoothed as timing.json says)
    TimingSums chosenSums;       // the time sums that chose the rays (timing/timing.json)
    double lightPathsLow = 0;    // N_L of the low-N_L timing runs
    std::vector<double> tC, tM;  // per-pixel times t_C(p), t_M(p) (timing/timing.exr)
    Json optimal;                // optimal/optimal.json
    std::map<double, Json> optimalAt;  // opt_ncN/optimal.json for every n_C of the sweeps
    std::map<std::string, RenderRun> renders;
    RenderRun converged;
    std::vector<std::string> objects;

    const RenderRun& render(const std::string& name) const;
};
// Throws InputError naming the file when an input is missing or malformed or a render does not match its
// role (N_L, camera map, rounding, radius, seed, scene, mean rays; the optimal map equal to (5)).
RadiusRun loadRadius(const std::string& out, const Manifest& manifest, double radius);

// The time sums re-measured by the interleaved timing members (the paper's section 5 on the renders'
// clock, with the fixed cost per iteration of ref/optimiser/fixed_cost.h), with leave-one-batch-out
// replicates; Abar, Bbar are the chosen coefficients'.
struct ReplicatedSums {
    FixedCostTimingSums value;
    std::vector<FixedCostTimingSums> replicates;
    // The sums of replicate b (-1: the values) with the fixed cost folded in at n_C [Eq. (2')].
    TimingSums at(int replicate, double meanCameraRays) const;
    // The paper's sums of replicate b, without the fixed cost.
    const TimingSums& paper(int replicate) const;
    double fixedTime(int replicate) const;
    size_t count() const { return replicates.size(); }
};
ReplicatedSums remeasuredSums(const RadiusRun& run);

}  // namespace bdpm::verify
