// Synthetic verifier run folders: a model renderer whose every render has the variance (D) gives and the
// time the extended model (2') gives, written in the layout `bdpm-verify run` writes, so that the verifier's
// claims can be checked against a known truth and then broken one at a time.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "ref/optimiser/paper_formulas.h"

namespace bdpm::fixture {

// One render of the set before it is written: its truth and what bdpm would have recorded.
struct Member {
    std::string name, rounding, role;
    double lightPaths = 0, meanRays = 0;
    std::vector<double> target;                        // N_C(p) asked for
    std::vector<double> used;                          // camera paths per iteration, averaged
    std::vector<double> variance;                      // the true variance of one iteration's worth
    double cpuLight = 0, cpuCamera = 0, cpuMerge = 0;  // per iteration
    double counters[5] = {0, 0, 0, 0, 0};  // camera paths, camera rays, shadow rays, queries, tested
    int iterations = 256;
};

// One radius: the truth of the scene and the renders of the set.
struct RadiusData {
    double radius = 0.0083;
    std::vector<double> V, B, C, tC, tM, query, luminance;  // per pixel; query: the per-query cost q(p)
    std::vector<double> checkScale;                         // multiplies V and B of the independent estimate
    std::vector<double> checkLightTermScale;                // multiplies its C
    std::vector<float> objectId;
    TimingSums sums;  // the truth's sums (with the query cost in hat(X t_C))
    double fixedCameraTime = 2e-4, fixedLightTime = 5e-5;
    double lightPathTime = 1e-6;
    std::vector<Member> members;
    Member& member(const std::string& name);
};

struct RunOptions {
    int size = 32;
    bool twoRadii = false;
    bool lightTerm = false;    // C large in a patch of the walls (so that claim 1c is judged)
    double batchNoise = 0.02;  // log-normal noise of each batch's variance per pixel
    double timeNoise = 0.002;  // log-normal noise of each iteration's CPU time
    unsigned seed = 1;
};

struct Run {
    RunOptions options;
    std::vector<RadiusData> radii;
};

// The consistent experiment: every claim holds (1c and 6 aside, which need options).
Run makeRun(const RunOptions& options);
// Writes the run folder out (replacing it).
void writeRun(const Run& run, const std::string& out);

// Helpers for breaking a member.
void scaleVariance(Member& member, double factor);
void scaleTime(Member& member, double factor);

}  // namespace bdpm::fixture
