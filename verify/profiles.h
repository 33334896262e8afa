// The verifier's profiles: every size of an experiment, in one declared table (profiles.cpp), chosen before
// any run is seen so that the claims can decide (paper_notes.md 5.1, "Budgets").
#pragma once

#include <string>
#include <vector>

namespace bdpm::verify {

struct Profile {
    std::string name;
    int width = 64, height = 64;
    std::vector<double> radii;  // fractions of the scene size
    // The two coefficient estimates (bdpm estimate), each.
    int estimateIterations = 640, estimateLightPaths = 10000, estimateCameraPaths = 16;
    // The time sums that choose the rays (bdpm timing): iterations of each run, N_L, mean rays.
    int timingIterations = 8, timingLightPaths = 10000;
    double timingMeanRays = 10;
    // bdpm optimize: (1 + eps) sigma_inf and the paper's bounds of n_C.
    double eps = 0.1, ncMin = 5, ncMax = 50;
    std::vector<double> paperSweep = {5, 10, 20, 50};          // paper rounding (claims 2, 4, 5, 8)
    std::vector<double> fractionalSweep = {0.5, 1, 2, 5, 50};  // fractional allocation (claims 3, 5b)
    // The render set: each member gets about this much CPU time, as (2) predicts, in whole batches.
    double memberCpuSeconds = 6;
    // At least 4 iterations in each of the 32 batches. At most 16384, which bounds the records of a member with
    // cheap iterations; 4096 before, which capped the ci profile's nc0.5 members below their budget.
    int minIterations = 128, maxIterations = 16384;
    // The noise reference (a long render of the optimal rays) and the path tracer.
    double convergedCpuSeconds = 40;
    int referenceSamples = 2048;
    int threads = 2;
    std::string direct = "shadow";   // direct light at x_1..x_BDD: where C/N_L is negligible
    std::string pipeline = "paths";  // bdpm --pipeline: the one-path renderer the time model was validated on
    int smoothRadius = 2;            // coefficient smoothing before (5) (paper_notes.md section 5)
    double smoothTolerance = 2;
};

// The profiles "ci", "default", "paper"; throws InputError for another name.
Profile profileByName(const std::string& name);
const std::vector<Profile>& profileTable();

}  // namespace bdpm::verify
