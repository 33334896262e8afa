#include "ref/optimiser/ray_rounding.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "ref/core/error.h"
#include "ref/core/rng.h"

namespace bdpm {

namespace {

// Ray counts are uint32_t: reject what cannot be one.
void requireRayCount(double value) {
    if (!(value >= 0.0) || !(value < 4294967295.0))
        throw InputError("ray_rounding: camera rays per pixel must be in [0, 2^32 - 1), got " +
                         std::to_string(value));
}

}  // namespace

uint32_t paperRound(double value) {
    requireRayCount(value);
    // [paper_notes.md 2.8, reading]
    return std::max<uint32_t>(1u, static_cast<uint32_t>(std::round(value)));
}

uint32_t stochasticRound(double value, uint64_t seed, uint64_t iteration, uint64_t pixelIndex) {
    requireRayCount(value);
    const double whole = std::floor(value);
    const double u = PathRng(seed, iteration, RngRole::CameraRayCount, pixelIndex).uniformAt(0);
    return static_cast<uint32_t>(whole) + (u < value - whole ? 1u : 0u);
}

uint32_t fractionalAllocation(double value, uint64_t seed, uint64_t iteration, uint64_t pixelIndex) {
    requireRayCount(value);
    const double whole = std::floor(value);
    const double fraction = value - whole;
    const double phase = PathRng(seed, 0, RngRole::CameraRayCount, pixelIndex).uniformAt(1);
    const double k = static_cast<double>(iteration);
    // The difference of floors is 0 or 1 in exact arithmetic; the clamp keeps it so under rounding.
    const double extra = std::floor((k + 1.0) * fraction + phase) - std::floor(k * fraction + phase);
    return static_cast<uint32_t>(whole) + (extra >= 1.0 ? 1u : 0u);
}

uint32_t roundCameraRays(RoundingRule rule, double value, uint64_t seed, uint64_t iteration,
                         uint64_t pixelIndex) {
    switch (rule) {
        case RoundingRule::Paper:
            return paperRound(value);
        case RoundingRule::Stochastic:
            return stochasticRound(value, seed, iteration, pixelIndex);
        case RoundingRule::Fractional:
            return fractionalAllocation(value, seed, iteration, pixelIndex);
    }
    throw InputError("ray_rounding: unknown rounding rule");
}

std::vector<double> roundCameraRayMap(RoundingRule rule, const std::vector<double>& values, uint64_t seed,
                                      uint64_t iteration) {
    std::vector<double> rounded(values.size());
    for (size_t p = 0; p < values.size(); ++p)
        rounded[p] = roundCameraRays(rule, values[p], seed, iteration, p);
    return rounded;
}

}  // namespace bdpm
