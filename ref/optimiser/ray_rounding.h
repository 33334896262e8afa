// Integer camera rays per pixel from the real N_C(p) of (5) (paper_notes.md 2.6 and 2.8).
// Every rule is a pure function of (value, seed, iteration, pixelIndex); random numbers come from PathRng
// with RngRole::CameraRayCount, so the counts do not depend on threads or schedule.
#pragma once

#include <cstdint>
#include <vector>

namespace bdpm {

enum class RoundingRule {
    Paper,       // max(1, round(x)): the paper's rounding (reading); raises the mean where x < 1.5
    Stochastic,  // floor(x) + [u < frac(x)]: E[count] = x exactly in every iteration
    Fractional,  // floor(x) or ceil(x) so that the average over K iterations is x within 1/K
};

// [paper_notes.md 2.8, reading] max(1, round(x)), round half away from zero. Throws InputError for x < 0,
// NaN or x >= 2^32 - 1.
uint32_t paperRound(double value);

// [paper_notes.md 2.8] Unbiased stochastic rounding: floor(x) + [u < x - floor(x)], u the uniform of
// PathRng(seed, iteration, CameraRayCount, pixelIndex) at dimension 0. Fresh u every iteration.
uint32_t stochasticRound(double value, uint64_t seed, uint64_t iteration, uint64_t pixelIndex);

// [paper_notes.md 2.8] Fractional allocation across iterations by a phase-shifted error-diffusion
// (Beatty) sequence: count_k = floor(x) + floor((k + 1) f + phi) - floor(k f + phi), f = frac(x), with a
// per-pixel phase phi = PathRng(seed, 0, CameraRayCount, pixelIndex) at dimension 1, fixed over iterations.
// The sum over k = 0..K-1 telescopes to K floor(x) + floor(K f + phi), so the K-iteration average is x within
// 1/K deterministically; the random phase makes each iteration unbiased too (E_phi[count_k] = x) and spreads
// the extra rays of pixels with equal f over different iterations, which keeps tau steady.
uint32_t fractionalAllocation(double value, uint64_t seed, uint64_t iteration, uint64_t pixelIndex);

// The rule chosen at run time.
uint32_t roundCameraRays(RoundingRule rule, double value, uint64_t seed, uint64_t iteration,
                         uint64_t pixelIndex);

// The rule applied to a whole map (pixel index p = position in the map) for one iteration, e.g.
// optimal.exr's N_C_paper and N_C_fractional.
std::vector<double> roundCameraRayMap(RoundingRule rule, const std::vector<double>& values, uint64_t seed,
                                      uint64_t iteration);

}  // namespace bdpm
