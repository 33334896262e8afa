// `bdpm-verify run`: the experiment of paper_notes.md section 5 as a sequence of bdpm calls.
#pragma once

#include <string>

#include "verify/profiles.h"

namespace bdpm::verify {

// Runs every bdpm call of the experiment into out, printing one line per step (what, step k of n, elapsed,
// an estimate of the time left) on stdout; bdpm's own output goes to out/bdpm.log. Returns 0, or bdpm's
// failure as 1 after naming the step.
int runExperiment(const Profile& profile, const std::string& scene, const std::string& out,
                  const std::string& bdpmPath, unsigned seed);

}  // namespace bdpm::verify
