// The choice of the rays of one BDPM iteration (paper Sec. 4-5, paper_notes.md 2.5-2.7): the time sums from
// timing runs, then n_C for (1 + eps) times the limiting noise, N_L from (6), and the camera-ray map (5).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "ref/optimiser/paper_formulas.h"

namespace bdpm {

// One timing run of paper_notes.md 2.6: N_C(p) = k X(p) camera paths (X = A or B, stochastically rounded),
// N_L light paths per iteration, the partial times summed over its iterations.
struct TimingRun {
    double cameraTime = 0.0;      // T_C, seconds
    double mergeTime = 0.0;       // T_M, seconds
    double lightTime = 0.0;       // T_L, seconds
    double rayScale = 0.0;        // k_A or k_B, rays per unit of X (1/radiance^2)
    double lightPathCount = 0.0;  // N_L per iteration
    double iterationCount = 1.0;  // iterations the times are summed over
};

// [Eq. (2), Sec. 5] t_L = T_L / (N_L K).
double lightPathTimeFromRun(double lightTime, double lightPathCount, double iterationCount);
// [Eq. (2), Sec. 5] hat(X t_C) = T_C / (k K): tau_C = sum_p k X(p) t_C(p).
double cameraTimeSumFromRun(double cameraTime, double rayScale, double iterationCount);
// [Eq. (2), Sec. 5] hat(X t_M) = T_M / (k N_L K): tau_M = N_L sum_p k X(p) t_M(p).
double mergeTimeSumFromRun(double mergeTime, double rayScale, double lightPathCount, double iterationCount);

// The four sums from the A-run and the B-run; t_L pools the light time of both runs. Abar, Bbar are copied.
// Throws InputError for a non-positive k, N_L or K, or a negative or non-finite time.
TimingSums recoverTimingSums(const TimingRun& runA, const TimingRun& runB, double Abar, double Bbar);

// [Eq. (2), Sec. 5, extension] A grid query costs q(p) per camera path whatever N_L is, besides t_M(p) per
// (camera path, light path) pair; the paper's single run at N_L ~ 1e4 folds q into t_M, and (2) then
// underestimates tau_M at a smaller N_L. Two runs of one map at N_L,high > N_L,low separate them: per
// iteration and per unit of k, the merge time is hat(X q) + N_L hat(X t_M), so hat(X t_M) is the slope in
// N_L, and hat(X q), which does not grow with N_L, joins hat(X t_C): (2) keeps its form. Noise that makes the
// slope or the intercept negative gives 0 for it. Throws InputError unless both runs have the same k and
// N_L,high > N_L,low.
struct QueryCostSplit {
    double cameraTimeSum = 0.0;  // hat(X t_C) + hat(X q)
    double mergeTimeSum = 0.0;   // hat(X t_M)
    double queryTimeSum = 0.0;   // hat(X q)
};
QueryCostSplit splitQueryCost(const TimingRun& high, const TimingRun& low);

// The four sums from A- and B-runs at two N_L each; t_L pools the light time of all four runs.
TimingSums recoverTimingSumsTwoLevels(const TimingRun& runAHigh, const TimingRun& runALow,
                                      const TimingRun& runBHigh, const TimingRun& runBLow, double Abar,
                                      double Bbar);

// Default upper bound of the integer N_L (memory): used when N_L* is infinite (hat(B t_M) = t_L Bbar = 0).
constexpr double kDefaultMaxLightPaths = 1e9;

struct OptimalRays {
    TimingSums sums;                      // as used: Abar, Bbar are the averages of the clamped maps
    double sigmaInf = 0.0;                // limit of sigma_min(n_C), n_C -> inf
    double lightPathsInf = 0.0;           // N_L,inf
    double cameraRaysForTolerance = 0.0;  // n_C of (7)-(8) before clamping (0: any n_C; +inf: only the limit)
    double meanCameraRays = 0.0;          // n_C clamped to [ncMin, ncMax]
    bool cameraRaysClamped = false;
    double lightPathsReal = 0.0;       // N_L*(n_C) of (6) at the clamped n_C (may be 0 or +inf)
    uint64_t lightPathCount = 1;       // integer N_L: floor or ceil of N_L*, whichever gives the smaller (S)
    bool lightPathsClamped = false;    // N_L* < 1 or > nlMax
    std::vector<double> cameraRayMap;  // N_C(p) real: (5), or its exact variant, at the integer N_L
    double sigmaPredicted = 0.0;       // (S) at (lightPathCount, meanCameraRays)
    double iterationTimePredicted = 0.0;  // (9) at (lightPathCount, meanCameraRays)
    std::size_t negativePixelCount = 0;   // pixels whose negative A, B (or C) estimate was clamped to 0
    std::size_t emptyPixelCount = 0;      // pixels with A = B = 0: N_C(p) = 0

    // The exact variant (keepLightTerm): how far it is from the paper's answer.
    bool lightTermKept = false;
    double noiseLevelPaper = 0.0;           // D of (4) under (5): (Abar/N_L + Bbar)/n_C
    double worstVarianceOfPaperMap = 0.0;   // max_p D'(p) with C under (5) (pixels with N_C(p) > 0)
    double noiseLevelWithLightTerm = 0.0;   // D0: the common D'(p) under the exact map
    double maxRelativeRayChange = 0.0;      // max_p |N_C,exact(p) / N_C,(5)(p) - 1| over pixels with rays
    std::size_t irreduciblePixelCount = 0;  // pixels with A = B = 0 < C
};

// The paper's optimum for one set of coefficient maps and time sums. A, B (and C if keepLightTerm; it may be
// empty otherwise) are per-pixel maps of the same size. eps >= 0; 0 < ncMin <= ncMax finite; nlMax >= 1.
// Throws InputError on invalid input.
OptimalRays optimise(const std::vector<double>& A, const std::vector<double>& B, const std::vector<double>& C,
                     const TimingSums& sums, double eps, double ncMin, double ncMax, bool keepLightTerm,
                     double nlMax = kDefaultMaxLightPaths);

}  // namespace bdpm
