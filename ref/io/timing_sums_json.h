// The time sums and coefficient averages of (S), (6)-(9) as JSON: written by `bdpm timing` and `bdpm
// optimize`, read by `bdpm optimize` and the verifier, so the key names live in one place.
#pragma once

#include <string>

#include "ref/io/json.h"
#include "ref/optimiser/paper_formulas.h"

namespace bdpm {

// Sets t_L, Abar, Bbar, hat_A_tC, hat_A_tM, hat_B_tC, hat_B_tM in object.
void addTimingSums(Json& object, const TimingSums& sums);
// Reads the same keys; throws InputError naming path on a missing or non-numeric key or an invalid sum.
TimingSums timingSumsFromJson(const Json& object, const std::string& path);

}  // namespace bdpm
