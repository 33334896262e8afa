// The optimiser (paper_notes.md 2.5-2.7) and the integer rays per pixel (2.8).
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <vector>

#include "ref/core/error.h"
#include "ref/core/rng.h"
#include "ref/optimiser/input_checks.h"
#include "ref/optimiser/optimiser.h"
#include "ref/optimiser/ray_rounding.h"

using namespace bdpm;

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

double relativeError(double value, double reference) { return std::abs(value / reference - 1.0); }

double uniformIn(PathRng& rng, double lo, double hi) { return lo + (hi - lo) * rng.uniform(); }

// A synthetic scene: per-pixel coefficients and times with known sums.
struct SyntheticScene {
    std::vector<double> A, B, C, tC, tM;
    double tL = 0.0;

    SyntheticScene(int pixelCount, uint64_t seed) {
        PathRng rng(seed, 0, RngRole::Test, 0);
        tL = uniformIn(rng, 2e-6, 4e-6);
        for (int p = 0; p < pixelCount; ++p) {
            A.push_back(uniformIn(rng, 0.0, 50.0));
            B.push_back(uniformIn(rng, 0.0, 1.0));
            C.push_back(uniformIn(rng, 0.0, 100.0));
            tC.push_back(uniformIn(rng, 1e-6, 3e-6));
            tM.push_back(uniformIn(rng, 1e-10, 1e-9));
        }
    }
    double mean(const std::vector<double>& values) const {
        double sum = 0.0;
        for (double v : values) sum += v;
        return sum / static_cast<double>(values.size());
    }
    TimingSums sums() const {
        TimingSums s;
        s.tL = tL;
        s.Abar = mean(A);
        s.Bbar = mean(B);
        for (std::size_t p = 0; p < A.size(); ++p) {
            s.hatAtC += A[p] * tC[p];
            s.hatAtM += A[p] * tM[p];
            s.hatBtC += B[p] * tC[p];
            s.hatBtM += B[p] * tM[p];
        }
        return s;
    }
    // The times of one run of the model (2) with the given per-iteration camera rays.
    TimingRun run(const std::vector<std::vector<double>>& raysPerIteration, double rayScale,
                  double lightPaths) const {
        TimingRun timing;
        timing.rayScale = rayScale;
        timing.lightPathCount = lightPaths;
        timing.iterationCount = static_cast<double>(raysPerIteration.size());
        for (const std::vector<double>& rays : raysPerIteration) {
            for (std::size_t p = 0; p < rays.size(); ++p) {
                timing.cameraTime += rays[p] * tC[p];
                timing.mergeTime += lightPaths * rays[p] * tM[p];
            }
            timing.lightTime += lightPaths * tL;
        }
        return timing;
    }
};

std::vector<double> scaledMap(const std::vector<double>& values, double scale) {
    std::vector<double> out(values.size());
    for (std::size_t p = 0; p < values.size(); ++p) out[p] = scale * values[p];
    return out;
}

}  // namespace

TEST_CASE("optimiser: time sums recovered exactly from the timing model", "[optimiser]") {
    const SyntheticScene scene(500, 3);
    const TimingSums truth = scene.sums();
    const double kA = 10.0 / truth.Abar;
    const double kB = 10.0 / truth.Bbar;
    const double lightPaths = 1e4;
    const std::vector<std::vector<double>> runA(3, scaledMap(scene.A, kA));
    const std::vector<std::vector<double>> runB(2, scaledMap(scene.B, kB));
    const TimingSums recovered = recoverTimingSums(scene.run(runA, kA, lightPaths),
                                                   scene.run(runB, kB, lightPaths), truth.Abar, truth.Bbar);
    // Sums of 500 positive terms in a different order and a scale and unscale: 1e-12.
    CHECK(relativeError(recovered.tL, truth.tL) < 1e-12);
    CHECK(relativeError(recovered.hatAtC, truth.hatAtC) < 1e-12);
    CHECK(relativeError(recovered.hatAtM, truth.hatAtM) < 1e-12);
    CHECK(relativeError(recovered.hatBtC, truth.hatBtC) < 1e-12);
    CHECK(relativeError(recovered.hatBtM, truth.hatBtM) < 1e-12);
    CHECK(recovered.Abar == truth.Abar);
    CHECK(recovered.Bbar == truth.Bbar);

    TimingRun bad = scene.run(runA, kA, lightPaths);
    bad.rayScale = 0.0;
    CHECK_THROWS_AS(recoverTimingSums(bad, scene.run(runB, kB, lightPaths), 1.0, 1.0), InputError);
    bad = scene.run(runA, kA, lightPaths);
    bad.cameraTime = -1.0;
    CHECK_THROWS_AS(recoverTimingSums(bad, scene.run(runB, kB, lightPaths), 1.0, 1.0), InputError);
}

TEST_CASE("optimiser: time sums from stochastically rounded rays are unbiased", "[optimiser]") {
    const SyntheticScene scene(300, 4);
    const TimingSums truth = scene.sums();
    const double kA = 2.0 / truth.Abar;  // about 2 rays per pixel: rounding matters
    const double lightPaths = 1e4;
    const int runCount = 400;
    double sumCamera = 0.0, sumCameraSquares = 0.0;
    double sumMerge = 0.0, sumMergeSquares = 0.0;
    for (int run = 0; run < runCount; ++run) {
        std::vector<double> rays(scene.A.size());
        for (std::size_t p = 0; p < rays.size(); ++p)
            rays[p] = stochasticRound(kA * scene.A[p], 77, static_cast<uint64_t>(run), p);
        const TimingRun timing = scene.run({rays}, kA, lightPaths);
        const double camera = cameraTimeSumFromRun(timing.cameraTime, kA, 1.0);
        const double merge = mergeTimeSumFromRun(timing.mergeTime, kA, lightPaths, 1.0);
        sumCamera += camera;
        sumCameraSquares += camera * camera;
        sumMerge += merge;
        sumMergeSquares += merge * merge;
    }
    const double n = runCount;
    const double meanCamera = sumCamera / n;
    const double meanMerge = sumMerge / n;
    const double errorCamera = std::sqrt((sumCameraSquares / n - meanCamera * meanCamera) / (n - 1.0));
    const double errorMerge = std::sqrt((sumMergeSquares / n - meanMerge * meanMerge) / (n - 1.0));
    // The rounding noise is real (a non-zero standard error) and the mean is within 4 standard errors.
    CHECK(errorCamera > 1e-4 * truth.hatAtC);
    CHECK(std::abs(meanCamera - truth.hatAtC) < 4.0 * errorCamera);
    CHECK(std::abs(meanMerge - truth.hatAtM) < 4.0 * errorMerge);
}

TEST_CASE("optimiser: optimise follows (5)-(9) and clamps n_C", "[optimiser]") {
    const SyntheticScene scene(400, 5);
    const TimingSums sums = scene.sums();
    const double eps = 0.05;
    const RaysForTolerance tolerance = raysForTolerance(sums, eps);
    REQUIRE(tolerance.meanCameraRays > 0.0);
    SECTION("inside the bounds") {
        const OptimalRays rays = optimise(scene.A, scene.B, {}, sums, eps, tolerance.meanCameraRays / 10.0,
                                          tolerance.meanCameraRays * 10.0, false);
        CHECK_FALSE(rays.cameraRaysClamped);
        CHECK(rays.meanCameraRays == tolerance.meanCameraRays);
        CHECK(rays.sigmaInf == sigmaInf(sums));
        CHECK(relativeError(rays.lightPathsReal, tolerance.lightPaths) < 1e-12);
        // The integer N_L is the best integer: scan every integer up to twice N_L*.
        double bestSigma = kInfinity;
        uint64_t bestLightPaths = 0;
        for (uint64_t lightPaths = 1; lightPaths <= 2 * static_cast<uint64_t>(rays.lightPathsReal) + 2;
             ++lightPaths) {
            const double sigma = sigmaOfRays(sums, static_cast<double>(lightPaths), rays.meanCameraRays);
            if (sigma < bestSigma) {
                bestSigma = sigma;
                bestLightPaths = lightPaths;
            }
        }
        CHECK(rays.lightPathCount == bestLightPaths);
        const double lightPaths = static_cast<double>(rays.lightPathCount);
        CHECK(rays.sigmaPredicted == sigmaOfRays(sums, lightPaths, rays.meanCameraRays));
        CHECK(rays.iterationTimePredicted == iterationTime(sums, lightPaths, rays.meanCameraRays));
        // The map is (5) at the integer N_L and its mean is n_C; (9) equals (2) on it.
        double mean = 0.0;
        for (double r : rays.cameraRayMap) mean += r / static_cast<double>(rays.cameraRayMap.size());
        CHECK(relativeError(mean, rays.meanCameraRays) < 1e-12);
        const double tau = partialTimes(sums.tL, lightPaths, scene.tC, scene.tM, rays.cameraRayMap).total();
        CHECK(relativeError(rays.iterationTimePredicted, tau) < 1e-12);
        // The rounding of N_L costs little: (S) within 1e-3 of (1 + eps) sigma_inf for N_L* in the thousands.
        CHECK(rays.sigmaPredicted == Approx((1.0 + eps) * rays.sigmaInf).epsilon(1e-3));
    }
    SECTION("n_C above ncMax and below ncMin") {
        const OptimalRays high = optimise(scene.A, scene.B, {}, sums, 1e-9, 5.0, 50.0, false);
        CHECK(high.cameraRaysForTolerance > 50.0);
        CHECK(high.cameraRaysClamped);
        CHECK(high.meanCameraRays == 50.0);
        CHECK(relativeError(high.lightPathsReal, optimalLightPaths(sums, 50.0)) < 1e-15);
        const OptimalRays low = optimise(scene.A, scene.B, {}, sums, 1e3, 5.0, 50.0, false);
        CHECK(low.cameraRaysForTolerance < 5.0);
        CHECK(low.meanCameraRays == 5.0);
    }
    SECTION("Abar, Bbar come from the clamped maps; negative and empty pixels are counted") {
        std::vector<double> A = scene.A;
        std::vector<double> B = scene.B;
        A[0] = -3.0;
        B[1] = -0.2;
        A[2] = B[2] = 0.0;
        TimingSums wrongAverages = sums;
        wrongAverages.Abar = 1e3;
        const OptimalRays rays = optimise(A, B, {}, wrongAverages, eps, 1.0, 100.0, false);
        CHECK(rays.negativePixelCount == 2);
        CHECK(rays.emptyPixelCount == 1);
        CHECK(rays.cameraRayMap[2] == 0.0);
        CHECK(rays.cameraRayMap[0] >= 0.0);
        A[0] = 0.0;
        B[1] = 0.0;
        CHECK(relativeError(rays.sums.Abar, scene.mean(A)) < 1e-15);
        CHECK(relativeError(rays.sums.Bbar, scene.mean(B)) < 1e-15);
    }
    SECTION("degenerate: B = 0 everywhere gives N_L* = inf, saturated at nlMax") {
        const std::vector<double> zero(scene.A.size(), 0.0);
        TimingSums noB = sums;
        noB.hatBtC = noB.hatBtM = 0.0;
        const OptimalRays rays = optimise(scene.A, zero, {}, noB, eps, 1.0, 1e6, false, 5e4);
        CHECK(rays.lightPathsReal == kInfinity);
        CHECK(rays.lightPathCount == 50000);
        CHECK(rays.lightPathsClamped);
        CHECK(std::isfinite(rays.meanCameraRays));
    }
    SECTION("degenerate: hat(A t_C) = 0 gives N_L = 1") {
        TimingSums noAtC = sums;
        noAtC.hatAtC = 0.0;
        const OptimalRays rays = optimise(scene.A, scene.B, {}, noAtC, eps, 1.0, 100.0, false);
        CHECK(rays.lightPathsReal == 0.0);
        CHECK(rays.lightPathCount == 1);
        CHECK(rays.lightPathsClamped);
    }
    SECTION("degenerate: eps = 0 gives n_C = ncMax") {
        const OptimalRays rays = optimise(scene.A, scene.B, {}, sums, 0.0, 1.0, 64.0, false);
        CHECK(rays.cameraRaysForTolerance == kInfinity);
        CHECK(rays.meanCameraRays == 64.0);
    }
    SECTION("invalid input throws") {
        CHECK_THROWS_AS(optimise(scene.A, {1.0}, {}, sums, eps, 1.0, 10.0, false), InputError);
        CHECK_THROWS_AS(optimise(scene.A, scene.B, {}, sums, eps, 1.0, 10.0, true), InputError);
        CHECK_THROWS_AS(optimise(scene.A, scene.B, {}, sums, -1.0, 1.0, 10.0, false), InputError);
        CHECK_THROWS_AS(optimise(scene.A, scene.B, {}, sums, eps, 20.0, 10.0, false), InputError);
        CHECK_THROWS_AS(optimise(scene.A, scene.B, {}, sums, eps, 0.0, 10.0, false), InputError);
        CHECK_THROWS_AS(optimise({}, {}, {}, sums, eps, 1.0, 10.0, false), InputError);
    }
}

TEST_CASE("optimiser: the exact variant and its distance from the paper's map", "[optimiser]") {
    const SyntheticScene scene(400, 6);
    const TimingSums sums = scene.sums();
    const OptimalRays paper = optimise(scene.A, scene.B, scene.C, sums, 0.05, 5.0, 50.0, false);
    const OptimalRays exact = optimise(scene.A, scene.B, scene.C, sums, 0.05, 5.0, 50.0, true);
    CHECK(exact.lightTermKept);
    CHECK(exact.lightPathCount == paper.lightPathCount);
    CHECK(exact.meanCameraRays == paper.meanCameraRays);
    // Homogeneous D0 lies between the paper's D of (4) and its worst pixel under (D').
    CHECK(exact.noiseLevelWithLightTerm > exact.noiseLevelPaper);
    CHECK(exact.noiseLevelWithLightTerm < exact.worstVarianceOfPaperMap);
    CHECK(exact.maxRelativeRayChange > 0.0);
    double mean = 0.0;
    for (double r : exact.cameraRayMap) mean += r / static_cast<double>(exact.cameraRayMap.size());
    CHECK(relativeError(mean, exact.meanCameraRays) < 1e-12);

    const std::vector<double> noC(scene.A.size(), 0.0);
    const OptimalRays same = optimise(scene.A, scene.B, noC, sums, 0.05, 5.0, 50.0, true);
    // Bisection to adjacent doubles: a few ulps from (5).
    CHECK(same.maxRelativeRayChange < 1e-13);
    CHECK(relativeError(same.noiseLevelWithLightTerm, same.noiseLevelPaper) < 1e-13);
}

TEST_CASE("optimiser: the paper's rounding max(1, round(x)) raises the mean", "[optimiser][rounding]") {
    CHECK(paperRound(0.0) == 1);
    CHECK(paperRound(0.2) == 1);
    CHECK(paperRound(1.49) == 1);
    CHECK(paperRound(1.5) == 2);
    CHECK(paperRound(2.5) == 3);
    CHECK(paperRound(5.0) == 5);
    // A map with many x < 1.5: x uniform in [0.1, 1.4] has mean 0.75, every count is 1.
    double sumX = 0.0;
    double sumRounded = 0.0;
    for (int k = 0; k < 1000; ++k) {
        const double x = 0.1 + 1.3 * (k + 0.5) / 1000.0;
        sumX += x;
        sumRounded += paperRound(x);
    }
    CHECK(sumRounded / 1000.0 == 1.0);
    CHECK(sumRounded > 1.3 * sumX);
    CHECK_THROWS_AS(paperRound(-0.1), InputError);
    CHECK_THROWS_AS(paperRound(std::nan("")), InputError);
    CHECK_THROWS_AS(paperRound(5e9), InputError);
}

TEST_CASE("optimiser: stochastic rounding is unbiased", "[optimiser][rounding]") {
    for (double x : {0.0, 0.3, 2.7, 5.0, 11.999, 0.5}) {
        const int drawCount = 100000;
        double sum = 0.0;
        int outsideCount = 0;
        for (int k = 0; k < drawCount; ++k) {
            const uint32_t count = stochasticRound(x, 9, static_cast<uint64_t>(k), 42);
            if (count != std::floor(x) && count != std::floor(x) + 1.0) ++outsideCount;
            sum += count;
        }
        CHECK(outsideCount == 0);
        const double fraction = x - std::floor(x);
        const double standardError = std::sqrt(fraction * (1.0 - fraction) / drawCount);
        // 4 standard errors; integers have none and must be exact.
        CHECK(std::abs(sum / drawCount - x) <= 4.0 * standardError + 1e-12);
    }
    CHECK(stochasticRound(2.7, 1, 2, 3) == stochasticRound(2.7, 1, 2, 3));
}

TEST_CASE("optimiser: fractional allocation averages to x within 1/K", "[optimiser][rounding]") {
    PathRng rng(13, 0, RngRole::Test, 0);
    for (uint64_t pixel = 0; pixel < 200; ++pixel) {
        const double x = pixel < 5 ? static_cast<double>(pixel) : 20.0 * rng.uniform();
        for (int iterationCount : {1, 7, 100, 1000}) {
            double sum = 0.0;
            int outsideCount = 0;
            for (int k = 0; k < iterationCount; ++k) {
                const uint32_t count = fractionalAllocation(x, 5, static_cast<uint64_t>(k), pixel);
                if (count != std::floor(x) && count != std::ceil(x)) ++outsideCount;
                sum += count;
            }
            CHECK(outsideCount == 0);
            // The sum telescopes to K floor(x) + floor(K frac(x) + phase): strictly within 1 of K x.
            CHECK(std::abs(sum / iterationCount - x) < 1.0 / iterationCount);
        }
    }
    // Each iteration is unbiased over the per-pixel phases: mean over 100000 pixels within 4 standard errors.
    const double x = 3.35;
    const int pixelCount = 100000;
    for (uint64_t iteration : {0u, 1u, 17u}) {
        double sum = 0.0;
        for (int p = 0; p < pixelCount; ++p)
            sum += fractionalAllocation(x, 5, iteration, static_cast<uint64_t>(p));
        CHECK(std::abs(sum / pixelCount - x) < 4.0 * std::sqrt(0.35 * 0.65 / pixelCount));
    }
    CHECK(roundCameraRays(RoundingRule::Fractional, 2.5, 1, 4, 8) == fractionalAllocation(2.5, 1, 4, 8));
    CHECK(roundCameraRays(RoundingRule::Stochastic, 2.5, 1, 4, 8) == stochasticRound(2.5, 1, 4, 8));
    CHECK(roundCameraRays(RoundingRule::Paper, 2.5, 1, 4, 8) == 3);
}

TEST_CASE("optimiser: roundCameraRayMap applies a rule to each pixel of a map", "[optimiser][rounding]") {
    const std::vector<double> map = {0.2, 1.5, 2.49, 7.0, 0.0};
    const std::vector<double> paper = roundCameraRayMap(RoundingRule::Paper, map, 3, 0);
    CHECK(paper == std::vector<double>{1, 2, 2, 7, 1});
    for (const RoundingRule rule : {RoundingRule::Fractional, RoundingRule::Stochastic}) {
        const std::vector<double> rounded = roundCameraRayMap(rule, map, 3, 5);
        for (size_t p = 0; p < map.size(); ++p) CHECK(rounded[p] == roundCameraRays(rule, map[p], 3, 5, p));
    }
    CHECK_THROWS_AS(roundCameraRayMap(RoundingRule::Paper, {-1.0}, 0, 0), InputError);
}

TEST_CASE("input checks: one message naming where, what and the value", "[optimiser]") {
    using namespace bdpm::input_checks;
    CHECK_THROWS_WITH(requirePositiveFinite("optimiser", 0.0, "eps"),
                      "optimiser: eps must be finite and > 0, got 0.000000");
    CHECK_THROWS_WITH(requireNonNegativeFinite("rms objective", -1.0, "t_L"),
                      "rms objective: t_L must be finite and >= 0, got -1.000000");
    CHECK_THROWS_AS(requireNonNegativeFinite("x", std::nan(""), "y"), InputError);
    CHECK_THROWS_AS(requirePositiveFinite("x", HUGE_VAL, "y"), InputError);
    CHECK_NOTHROW(requireNonNegativeFinite("x", 0.0, "y"));
    CHECK_THROWS_WITH(requireMapsOfOneSize("time sums", {{"A", 4}, {"B", 4}, {"t_C", 3}}),
                      "time sums: A, B, t_C must be non-empty maps of one size, got 4, 4, 3");
    CHECK_THROWS_WITH(requireMapsOfOneSize("objectives", {{"A", 0}, {"B", 0}}),
                      "objectives: A, B must be non-empty maps of one size, got 0, 0");
    CHECK_NOTHROW(requireMapsOfOneSize("objectives", {{"A", 2}, {"B", 2}}));
    // Through the optimiser: the maps' sizes are named.
    CHECK_THROWS_WITH(optimise({1, 2}, {1}, {}, TimingSums{}, 0, 1, 10, false, 1e9),
                      "optimiser: A, B must be non-empty maps of one size, got 2, 1");
}
