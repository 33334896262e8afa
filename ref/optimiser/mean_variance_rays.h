// The rms objective (beyond the paper, paper_notes.md section 6): the rays that minimise the image's mean
// variance for the time, mean_p D(p) * tau, instead of the paper's worst pixel. Derivation: paper_notes.md,
// "Beyond the paper: objectives". With g(p) = A(p)/N_L + B(p) (what camera rays reduce, (4)) and s(p) =
// t_C(p) + N_L t_M(p) (the time of one camera path of p, (2)).
#pragma once

#include <cstddef>
#include <vector>

#include "ref/optimiser/optimiser.h"
#include "ref/optimiser/pixel_times.h"

namespace bdpm {

// Per-pixel inputs, checked: A, B clamped to >= 0, times >= 0 (robustPixelTimes), t_L >= 0.
struct MeanVarianceProblem {
    std::vector<double> A, B;
    PixelTimes times;
    double lightPathTime = 0.0;          // t_L
    std::size_t negativePixelCount = 0;  // pixels whose A or B < 0 was clamped
    std::size_t emptyPixelCount = 0;     // pixels with A = B = 0: N_C(p) = 0
};

// Clamps A, B and checks the rest. Throws InputError on an empty map, mismatched sizes, a negative or
// non-finite value (times, t_L), and on a pixel with A + B > 0 whose camera path costs nothing
// (t_C(p) = t_M(p) = 0): its rays would be free and (R1) would give it all of them.
MeanVarianceProblem makeMeanVarianceProblem(const std::vector<double>& A, const std::vector<double>& B,
                                            const PixelTimes& times, double lightPathTime);

// [Eq. (R2)] The two image means that (R1)-(R3) need at N_L.
struct MeanVarianceTerms {
    double rootRatioMean = 0.0;    // rbar = mean_p sqrt(g(p)/s(p)) (0 where g = 0)
    double rootProductMean = 0.0;  // Wbar = mean_p sqrt(g(p) s(p))
};
MeanVarianceTerms meanVarianceTerms(const MeanVarianceProblem& problem, double lightPathCount);

// [Eq. (R1)] The Lagrange condition at fixed tau: N_C(p) = n_C sqrt(g(p)/s(p)) / rbar, mean n_C.
// Every pixel with g = 0 gets 0; all g = 0 gives the zero map.
std::vector<double> meanVarianceRayMap(const MeanVarianceProblem& problem, double lightPathCount,
                                       double meanCameraRays);

// [Eq. (R2)] sigma_rms(N_L, n_C) = mean_p D(p) tau under (R1) with (4) and (2):
// t_L N_L rbar Wbar / n_C + P Wbar^2, P the pixel count. Falls monotonically in n_C (n_C = +inf allowed).
double meanVarianceSigma(const MeanVarianceProblem& problem, double lightPathCount, double meanCameraRays);

// [Eq. (R3)] Its limit n_C -> inf, P Wbar^2 = (sum_p sqrt(g(p) s(p)))^2 / P: convex in ln N_L.
double meanVarianceLimit(const MeanVarianceProblem& problem, double lightPathCount);

// [Eqs. (R4)-(R5)] The rms optimum, in the result type of the paper's optimiser, N_L real in [1, nlMax]:
// sigmaInf = min over N_L of (R3), lightPathsInf its N_L; n_C the smallest mean camera rays whose best N_L
// reaches (1 + eps) sigmaInf, min_N_L t_L N_L rbar Wbar / (eps sigmaInf - ((R3) - sigmaInf)) (0: any n_C,
// when t_L = 0 or every g = 0; +inf when eps sigmaInf = 0), clamped to [ncMin, ncMax]; N_L the minimiser of
// (R2) at that n_C, then the better of its floor and ceil; the map (R1) at the integer N_L; sigmaPredicted =
// (R2) and iterationTimePredicted = (2) there. sums is left default (the caller sets it); the fields of the
// exact variant stay unset: C does not change (R1) (see paper_notes.md). Throws InputError for eps < 0, inf
// or NaN, 0 < ncMin <= ncMax finite violated, or nlMax < 1.
OptimalRays optimiseMeanVariance(const MeanVarianceProblem& problem, double eps, double ncMin, double ncMax,
                                 double nlMax = kDefaultMaxLightPaths);

}  // namespace bdpm
