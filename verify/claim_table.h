// The declared table of the verifier: every sub-claim's statistic, domain, band and reason, fixed before any
// run is seen (paper_notes.md section 5 keeps the history of every change made after seeing data).
#pragma once

#include <string>
#include <vector>

#include "verify/statistics.h"

namespace bdpm::verify {

// The false-alarm rate of the whole check: Bonferroni-divided over every sub-claim the profile contains.
constexpr double kFamilyAlpha = 0.01;

struct ClaimSpec {
    const char* id;         // "1a"
    const char* title;      // what is claimed, in the paper's words where it has them
    const char* statistic;  // what is computed
    const char* domain;     // which renders and pixels
    Band band;              // the claim holds when the true statistic lies here
    const char* bandText;   // the band in words
    const char* reason;     // why this band
};

const std::vector<ClaimSpec>& claimTable();
// Throws std::logic_error for an unknown id.
const ClaimSpec& claimSpec(const std::string& id);

}  // namespace bdpm::verify
