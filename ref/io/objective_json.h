// optimal.json's fields of the objectives beyond the paper: written by `bdpm optimize`, read by the
// verifier, so the key names live in one place.
#pragma once

#include "ref/io/json.h"
#include "ref/optimiser/objectives.h"

namespace bdpm {

// worst_sigma, mean_sigma, worst_relative_sigma, mean_relative_sigma, tau, mean_N_C.
Json noiseMeasuresJson(const NoiseMeasures& measures);

// Sets "objective", "relative_floor" {fraction, luminance, mean_luminance, floored_pixels},
// "variance_model" ("(4)" or "(D')") and "predicted" {real, paper, fractional, stochastic} in object.
void addObjectivePredictions(Json& object, const ObjectiveRays& rays, const ObjectiveSettings& settings);

}  // namespace bdpm
