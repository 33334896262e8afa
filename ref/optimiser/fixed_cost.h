// An extension of the paper's time model (2): a cost per iteration that does not grow with its rays.
//
// The paper's (2) charges every second of an iteration to a light path, a camera path or a (camera path,
// light path) pair. An implementation also pays per iteration for visiting every pixel (its rounding of
// N_C(p), its accumulators, the jobs): tau_0, whatever N_L and N_C(p) are. Measured on the 64x64 Cornell box
// it is ~0.5 ms of an iteration's 13 ms at n_C = 5 (4 %), and 27 % of it at n_C = 0.5, so without it (S)
// and (9) get the shape of sigma(n_C) wrong at small n_C (paper_notes.md section 2, "the fixed cost").
//   (2')  tau = tau_0 + t_L N_L + sum_p N_C(p) (t_C(p) + N_L t_M(p))
// Under the map (5) the fixed cost is the same as camera sums that depend on n_C:
//   hat(A t_C)' = hat(A t_C) + tau_0 Abar/n_C,   hat(B t_C)' = hat(B t_C) + tau_0 Bbar/n_C,
// so (S), (6) and (9) hold unchanged with the primed sums: (S') = (S) + tau_0 (Abar/N_L + Bbar)/n_C,
// (9') = (9) + tau_0, N_L*'^2 = (hat(A t_C) + tau_0 Abar/n_C) / (t_L Bbar/n_C + hat(B t_M)).
#pragma once

#include "ref/optimiser/optimiser.h"

namespace bdpm {

// [Eq. (2'), extension] The sums for which (S), (6), (9) include tau_0 at mean camera rays n_C > 0.
// Throws InputError for tau_0 < 0, n_C <= 0 or invalid sums.
TimingSums sumsWithFixedCost(const TimingSums& sums, double fixedTime, double meanCameraRays);

struct FixedCostTimingSums {
    TimingSums sums;       // the paper's sums, with the fixed cost taken out of hat(X t_C) and t_L
    double fixedTime = 0;  // tau_0 = light part + camera part, seconds per iteration
    double fixedLightTime = 0, fixedCameraTime = 0;
};

// [Eq. (2'), Sec. 5, extension] The section-5 runs at two N_L (as recoverTimingSumsTwoLevels) and one more
// A-run with fewer rays per pixel (k_few < k, the same N_L as runAHigh). Per iteration:
//   light time   = tau_0L + t_L N_L                 (a line through the five runs' (N_L, T_L))
//   camera time  = tau_0C + k hat(X t_C)            (tau_0C from the two A-runs at N_L,high)
//   merge time   = k hat(X q) + k N_L hat(X t_M)    (as splitQueryCost)
// Intercepts that noise makes negative give 0. Throws InputError as the runs' validation does, and unless
// runAFewRays has the same N_L as runAHigh and a smaller k.
FixedCostTimingSums recoverTimingSumsWithFixedCost(const TimingRun& runAHigh, const TimingRun& runALow,
                                                   const TimingRun& runAFewRays, const TimingRun& runBHigh,
                                                   const TimingRun& runBLow, double Abar, double Bbar);

}  // namespace bdpm
