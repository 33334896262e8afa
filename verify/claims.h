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
};

struct CheckResult {
    std::vector<ClaimResult> claims;
    int subClaims = 0;         // the sub-claims the profile contains (the Bonferroni count)
    double alphaPerClaim = 0;  // kFamilyAlpha / subClaims
};

// Throws InputError naming the file when an input is missing, malformed or not what its role says.
CheckResult evaluateClaims(const std::string& out);

// 0 when every claim is PASS or SKIP, 1 when one FAILs, 3 when none FAILs and one is UNDECIDED.
int checkStatus(const CheckResult& result);

}  // namespace bdpm::verify
