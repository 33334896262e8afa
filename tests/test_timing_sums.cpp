// The two-level timing procedure separates the per-query merge cost from the per-pair one.
#include <catch2/catch.hpp>
#include <vector>

#include "ref/core/error.h"
#include "ref/core/rng.h"
#include "ref/optimiser/optimiser.h"
#include "tests/timing_test_support.h"

using namespace bdpm;
using namespace bdpm::test;

TEST_CASE("timing: two runs at different N_L recover the per-pair and per-query sums",
          "[optimiser][timing]") {
    const SyntheticCosts costs = syntheticCosts(500, 5);
    const double kA = 0.1, kB = 10;
    const TimingRun aHigh = syntheticRun(costs, costs.A, kA, 10000, 4),
                    aLow = syntheticRun(costs, costs.A, kA, 1000, 4);
    const TimingRun bHigh = syntheticRun(costs, costs.B, kB, 10000, 3),
                    bLow = syntheticRun(costs, costs.B, kB, 1000, 5);
    const TimingSums sums = recoverTimingSumsTwoLevels(aHigh, aLow, bHigh, bLow, 50, 0.5);
    // Exact arithmetic up to rounding of sums of 500 positive terms: 1e-12 relative.
    CHECK(sums.hatAtM == Approx(weightedSum(costs.A, costs.tM)).epsilon(1e-9));
    CHECK(sums.hatBtM == Approx(weightedSum(costs.B, costs.tM)).epsilon(1e-9));
    CHECK(sums.hatAtC ==
          Approx(weightedSum(costs.A, costs.tC) + weightedSum(costs.A, costs.q)).epsilon(1e-12));
    CHECK(sums.hatBtC ==
          Approx(weightedSum(costs.B, costs.tC) + weightedSum(costs.B, costs.q)).epsilon(1e-12));
    CHECK(sums.tL == Approx(3e-7).epsilon(1e-12));
    CHECK(splitQueryCost(aHigh, aLow).queryTimeSum == Approx(weightedSum(costs.A, costs.q)).epsilon(1e-9));

    // The paper's single run folds the per-query cost into t_M: at N_L = 1000 its tau_M is 10 times too small
    // for the query part, which the two-level sums predict exactly.
    const TimingSums single = recoverTimingSums(aHigh, bHigh, 50, 0.5);
    CHECK(single.hatAtM ==
          Approx(weightedSum(costs.A, costs.tM) + weightedSum(costs.A, costs.q) / 10000).epsilon(1e-12));
    const double mergeAt1000 = 1000 * weightedSum(costs.A, costs.tM) + weightedSum(costs.A, costs.q);
    CHECK(1000 * sums.hatAtM + (sums.hatAtC - weightedSum(costs.A, costs.tC)) ==
          Approx(mergeAt1000).epsilon(1e-9));
    CHECK(1000 * single.hatAtM < 0.5 * mergeAt1000);
}

TEST_CASE("timing: the two-level split rejects runs it cannot compare", "[optimiser][timing]") {
    const SyntheticCosts costs = syntheticCosts(10, 5);
    const TimingRun high = syntheticRun(costs, costs.A, 0.1, 10000, 2);
    CHECK_THROWS_AS(splitQueryCost(high, syntheticRun(costs, costs.A, 0.2, 1000, 2)), InputError);
    CHECK_THROWS_AS(splitQueryCost(high, syntheticRun(costs, costs.A, 0.1, 10000, 2)), InputError);
    // Noise that makes the merge time fall with N_L gives a zero per-pair sum, not a negative one.
    TimingRun noisyLow = syntheticRun(costs, costs.A, 0.1, 1000, 2);
    noisyLow.mergeTime = 2 * high.mergeTime;
    const QueryCostSplit split = splitQueryCost(high, noisyLow);
    CHECK(split.mergeTimeSum == 0);
    CHECK(split.queryTimeSum > 0);
}
