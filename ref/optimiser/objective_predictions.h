// What each objective's allocation is predicted to give on every objective's measure, for the real N_C(p)
// and for each rounding rule of the renderer, so that the trade-off is visible before rendering.
#pragma once

#include <vector>

#include "ref/optimiser/pixel_times.h"
#include "ref/optimiser/ray_rounding.h"

namespace bdpm {

// The noise model every prediction shares.
struct NoiseModel {
    std::vector<double> A, B, C;          // per pixel; negative estimates count as 0
    bool keepLightTerm = false;           // (D') with C/N_L, else (4)
    std::vector<double> relativeWeights;  // 1 / max(I, floor)^2 (relativeWeights)
    PixelTimes times;                     // t_C(p), t_M(p)
    double lightPathTime = 0.0;           // t_L
};

// sigma(p) = D(p) tau of (1) per pixel, summarised.
struct NoiseMeasures {
    double worstSigma = 0.0;          // max_p D(p) tau: the paper's measure
    double meanSigma = 0.0;           // mean_p D(p) tau: the rms measure
    double worstRelativeSigma = 0.0;  // max_p D(p) tau w(p)
    double meanRelativeSigma = 0.0;   // mean_p D(p) tau w(p)
    double iterationTime = 0.0;       // tau of (2) with the mean camera paths of each pixel
    double meanCameraRays = 0.0;      // mean over pixels of those camera paths
};

// [Eq. (P1)] The real map: D(p) = g/x + c with g = A/N_L + B, c = C/N_L (0 without the light term),
// x = N_C(p); tau by (2). A pixel with g = 0 has D = c; one with g > 0 and x = 0 has D = +inf.
// Throws InputError on mismatched sizes or a negative or non-finite ray count.
NoiseMeasures predictNoise(const NoiseModel& model, double lightPathCount, const std::vector<double>& rays);

// [Eqs. (P2)-(P3)] The same after the renderer's rounding of x = N_C(p). Paper: n = max(1, round(x))
// camera paths every iteration, D = g/n + c, tau of (2) with n. Fractional and stochastic: n_k = floor(x) or
// ceil(x) with mean x, and the image averaged per camera path over K iterations, so to leading order in
// 1/K, D = g/x + c (1 + f(1 - f)/x^2), f = x - floor(x) (the light paths of one iteration are shared by its
// n_k camera paths: sum_k n_k^2 = K (x^2 + f(1 - f)) for both rules), and E[tau] = (2) with x.
NoiseMeasures predictNoise(const NoiseModel& model, double lightPathCount, const std::vector<double>& rays,
                           RoundingRule rule);

}  // namespace bdpm
