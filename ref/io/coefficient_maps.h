// coeffs.exr's maps as the optimiser uses them, smoothed as timing.json records: `bdpm timing`, `bdpm
// optimize` and the verifier all read the coefficients that choose the rays through here.
#pragma once

#include <string>
#include <vector>

#include "ref/io/exr_io.h"
#include "ref/io/json.h"
#include "ref/optimiser/coefficient_smoothing.h"

namespace bdpm {

// Sets "smooth" (the radius) and "smooth_tolerance" in object.
void addSmoothing(Json& object, const SmoothingSettings& settings);
// Reads the same keys; throws InputError naming path when one is missing or invalid.
SmoothingSettings smoothingFromJson(const Json& object, const std::string& path);

// The channel `name` of coeffs (read from path), every value finite, smoothed within objects
// (smoothWithinObjects) with the standard errors of channel `name`_stderr. Throws InputError naming path,
// channel and pixel on a missing channel, a non-finite value or an object_id that is not -1 or an index.
std::vector<double> smoothedCoefficient(const ExrImage& coeffs, const std::string& name,
                                        const SmoothingSettings& settings, const std::string& path);

// The maps that choose the rays, each smoothed as `settings` says. A is the paper's A of (D'): V when
// aDefinition is "paper" (our reading), V - B - C (channel A_exact, for which (D') is exact) when it is
// "exact"; negative estimates are kept (the formulas clamp them and count them).
struct CoefficientMaps {
    std::vector<double> A, B, C;
};
// Throws InputError naming path on an aDefinition other than paper or exact, a missing channel or a
// non-finite value.
CoefficientMaps coefficientMaps(const ExrImage& coeffs, const std::string& aDefinition,
                                const SmoothingSettings& settings, const std::string& path);

}  // namespace bdpm
