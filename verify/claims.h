// The paper's claims judged on a run folder (paper_notes.md section 5): one verdict per sub-claim and radius.
#pragma once

#include <string>
#include <vector>

#include "verify/statistics.h"

namespace bdpm::verify {

struct ClaimResult {
    std::string id;     // "1a"
    std::string where;  // "R=0.0083", or "" for a claim across radii
    std::string title;
    Verdict verdict = Verdict::Undecided;
    std::string statistic;  // the measured numbers
    std::string band;       // the declared band
    std::string power;      // what it would detect
    std::string why;        // one sentence
    Estimate estimate;      // the decided cell's (0 and 0 when skipped or nothing was judged)
};

struct CheckResult {
    std::vector<ClaimResult> claims;
    int subClaims = 0;         // the sub-claims the profile contains (the Bonferroni count)
    double alphaPerClaim = 0;  // kFamilyAlpha / subClaims
};

// Throws InputError naming the file when an input is missing, malformed or not what its role says.
CheckResult evaluateClaims(const std::string& out);
// Independent runs of one experiment (profile, scene, radii, sweeps and eps alike, seeds different) judged as
// one: each sub-claim's estimates, cell by cell, pooled across the runs (pooledMean) and decided by the one
// run's rule at the same alpha (paper_notes.md 5.2, "The second look"). Throws InputError naming a run's
// profile.json when the runs are not one experiment.
CheckResult evaluateClaims(const std::vector<std::string>& outs);

// 0 when every claim is PASS or SKIP, 1 when one FAILs, 3 when none FAILs and one is UNDECIDED.
int checkStatus(const CheckResult& result);

}  // namespace bdpm::verify
