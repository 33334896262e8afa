// The per-pixel maps t_C(p), t_M(p) of timing.exr: split from per-pixel timers exactly as the time sums are.
#include <catch2/catch.hpp>
#include <vector>

#include "ref/core/error.h"
#include "ref/core/rng.h"
#include "ref/optimiser/optimiser.h"
#include "ref/optimiser/pixel_timing.h"
#include "tests/timing_test_support.h"

using namespace bdpm;
using namespace bdpm::test;

namespace {

// What per-pixel timers measure in K iterations with N_C(p) = k X(p) (real, as an expectation).
PixelTimerTotals measured(const SyntheticCosts& costs, const std::vector<double>& X, double k,
                          double lightPaths, double iterations) {
    PixelTimerTotals totals;
    totals.lightPathCount = lightPaths;
    for (size_t p = 0; p < X.size(); ++p) {
        const double paths = iterations * k * X[p];
        totals.cameraPaths.push_back(paths);
        totals.cameraSeconds.push_back(paths * costs.tC[p]);
        totals.mergeSeconds.push_back(paths * (costs.q[p] + lightPaths * costs.tM[p]));
    }
    return totals;
}

PixelTimerTotals pooled(PixelTimerTotals a, const PixelTimerTotals& b) {
    for (size_t p = 0; p < a.cameraPaths.size(); ++p) {
        a.cameraPaths[p] += b.cameraPaths[p];
        a.cameraSeconds[p] += b.cameraSeconds[p];
        a.mergeSeconds[p] += b.mergeSeconds[p];
    }
    return a;
}

}  // namespace

TEST_CASE("pixel timing: two N_L recover t_C + q and t_M pixel by pixel; one N_L folds q into t_M",
          "[optimiser][timing]") {
    const SyntheticCosts costs = syntheticCosts(300, 9);
    const double kA = 0.1, kB = 10, high = 10000, low = 1000;
    const PixelTimerTotals aHigh = measured(costs, costs.A, kA, high, 4),
                           aLow = measured(costs, costs.A, kA, low, 4);
    const PixelTimerTotals bHigh = measured(costs, costs.B, kB, high, 4),
                           bLow = measured(costs, costs.B, kB, low, 4);
    const PixelTimes two = pixelTimesTwoLevels(pooled(aHigh, bHigh), pooled(aLow, bLow));
    const PixelTimes one = pixelTimesOneLevel(pooled(aHigh, bHigh));
    for (size_t p = 0; p < costs.A.size(); ++p) {
        // Exact arithmetic up to a few roundings: 1e-9 relative.
        REQUIRE(two.cameraTime[p] == Approx(costs.tC[p] + costs.q[p]).epsilon(1e-9));
        REQUIRE(two.mergeTime[p] == Approx(costs.tM[p]).epsilon(1e-9));
        // The paper's single level charges the per-query cost to every pair: t_M + q / N_L.
        REQUIRE(one.cameraTime[p] == Approx(costs.tC[p]).epsilon(1e-9));
        REQUIRE(one.mergeTime[p] == Approx(costs.tM[p] + costs.q[p] / high).epsilon(1e-9));
    }
    // The maps' sums are the two-level time sums of the same runs (the cross-check of timing.json).
    const TimingSums fromRuns = recoverTimingSumsTwoLevels(
        syntheticRun(costs, costs.A, kA, high, 4), syntheticRun(costs, costs.A, kA, low, 4),
        syntheticRun(costs, costs.B, kB, high, 4), syntheticRun(costs, costs.B, kB, low, 4), 0, 0);
    const TimingSums fromMaps = timingSumsOfMaps(costs.A, costs.B, two, fromRuns.tL);
    CHECK(fromMaps.hatAtC == Approx(fromRuns.hatAtC).epsilon(1e-9));
    CHECK(fromMaps.hatAtM == Approx(fromRuns.hatAtM).epsilon(1e-9));
    CHECK(fromMaps.hatBtC == Approx(fromRuns.hatBtC).epsilon(1e-9));
    CHECK(fromMaps.hatBtM == Approx(fromRuns.hatBtM).epsilon(1e-9));
    CHECK(fromMaps.tL == fromRuns.tL);
}

TEST_CASE("pixel timing: pixels without camera paths, negative slopes and bad input", "[optimiser][timing]") {
    PixelTimerTotals high{1000, {2.0, 3.0, 1.0}, {4.0, 1.0, 2.0}, {2, 0, 1}};
    PixelTimerTotals low{100, {1.0, 1.0, 0.0}, {3.0, 1.0, 0.0}, {1, 1, 0}};
    const PixelTimes times = pixelTimesTwoLevels(high, low);
    // Pixel 0: merge per path 2 at N_L = 1000 and 3 at 100, a negative slope that is kept (not clamped):
    // single pixels are noisy, and clamping them would bias the sums.
    CHECK(times.mergeTime[0] == Approx(-1.0 / 900));
    CHECK(times.cameraTime[0] == Approx(3.0 / 3 + (2.0 - 1000 * (-1.0 / 900))));
    // Pixel 1: no camera path at the high N_L: no time.
    CHECK(times.cameraTime[1] == 0);
    CHECK(times.mergeTime[1] == 0);
    // Pixel 2: none at the low N_L: the single-level split.
    CHECK(times.cameraTime[2] == 1.0);
    CHECK(times.mergeTime[2] == 2.0 / 1000);
    // Negative coefficient estimates count 0 in the sums, as in (5).
    const TimingSums sums = timingSumsOfMaps({-1.0, 1.0, 2.0}, {0.5, -3.0, 0.0}, times, 1e-6);
    CHECK(sums.hatAtC == Approx(1.0 * times.cameraTime[1] + 2.0 * times.cameraTime[2]));
    CHECK(sums.hatBtM == Approx(0.5 * times.mergeTime[0]));
    CHECK(sums.Abar == Approx(1.0));
    CHECK(sums.Bbar == Approx(0.5 / 3));

    CHECK_THROWS_AS(pixelTimesTwoLevels(low, high), InputError);
    PixelTimerTotals shortMap = high;
    shortMap.cameraPaths.pop_back();
    CHECK_THROWS_AS(pixelTimesOneLevel(shortMap), InputError);
    PixelTimerTotals noLightPaths = high;
    noLightPaths.lightPathCount = 0;
    CHECK_THROWS_AS(pixelTimesOneLevel(noLightPaths), InputError);
    CHECK_THROWS_AS(timingSumsOfMaps({1.0}, {1.0}, times, 0), InputError);
}
