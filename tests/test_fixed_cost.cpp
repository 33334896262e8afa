// The fixed cost per iteration, (2'): the primed sums reproduce (2') pixel by pixel, and the timing runs
// recover tau_0 and the paper's sums exactly from synthetic times.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "ref/core/error.h"
#include "ref/optimiser/fixed_cost.h"
#include "ref/optimiser/paper_formulas.h"
#include "tests/timing_test_support.h"

using namespace bdpm;
using namespace bdpm::test;

namespace {

double mean(const std::vector<double>& X) {
    return weightedSum(X, std::vector<double>(X.size(), 1.0)) / X.size();
}

// The truth's sums of the paper (query cost folded into t_C, as bdpm timing does).
TimingSums sumsOf(const SyntheticCosts& costs, double tL) {
    TimingSums sums;
    sums.tL = tL;
    sums.Abar = mean(costs.A), sums.Bbar = mean(costs.B);
    sums.hatAtC = weightedSum(costs.A, costs.tC) + weightedSum(costs.A, costs.q);
    sums.hatBtC = weightedSum(costs.B, costs.tC) + weightedSum(costs.B, costs.q);
    sums.hatAtM = weightedSum(costs.A, costs.tM), sums.hatBtM = weightedSum(costs.B, costs.tM);
    return sums;
}

// A synthetic run that also pays tau_0L in its light phase and tau_0C in its camera phase per iteration.
TimingRun withFixedCost(TimingRun run, double fixedLight, double fixedCamera) {
    run.lightTime += run.iterationCount * fixedLight;
    run.cameraTime += run.iterationCount * fixedCamera;
    return run;
}

}  // namespace

TEST_CASE("fixed cost: the primed sums give (2') pixel by pixel under (5), and (S') = (S) + tau_0 D",
          "[optimiser][timing]") {
    const SyntheticCosts costs = syntheticCosts(400, 11);
    const double tL = 3e-7, tau0 = 4e-4;
    const TimingSums sums = sumsOf(costs, tL);
    for (const double lightPaths : {10.0, 1000.0, 30000.0})
        for (const double meanRays : {0.5, 5.0, 50.0}) {
            const TimingSums primed = sumsWithFixedCost(sums, tau0, meanRays);
            // (2') summed over the pixels of the map (5) at this N_L and n_C.
            double tau = tau0 + tL * lightPaths;
            for (size_t p = 0; p < costs.A.size(); ++p) {
                const double rays =
                    cameraRaysPerPixel(costs.A[p], costs.B[p], lightPaths, meanRays, sums.Abar, sums.Bbar);
                tau += rays * (costs.tC[p] + costs.q[p] + lightPaths * costs.tM[p]);
            }
            // Sums of 400 positive terms in a different order: 1e-12 relative.
            CHECK(iterationTime(primed, lightPaths, meanRays) == Approx(tau).epsilon(1e-12));
            CHECK(iterationTime(primed, lightPaths, meanRays) ==
                  Approx(iterationTime(sums, lightPaths, meanRays) + tau0).epsilon(1e-12));
            const double noise = (sums.Abar / lightPaths + sums.Bbar) / meanRays;  // D of (4) under (5)
            CHECK(sigmaOfRays(primed, lightPaths, meanRays) ==
                  Approx(sigmaOfRays(sums, lightPaths, meanRays) + tau0 * noise).epsilon(1e-12));
        }
    // N_L*' of (6) with the primed sums minimises (S'): 1 % either side is worse.
    const TimingSums primed = sumsWithFixedCost(sums, tau0, 5);
    const double best = optimalLightPaths(primed, 5);
    CHECK(best ==
          Approx(std::sqrt((sums.hatAtC + tau0 * sums.Abar / 5) / (tL * sums.Bbar / 5 + sums.hatBtM))));
    CHECK(sigmaOfRays(primed, best, 5) < sigmaOfRays(primed, 0.99 * best, 5));
    CHECK(sigmaOfRays(primed, best, 5) < sigmaOfRays(primed, 1.01 * best, 5));
    // No fixed cost: the paper's sums unchanged.
    CHECK(sumsWithFixedCost(sums, 0, 5).hatAtC == sums.hatAtC);
    CHECK(sumsWithFixedCost(sums, 0, 5).hatBtC == sums.hatBtC);
}

TEST_CASE("fixed cost: degenerate inputs are refused", "[optimiser][timing]") {
    const TimingSums sums = sumsOf(syntheticCosts(10, 3), 3e-7);
    CHECK_THROWS_AS(sumsWithFixedCost(sums, -1e-6, 5), InputError);
    CHECK_THROWS_AS(sumsWithFixedCost(sums, NAN, 5), InputError);
    CHECK_THROWS_AS(sumsWithFixedCost(sums, INFINITY, 5), InputError);
    CHECK_THROWS_AS(sumsWithFixedCost(sums, 1e-4, 0), InputError);
    TimingSums broken = sums;
    broken.hatAtC = -1;
    CHECK_THROWS_AS(sumsWithFixedCost(broken, 1e-4, 5), InputError);
}

TEST_CASE("fixed cost: five timing runs recover tau_0, t_L and the paper's sums exactly",
          "[optimiser][timing]") {
    const SyntheticCosts costs = syntheticCosts(500, 5);
    const double kA = 0.1, kB = 10, fixedLight = 2e-4, fixedCamera = 6e-4;
    auto run = [&](const std::vector<double>& X, double k, double lightPaths, double iterations) {
        return withFixedCost(syntheticRun(costs, X, k, lightPaths, iterations), fixedLight, fixedCamera);
    };
    const TimingRun aHigh = run(costs.A, kA, 10000, 4), aLow = run(costs.A, kA, 1000, 4),
                    aFew = run(costs.A, kA / 4, 10000, 6);
    const TimingRun bHigh = run(costs.B, kB, 10000, 3), bLow = run(costs.B, kB, 1000, 5);
    const FixedCostTimingSums recovered =
        recoverTimingSumsWithFixedCost(aHigh, aLow, aFew, bHigh, bLow, mean(costs.A), mean(costs.B));
    const TimingSums truth = sumsOf(costs, 3e-7);  // syntheticRun's t_L
    // Exact arithmetic up to the rounding of sums of 500 terms and of differences of times ~1e3 their
    // intercept: 1e-9 relative.
    CHECK(recovered.fixedLightTime == Approx(fixedLight).epsilon(1e-9));
    CHECK(recovered.fixedCameraTime == Approx(fixedCamera).epsilon(1e-9));
    CHECK(recovered.fixedTime == Approx(fixedLight + fixedCamera).epsilon(1e-9));
    CHECK(recovered.sums.tL == Approx(truth.tL).epsilon(1e-9));
    CHECK(recovered.sums.hatAtC == Approx(truth.hatAtC).epsilon(1e-9));
    CHECK(recovered.sums.hatBtC == Approx(truth.hatBtC).epsilon(1e-9));
    CHECK(recovered.sums.hatAtM == Approx(truth.hatAtM).epsilon(1e-9));
    CHECK(recovered.sums.hatBtM == Approx(truth.hatBtM).epsilon(1e-9));

    // Without a fixed cost the intercepts are 0 and the sums those of the two-level procedure.
    const TimingRun plainFew = syntheticRun(costs, costs.A, kA / 4, 10000, 6);
    const FixedCostTimingSums none = recoverTimingSumsWithFixedCost(
        syntheticRun(costs, costs.A, kA, 10000, 4), syntheticRun(costs, costs.A, kA, 1000, 4), plainFew,
        syntheticRun(costs, costs.B, kB, 10000, 3), syntheticRun(costs, costs.B, kB, 1000, 5), mean(costs.A),
        mean(costs.B));
    CHECK(none.fixedLightTime == Approx(0).margin(1e-12));
    CHECK(none.fixedCameraTime == Approx(0).margin(1e-12));
    CHECK(none.sums.hatAtC == Approx(truth.hatAtC).epsilon(1e-9));

    // Noise that puts the camera intercept below 0 gives 0, not a negative cost.
    TimingRun noisyFew = aFew;
    noisyFew.cameraTime *= 0.1;  // the few-rays run far faster than its rays: the line's intercept < 0
    CHECK(recoverTimingSumsWithFixedCost(aHigh, aLow, noisyFew, bHigh, bLow, mean(costs.A), mean(costs.B))
              .fixedCameraTime == 0);
}

TEST_CASE("fixed cost: the runs must differ where the fit needs them to", "[optimiser][timing]") {
    const SyntheticCosts costs = syntheticCosts(50, 2);
    const TimingRun aHigh = syntheticRun(costs, costs.A, 0.1, 10000, 4),
                    aLow = syntheticRun(costs, costs.A, 0.1, 1000, 4);
    const TimingRun bHigh = syntheticRun(costs, costs.B, 10, 10000, 3),
                    bLow = syntheticRun(costs, costs.B, 10, 1000, 5);
    // The few-rays run at another N_L, or with as many rays: refused.
    CHECK_THROWS_AS(recoverTimingSumsWithFixedCost(aHigh, aLow, syntheticRun(costs, costs.A, 0.025, 1000, 4),
                                                   bHigh, bLow, 50, 0.5),
                    InputError);
    CHECK_THROWS_AS(recoverTimingSumsWithFixedCost(aHigh, aLow, syntheticRun(costs, costs.A, 0.1, 10000, 4),
                                                   bHigh, bLow, 50, 0.5),
                    InputError);
}
