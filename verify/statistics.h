// The verifier's statistics: quantiles, the jackknife over variance batches, and the three verdicts.
#pragma once

#include <cmath>
#include <functional>
#include <string>
#include <vector>

namespace bdpm::verify {

double normalQuantile(double probability);
// Student's t quantile (Cornish-Fisher expansion in 1/dof: within 1 % for dof >= 5 at the tail probabilities
// used here); dof >= 1e6 gives the normal quantile.
double studentQuantile(double probability, double dof);

// Two-pass sample mean and standard deviation (n - 1) of at least 2 values, and the standard error.
struct SampleSummary {
    double mean = 0;
    double stddev = 0;
    double stderrOfMean = 0;
};
SampleSummary summarise(const std::vector<double>& values);

// A measured quantity and its jackknife replicates over the variance batches of the renders (or over any
// other independent units): the value from all units, and the value with unit b left out. A statistic of
// several such quantities is computed on the values and on each replicate (combine), so its standard error
// carries the correlations between them, e.g. of renders that share random numbers.
struct Replicated {
    double value = 0;
    std::vector<double> leaveOut;  // empty: no sampling error

    static Replicated exact(double value) { return {value, {}}; }
    // sqrt((n - 1)/n sum_b (leaveOut_b - mean)^2); 0 without replicates.
    double standardError() const;
    double dof() const { return leaveOut.size() > 1 ? double(leaveOut.size() - 1) : 1e9; }
};
// f of the values and of each replicate; every input has the same number of replicates or none.
Replicated combine(const std::vector<Replicated>& inputs,
                   const std::function<double(const std::vector<double>&)>& f);
// The same, where f also receives the replicate's index (-1 for the values), for quantities replicated
// outside the inputs (the time sums); `replicates` is their count.
Replicated combineIndexed(const std::vector<Replicated>& inputs, size_t replicates,
                          const std::function<double(const std::vector<double>&, int)>& f);

enum class Verdict { Pass, Fail, Undecided, Skip };
const char* verdictName(Verdict verdict);

// The paper's claim holds when the true value of the statistic lies in [lower, upper] (either may be
// infinite).
struct Band {
    double lower = -INFINITY;
    double upper = INFINITY;
    bool contains(double value) const { return value >= lower && value <= upper; }
};

// An estimate with its standard error and degrees of freedom.
struct Estimate {
    double value = 0;
    double standardError = 0;
    double dof = 1e9;
};
inline Estimate estimateOf(const Replicated& quantity, double extraRelativeVariance = 0) {
    return {quantity.value, std::sqrt(std::pow(quantity.standardError(), 2) + extraRelativeVariance),
            quantity.dof()};
}

// The three verdicts (paper_notes.md section 5, "verdicts"):
// - FAIL when the interval value +- t s lies outside the band, t the two-sided Student quantile at the run's
//   Bonferroni level alpha: if the truth is in the band this happens with probability <= alpha;
// - PASS when the interval value +- z s lies inside the band, z = 1.645: if the truth is outside the band
//   this happens with probability <= 5 %;
// - UNDECIDED otherwise (the data cannot tell).
// Power: a truth beyond the band by (t + 1.28) s FAILs with probability 0.9; a truth inside the band by
// (z + 1.28) s from its nearer edge PASSes with probability 0.9.
constexpr double kPassZ = 1.6448536269514722;   // one-sided 95 %
constexpr double kPowerZ = 1.2815515655446004;  // one-sided 90 %
struct Decision {
    Verdict verdict = Verdict::Undecided;
    Estimate estimate;            // the reported cell's
    std::vector<Estimate> cells;  // every cell judged (one for decide)
    double failT = 0;
    double detectableBeyond = 0;  // (failT + kPowerZ) s
    double passableWithin = 0;    // (kPassZ + kPowerZ) s
};
Decision decide(const Estimate& estimate, const Band& band, double alpha);
// Several cells that must all hold: FAIL when one cell FAILs at alpha / cells, PASS when every cell PASSes,
// else UNDECIDED; the reported estimate is the cell furthest from the band's inside. Empty: UNDECIDED.
Decision decideEvery(const std::vector<Estimate>& cells, const Band& band, double alpha, size_t* worstCell);

// Independent runs' estimates of one quantity as one: the mean, its standard error sqrt(sum s_i^2) / n and
// the runs' degrees of freedom summed. Throws std::logic_error for no estimates.
Estimate pooledMean(const std::vector<Estimate>& runs);

}  // namespace bdpm::verify
