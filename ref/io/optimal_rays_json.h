// optimal.json's results: what `bdpm optimize` chose and predicted (run_schema keys), read by the scripts
// (through `bdpm query`) and the verifier.
#pragma once

#include <vector>

#include "ref/io/json.h"
#include "ref/optimiser/optimiser.h"

namespace bdpm {

// Sets the time sums as used, sigma_inf, N_L,inf, n_C before and after clamping, N_L* and the integer N_L
// (exact), the predicted sigma and tau, the mean of the paper-rounded map, the counts of negative and empty
// pixels, and with the light term kept the block exact_variant.
void addOptimalRays(Json& summary, const OptimalRays& rays, const std::vector<double>& paperRoundedMap);

}  // namespace bdpm
