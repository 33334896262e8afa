// The objectives beyond the paper (paper_notes.md section 6): rms (R1)-(R5), relative (Q1)-(Q3), the robust
// per-pixel times (T1)-(T2) and the predictions under each rounding (P1)-(P3), each against a brute-force
// search or an enumeration on synthetic maps, and their degenerate inputs.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "ref/core/error.h"
#include "ref/core/rng.h"
#include "ref/io/exr_io.h"
#include "ref/io/json.h"
#include "ref/io/timing_maps.h"
#include "ref/optimiser/mean_variance_rays.h"
#include "ref/optimiser/objective_predictions.h"
#include "ref/optimiser/objectives.h"
#include "ref/optimiser/paper_formulas.h"
#include "ref/optimiser/pixel_times.h"
#include "ref/optimiser/ray_rounding.h"
#include "ref/optimiser/relative_noise_rays.h"

using namespace bdpm;

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

double relativeError(double value, double reference) { return std::abs(value / reference - 1.0); }

double logUniform(PathRng& rng, double lo, double hi) {
    return lo * std::exp(std::log(hi / lo) * rng.uniform());
}

double meanOf(const std::vector<double>& values) {
    double sum = 0.0;
    for (double v : values) sum += v;
    return sum / static_cast<double>(values.size());
}

// Synthetic pixels whose A, B, C, times and luminances spread over decades, so that the objectives differ.
struct SyntheticPixels {
    std::vector<double> A, B, C, I;
    PixelTimes times;
    double tL = 0.0;

    SyntheticPixels(int pixelCount, uint64_t seed) {
        PathRng rng(seed, 0, RngRole::Test, 0);
        tL = logUniform(rng, 1e-6, 4e-6);
        for (int p = 0; p < pixelCount; ++p) {
            A.push_back(logUniform(rng, 0.1, 100.0));
            B.push_back(logUniform(rng, 1e-3, 10.0));
            C.push_back(logUniform(rng, 1e-3, 5.0));
            I.push_back(logUniform(rng, 0.02, 2.0));
            times.cameraTime.push_back(logUniform(rng, 5e-7, 5e-6));
            times.mergeTime.push_back(logUniform(rng, 1e-10, 2e-9));
        }
    }
    MeanVarianceProblem problem() const { return makeMeanVarianceProblem(A, B, times, tL); }
    NoiseModel model(bool keepLightTerm, const std::vector<double>& weights) const {
        return NoiseModel{A, B, C, keepLightTerm, weights, times, tL};
    }
    ObjectiveInputs inputs() const {
        return ObjectiveInputs{A, B, C, I, timingSumsFromMaps(A, B, times, tL), times};
    }
};

// The per-pixel evaluation of the paper's (2), (4) and (1), independent of the closed forms.
struct PerPixelSigma {
    double tau = 0.0;
    std::vector<double> variance;  // D(p) of (4)
    double worst() const { return tau * *std::max_element(variance.begin(), variance.end()); }
    double mean() const { return tau * meanOf(variance); }
};

PerPixelSigma perPixelSigma(const SyntheticPixels& s, double lightPaths, const std::vector<double>& rays) {
    PerPixelSigma result;
    result.tau = partialTimes(s.tL, lightPaths, s.times.cameraTime, s.times.mergeTime, rays).total();
    for (size_t p = 0; p < rays.size(); ++p)
        result.variance.push_back(varianceNoLightTerm(s.A[p], s.B[p], lightPaths, rays[p]));
    return result;
}

// Random allocations with the same iteration time as `rays`: each N_C(p) multiplied by a log-uniform factor
// in [1/spread, spread], then all scaled so that (2) gives the same tau. Calls visit(candidate).
template <typename Visit>
void sameTimeAllocations(const SyntheticPixels& s, double lightPaths, const std::vector<double>& rays,
                         int count, double spread, uint64_t seed, const Visit& visit) {
    const double cameraBudget =
        partialTimes(s.tL, lightPaths, s.times.cameraTime, s.times.mergeTime, rays).total() -
        s.tL * lightPaths;
    std::vector<double> candidate(rays.size());
    for (int k = 0; k < count; ++k) {
        PathRng rng(seed, static_cast<uint64_t>(k), RngRole::Test, 1);
        double cost = 0.0;
        for (size_t p = 0; p < rays.size(); ++p) {
            candidate[p] = rays[p] * logUniform(rng, 1.0 / spread, spread);
            cost += candidate[p] * (s.times.cameraTime[p] + lightPaths * s.times.mergeTime[p]);
        }
        for (double& value : candidate) value *= cameraBudget / cost;
        visit(candidate);
    }
}

}  // namespace

TEST_CASE("objectives: (R1) meets the Lagrange condition and no allocation of its time has a lower mean D",
          "[objectives]") {
    const SyntheticPixels s(3, 11);
    const MeanVarianceProblem problem = s.problem();
    const double lightPaths = 700.0, meanRays = 7.0;
    const std::vector<double> rays = meanVarianceRayMap(problem, lightPaths, meanRays);
    // Sums of 3 terms: 1e-14.
    CHECK(relativeError(meanOf(rays), meanRays) < 1e-14);
    // Lagrange: d(sum_p g/N_C)/dN_C(p) = -g/N_C^2 = -lambda s(p), the same lambda in every pixel.
    std::vector<double> multiplier;
    for (size_t p = 0; p < rays.size(); ++p) {
        const double g = s.A[p] / lightPaths + s.B[p];
        const double cost = s.times.cameraTime[p] + lightPaths * s.times.mergeTime[p];
        multiplier.push_back(g / (rays[p] * rays[p] * cost));
    }
    for (double m : multiplier) CHECK(relativeError(m, multiplier[0]) < 1e-13);

    // A scan of the simplex of camera-time shares b(p) = N_C(p) s(p) / sum: the iteration time is the same
    // for every point, and mean D = (1/P) sum_p g(p) s(p) / (b(p) T). Step 1e-3 in the shares.
    const PerPixelSigma optimum = perPixelSigma(s, lightPaths, rays);
    const double cameraBudget = optimum.tau - s.tL * lightPaths;
    double bestScan = kInfinity;
    const int steps = 1000;
    for (int i = 1; i < steps; ++i)
        for (int j = 1; i + j < steps; ++j) {
            const double shares[3] = {double(i) / steps, double(j) / steps, double(steps - i - j) / steps};
            double meanVariance = 0.0;
            for (int p = 0; p < 3; ++p) {
                const double cost = s.times.cameraTime[p] + lightPaths * s.times.mergeTime[p];
                const double paths = shares[p] * cameraBudget / cost;
                meanVariance += varianceNoLightTerm(s.A[p], s.B[p], lightPaths, paths) / 3.0;
            }
            bestScan = std::min(bestScan, meanVariance * optimum.tau);
        }
    // Nothing on the grid is below the optimum (beyond rounding, 1e-12); the grid's best is within the
    // second-order error of a 1e-3 step (mean D is smooth in the shares at the optimum): 1e-4.
    CHECK(bestScan >= optimum.mean() * (1.0 - 1e-12));
    CHECK(bestScan <= optimum.mean() * (1.0 + 1e-4));

    // Six pixels, random allocations of the same time: none has a lower mean D.
    const SyntheticPixels six(6, 12);
    const std::vector<double> sixRays = meanVarianceRayMap(six.problem(), lightPaths, meanRays);
    const double sixMean = perPixelSigma(six, lightPaths, sixRays).mean();
    double bestRandom = kInfinity;
    sameTimeAllocations(six, lightPaths, sixRays, 20000, 3.0, 5, [&](const std::vector<double>& candidate) {
        bestRandom = std::min(bestRandom, perPixelSigma(six, lightPaths, candidate).mean());
    });
    CHECK(bestRandom >= sixMean * (1.0 - 1e-12));
}

TEST_CASE("objectives: (R2) and (R3) equal the per-pixel (1), (2), (4); (R3) is convex in ln N_L",
          "[objectives]") {
    for (uint64_t seed = 1; seed <= 4; ++seed) {
        const SyntheticPixels s(200, seed);
        const MeanVarianceProblem problem = s.problem();
        for (double lightPaths : {1.0, 37.0, 1e3, 1e5})
            for (double meanRays : {0.5, 5.0, 80.0}) {
                const std::vector<double> rays = meanVarianceRayMap(problem, lightPaths, meanRays);
                // Sums of 200 positive terms in a different order: 1e-12.
                CHECK(relativeError(meanVarianceSigma(problem, lightPaths, meanRays),
                                    perPixelSigma(s, lightPaths, rays).mean()) < 1e-12);
            }
        CHECK(meanVarianceSigma(problem, 1e3, kInfinity) == meanVarianceLimit(problem, 1e3));
    }
    // Second differences of (R3) on a grid in u = ln N_L are >= 0 up to rounding (1e-9 of the value, far
    // above the 1e-16 rounding of each value and far below the curvature of a step of 0.01).
    const MeanVarianceProblem problem = SyntheticPixels(50, 9).problem();
    const double step = 0.01;
    for (double u = step; u < 18.0; u += step) {
        const double left = meanVarianceLimit(problem, std::exp(u - step));
        const double middle = meanVarianceLimit(problem, std::exp(u));
        const double right = meanVarianceLimit(problem, std::exp(u + step));
        REQUIRE(left + right - 2.0 * middle >= -1e-9 * middle);
    }
}

TEST_CASE("objectives: the rms optimum (R4)-(R5) agrees with a brute-force search over N_L and n_C",
          "[objectives]") {
    const SyntheticPixels s(5, 21);
    const MeanVarianceProblem problem = s.problem();
    const double eps = 0.1, nlMax = 1e7;
    const OptimalRays rays = optimiseMeanVariance(problem, eps, 1e-6, 1e6, nlMax);
    REQUIRE_FALSE(rays.cameraRaysClamped);

    // Brute force: mean D tau per pixel ((2), (4)) of the map (R1) on a grid of 20001 points in ln N_L;
    // the limit at n_C = 1e15, then the smallest n_C whose best grid point reaches (1 + eps) times it, by
    // bisection on n_C.
    const int gridPoints = 20001;
    std::vector<double> grid(gridPoints);
    for (int k = 0; k < gridPoints; ++k) grid[k] = std::exp(std::log(nlMax) * k / (gridPoints - 1));
    auto bestOverGrid = [&](double meanRays, double* argmin) {
        double best = kInfinity;
        for (double lightPaths : grid) {
            const double sigma =
                perPixelSigma(s, lightPaths, meanVarianceRayMap(problem, lightPaths, meanRays)).mean();
            if (sigma < best) best = sigma, *argmin = lightPaths;
        }
        return best;
    };
    double limitArgmin = 0.0, toleranceArgmin = 0.0;
    const double limit = bestOverGrid(1e15, &limitArgmin);
    double lo = 1e-6, hi = 1e6;
    for (int step = 0; step < 40; ++step) {
        const double middle = std::sqrt(lo * hi);
        (bestOverGrid(middle, &toleranceArgmin) <= (1.0 + eps) * limit ? hi : lo) = middle;
    }
    bestOverGrid(hi, &toleranceArgmin);
    // The grid's step of 8e-4 in ln N_L puts the grid's minima within (8e-4)^2 of the true ones; the
    // bisection ends at 2e-11 in ln n_C. n_C moves by the relative excess error over eps: 1e-4. The N_L of a
    // flat minimum is known to the square root of the value's error, with the grid's step: 1e-2.
    CHECK(relativeError(rays.sigmaInf, limit) < 1e-6);
    CHECK(relativeError(rays.lightPathsInf, limitArgmin) < 1e-2);
    CHECK(relativeError(rays.cameraRaysForTolerance, hi) < 1e-4);
    CHECK(relativeError(rays.lightPathsReal, toleranceArgmin) < 1e-2);
    // The integer N_L is the better neighbour, and (R2) there is within 1e-6 of (1 + eps) sigma_inf (N_L
    // in the hundreds, so rounding it costs (1/N_L)^2 of the curvature).
    const double lightPaths = static_cast<double>(rays.lightPathCount);
    CHECK(std::abs(lightPaths - rays.lightPathsReal) < 1.0);
    for (double neighbour : {lightPaths - 1.0, lightPaths + 1.0})
        CHECK(rays.sigmaPredicted <= meanVarianceSigma(problem, neighbour, rays.meanCameraRays));
    CHECK(relativeError(rays.sigmaPredicted, (1.0 + eps) * rays.sigmaInf) < 1e-5);
    CHECK(rays.cameraRayMap == meanVarianceRayMap(problem, lightPaths, rays.meanCameraRays));
    CHECK(relativeError(rays.iterationTimePredicted, perPixelSigma(s, lightPaths, rays.cameraRayMap).tau) <
          1e-14);

    SECTION("n_C clamped: N_L is the integer minimum of (R2) at the bound") {
        const OptimalRays clamped =
            optimiseMeanVariance(problem, eps, 1e-6, rays.cameraRaysForTolerance / 20.0);
        CHECK(clamped.cameraRaysClamped);
        double bestSigma = kInfinity, bestLightPaths = 0.0;
        for (double n = 1.0; n <= 20.0 * rays.lightPathsReal; n += 1.0) {
            const double sigma = meanVarianceSigma(problem, n, clamped.meanCameraRays);
            if (sigma < bestSigma) bestSigma = sigma, bestLightPaths = n;
        }
        CHECK(static_cast<double>(clamped.lightPathCount) == bestLightPaths);
    }
}

TEST_CASE("objectives: the relative map makes D/I^2 homogeneous and minimises the worst of it",
          "[objectives]") {
    const SyntheticPixels s(6, 31);
    const RelativeWeights weights = relativeWeights(s.I, 0.01);
    REQUIRE(weights.flooredPixelCount == 0);
    ObjectiveSettings settings;
    settings.objective = Objective::Relative;
    settings.ncMin = 1e-6;
    settings.ncMax = 1e6;
    const ObjectiveRays chosen = optimiseForObjective(s.inputs(), settings);
    REQUIRE_FALSE(chosen.rays.cameraRaysClamped);
    const double lightPaths = static_cast<double>(chosen.rays.lightPathCount);
    // [Eq. (Q2)] D(p) w(p) is the same in every pixel (1e-13: one division per pixel).
    const PerPixelSigma optimum = perPixelSigma(s, lightPaths, chosen.rays.cameraRayMap);
    for (size_t p = 0; p < s.A.size(); ++p)
        CHECK(relativeError(optimum.variance[p] * weights.weights[p],
                            optimum.variance[0] * weights.weights[0]) < 1e-13);
    const double worstRelative = optimum.tau * optimum.variance[0] * weights.weights[0];
    CHECK(relativeError(chosen.real.worstRelativeSigma, worstRelative) < 1e-13);
    CHECK(relativeError(chosen.rays.sigmaPredicted, worstRelative) < 1e-12);
    // No allocation of the same time has a lower worst relative variance.
    double bestRandom = kInfinity;
    sameTimeAllocations(s, lightPaths, chosen.rays.cameraRayMap, 20000, 3.0, 6,
                        [&](const std::vector<double>& candidate) {
                            const PerPixelSigma sigma = perPixelSigma(s, lightPaths, candidate);
                            double worst = 0.0;
                            for (size_t p = 0; p < candidate.size(); ++p)
                                worst = std::max(worst, sigma.tau * sigma.variance[p] * weights.weights[p]);
                            bestRandom = std::min(bestRandom, worst);
                        });
    CHECK(bestRandom >= worstRelative * (1.0 - 1e-12));

    // Brute force over N_L and n_C, per pixel: the worst relative sigma of (5) on the weighted maps on a grid
    // of 20001 points in ln N_L; its limit, then the smallest n_C that reaches (1 + eps) times it.
    const std::vector<double> wA = weightedMap(s.A, weights.weights), wB = weightedMap(s.B, weights.weights);
    const double nlMax = 1e7;
    auto bestOverGrid = [&](double meanRays, double* argmin) {
        double best = kInfinity;
        for (int k = 0; k <= 20000; ++k) {
            const double n = std::exp(std::log(nlMax) * k / 20000.0);
            const std::vector<double> rays = cameraRayMap(wA, wB, n, meanRays).rays;
            const PerPixelSigma sigma = perPixelSigma(s, n, rays);
            double worst = 0.0;
            for (size_t p = 0; p < rays.size(); ++p)
                worst = std::max(worst, sigma.tau * sigma.variance[p] * weights.weights[p]);
            if (worst < best) best = worst, *argmin = n;
        }
        return best;
    };
    double limitArgmin = 0.0, toleranceArgmin = 0.0;
    const double limit = bestOverGrid(1e15, &limitArgmin);
    double lo = 1e-6, hi = 1e6;
    for (int step = 0; step < 40; ++step) {
        const double middle = std::sqrt(lo * hi);
        (bestOverGrid(middle, &toleranceArgmin) <= (1.0 + settings.eps) * limit ? hi : lo) = middle;
    }
    bestOverGrid(hi, &toleranceArgmin);
    // The same tolerances as for rms, for the same grid and bisection.
    CHECK(relativeError(chosen.rays.sigmaInf, limit) < 1e-6);
    CHECK(relativeError(chosen.rays.cameraRaysForTolerance, hi) < 1e-4);
    CHECK(relativeError(chosen.rays.lightPathsReal, toleranceArgmin) < 1e-2);
}

TEST_CASE("objectives: no allocation of the same time has a lower worst sigma than the paper's (5)",
          "[objectives]") {
    const SyntheticPixels s(6, 41);
    const double lightPaths = 900.0;
    const std::vector<double> rays = cameraRayMap(s.A, s.B, lightPaths, 6.0).rays;
    const double worst = perPixelSigma(s, lightPaths, rays).worst();
    double bestRandom = kInfinity;
    sameTimeAllocations(s, lightPaths, rays, 20000, 3.0, 7, [&](const std::vector<double>& candidate) {
        bestRandom = std::min(bestRandom, perPixelSigma(s, lightPaths, candidate).worst());
    });
    CHECK(bestRandom >= worst * (1.0 - 1e-12));
}

TEST_CASE("objectives: each objective wins on its own measure at equal time", "[objectives]") {
    // The three shapes at one N_L, each scaled to the iteration time of the rms map: by (1) the noise after
    // equal time is then sigma = D tau of equal tau, and each shape is the optimum of its own measure there.
    const SyntheticPixels s(40, 51);
    const double lightPaths = 1000.0;
    const std::vector<double> w = relativeWeights(s.I).weights;
    const std::vector<double> rmsRays = meanVarianceRayMap(s.problem(), lightPaths, 8.0);
    const double tau = partialTimes(s.tL, lightPaths, s.times.cameraTime, s.times.mergeTime, rmsRays).total();
    auto atTime = [&](std::vector<double> rays) {
        double cost = 0.0;
        for (size_t p = 0; p < rays.size(); ++p)
            cost += rays[p] * (s.times.cameraTime[p] + lightPaths * s.times.mergeTime[p]);
        for (double& r : rays) r *= (tau - s.tL * lightPaths) / cost;
        return rays;
    };
    const NoiseModel model = s.model(false, w);
    const NoiseMeasures homogeneous =
        predictNoise(model, lightPaths, atTime(cameraRayMap(s.A, s.B, lightPaths, 8.0).rays));
    const NoiseMeasures rms = predictNoise(model, lightPaths, rmsRays);
    const NoiseMeasures relative =
        predictNoise(model, lightPaths,
                     atTime(cameraRayMap(weightedMap(s.A, w), weightedMap(s.B, w), lightPaths, 8.0).rays));
    // Equal time to 1e-14 (one scale factor).
    CHECK(relativeError(homogeneous.iterationTime, tau) < 1e-14);
    CHECK(relativeError(relative.iterationTime, tau) < 1e-14);
    CHECK(homogeneous.worstSigma < rms.worstSigma);
    CHECK(homogeneous.worstSigma < relative.worstSigma);
    CHECK(rms.meanSigma < homogeneous.meanSigma);
    CHECK(rms.meanSigma < relative.meanSigma);
    CHECK(relative.worstRelativeSigma < homogeneous.worstRelativeSigma);
    CHECK(relative.worstRelativeSigma < rms.worstRelativeSigma);
    CHECK(parseObjective("rms") == Objective::Rms);
    CHECK(std::string(objectiveName(parseObjective("relative"))) == "relative");
    CHECK_THROWS_AS(parseObjective("worst"), InputError);
}

TEST_CASE("objectives: predictions (P1)-(P3) equal the per-pixel noise of each rounding", "[objectives]") {
    const SyntheticPixels s(30, 61);
    std::vector<double> rays;
    PathRng rng(3, 0, RngRole::Test, 2);
    for (size_t p = 0; p < s.A.size(); ++p) rays.push_back(p == 0 ? 0.3 : logUniform(rng, 0.2, 20.0));
    const std::vector<double> w = relativeWeights(s.I).weights;
    const double lightPaths = 500.0;
    for (bool keepLightTerm : {false, true}) {
        const NoiseModel model = s.model(keepLightTerm, w);
        const std::vector<double> C = keepLightTerm ? s.C : std::vector<double>(s.C.size(), 0.0);
        // [Eq. (P1)] against (3) of the paper (sigmaMap).
        const std::vector<double> sigma =
            sigmaMap(s.A, s.B, C, lightPaths, rays, s.tL, s.times.cameraTime, s.times.mergeTime);
        const NoiseMeasures real = predictNoise(model, lightPaths, rays);
        CHECK(relativeError(real.worstSigma, *std::max_element(sigma.begin(), sigma.end())) < 1e-14);
        CHECK(relativeError(real.meanSigma, meanOf(sigma)) < 1e-13);
        double worstRelative = 0.0, meanRelative = 0.0;
        for (size_t p = 0; p < sigma.size(); ++p) {
            worstRelative = std::max(worstRelative, sigma[p] * w[p]);
            meanRelative += sigma[p] * w[p] / static_cast<double>(sigma.size());
        }
        CHECK(relativeError(real.worstRelativeSigma, worstRelative) < 1e-14);
        CHECK(relativeError(real.meanRelativeSigma, meanRelative) < 1e-13);
        CHECK(relativeError(real.meanCameraRays, meanOf(rays)) < 1e-14);

        // [Eq. (P2)] the paper's integers.
        std::vector<double> rounded;
        for (double x : rays) rounded.push_back(paperRound(x));
        const std::vector<double> roundedSigma =
            sigmaMap(s.A, s.B, C, lightPaths, rounded, s.tL, s.times.cameraTime, s.times.mergeTime);
        const NoiseMeasures paper = predictNoise(model, lightPaths, rays, RoundingRule::Paper);
        CHECK(relativeError(paper.meanSigma, meanOf(roundedSigma)) < 1e-13);
        CHECK(relativeError(paper.meanCameraRays, meanOf(rounded)) < 1e-14);

        // [Eq. (P3)] the fractional and stochastic rules give the real tau; without C also the real D.
        const NoiseMeasures fractional = predictNoise(model, lightPaths, rays, RoundingRule::Fractional);
        const NoiseMeasures stochastic = predictNoise(model, lightPaths, rays, RoundingRule::Stochastic);
        CHECK(fractional.iterationTime == real.iterationTime);
        CHECK(stochastic.meanSigma == fractional.meanSigma);
        if (keepLightTerm)
            CHECK(fractional.meanSigma > real.meanSigma);
        else
            CHECK(fractional.meanSigma == real.meanSigma);
    }
}

TEST_CASE("objectives: (P3) is the variance of the per-camera-path average over K iterations",
          "[objectives]") {
    // One pixel whose iteration k has n_k camera paths sharing the N_L light paths: Var(sum of its L_j) is
    // n_k g + n_k^2 c (g = A/N_L + B, c = C/N_L, from (D')), and the per-path average over K iterations has
    // variance sum_k (n_k g + n_k^2 c) / (sum_k n_k)^2; K times it is the per-iteration D that (P3) predicts.
    const double g = 0.7, c = 0.4;
    const int K = 100000;
    for (double x : {0.3, 1.0, 2.5, 7.25, 13.9}) {
        INFO("x = " << x);
        const double fraction = x - std::floor(x);
        const double predicted = g / x + c * (1.0 + fraction * (1.0 - fraction) / (x * x));
        // Fractional: the sums over K iterations deviate from K times their means by less than 1 and
        // 2 floor(x) + 1 (the allocation telescopes): a relative error below 10/(K x).
        double paths = 0.0, variance = 0.0;
        for (int k = 0; k < K; ++k) {
            const double n = fractionalAllocation(x, 5, static_cast<uint64_t>(k), 17);
            paths += n;
            variance += n * g + n * n * c;
        }
        CHECK(relativeError(K * variance / (paths * paths), predicted) < 10.0 / (K * x));
        // Stochastic: E[n] = x and E[n^2] = x^2 + f(1 - f), the same second moment; the sample mean of n^2
        // within 4 of its standard errors.
        double sumSquares = 0.0, sumFourth = 0.0;
        for (int k = 0; k < K; ++k) {
            const double n = stochasticRound(x, 9, static_cast<uint64_t>(k), 3);
            sumSquares += n * n;
            sumFourth += n * n * n * n;
        }
        const double meanSquare = sumSquares / K;
        const double error = std::sqrt((sumFourth / K - meanSquare * meanSquare) / (K - 1.0));
        CHECK(std::abs(meanSquare - (x * x + fraction * (1.0 - fraction))) <= 4.0 * error + 1e-12);
    }
}

TEST_CASE("objectives: (T1) a window whose median is not positive falls back: a camera path is never free",
          "[objectives]") {
    // Object 0 timed at 1e-6 s (camera) and 2e-10 s (merge) except a 5x5 block whose timer read <= 0 (noise
    // around a small cost, clamped): the block's centre takes the object's median, not 0. An object timed
    // <= 0 everywhere takes the image's median.
    const int width = 12, height = 9;
    const size_t n = static_cast<size_t>(width) * height;
    std::vector<double> camera(n, 1e-6), merge(n, 2e-10), paths(n, 10.0);
    std::vector<int> objects(n, 0);
    for (int y = 2; y <= 6; ++y)
        for (int x = 1; x <= 5; ++x) {
            const size_t p = static_cast<size_t>(y) * width + x;
            camera[p] = (x + y) % 2 ? -3e-7 : 0.0;
            merge[p] = 0.0;
        }
    for (int y = 0; y < height; ++y) objects[static_cast<size_t>(y) * width + 11] = 1;  // a column of its own
    for (int y = 0; y < height; ++y) camera[static_cast<size_t>(y) * width + 11] = -1e-7;
    const PixelTimes robust = robustPixelTimes(camera, merge, paths, objects, width, height);
    const size_t centre = 4 * width + 3;
    CHECK(robust.cameraTime[centre] == 1e-6);
    CHECK(robust.mergeTime[centre] == 2e-10);
    CHECK(robust.cameraTime[4 * width + 11] == 1e-6);  // object 1's median is < 0: the image's
    for (size_t p = 0; p < n; ++p) {
        CHECK(robust.cameraTime[p] > 0);
        CHECK(robust.mergeTime[p] > 0);
    }
}

TEST_CASE("objectives: (T1) removes sparse time spikes and keeps objects apart; (T2) meets the sums",
          "[objectives]") {
    const int width = 20, height = 12;
    const size_t n = static_cast<size_t>(width) * height;
    std::vector<double> camera(n), merge(n), paths(n, 10.0);
    std::vector<int> objects(n);
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            const size_t p = static_cast<size_t>(y) * width + x;
            objects[p] = x < 10 ? 0 : 1;
            camera[p] = (x < 10 ? 1e-6 : 3e-6) + 1e-8 * y;  // a step between objects, a ramp in y
            merge[p] = x < 10 ? 2e-10 : 5e-10;
        }
    // Spikes, a negative noisy value, and an untimed pixel inside object 0.
    const size_t spike = 5 * width + 4, negative = 6 * width + 14, untimed = 7 * width + 3;
    camera[spike] = 1e-3;
    merge[negative] = -4e-9;
    paths[untimed] = 0.0;
    camera[untimed] = 0.0;
    const PixelTimes robust = robustPixelTimes(camera, merge, paths, objects, width, height);
    // In the interior of an object the 5x5 median of a ramp in y with one spike is the ramp itself: the
    // spike and one ramp value swap ranks only across the median when they lie on one side of it.
    for (int y = 2; y < height - 2; ++y)
        for (int x : {4, 15}) {
            const size_t p = static_cast<size_t>(y) * width + x;
            CHECK(robust.cameraTime[p] == Approx((x < 10 ? 1e-6 : 3e-6) + 1e-8 * y).epsilon(1e-12));
            CHECK(robust.mergeTime[p] == (x < 10 ? 2e-10 : 5e-10));
        }
    CHECK(robust.mergeTime[negative] == 5e-10);
    // Next to the border between objects the other object's values are never used.
    CHECK(robust.cameraTime[5 * width + 9] < 2e-6);
    CHECK(robust.cameraTime[5 * width + 10] > 2e-6);
    CHECK(robust.cameraTime[untimed] > 0.0);
    CHECK_THROWS_AS(robustPixelTimes(camera, merge, paths, objects, width, height - 1), InputError);
    CHECK_THROWS_AS(robustPixelTimes(camera, merge, paths, objects, width, height, -1), InputError);
    std::vector<double> badPaths = paths;
    badPaths[0] = -1.0;
    CHECK_THROWS_AS(robustPixelTimes(camera, merge, badPaths, objects, width, height), InputError);

    // [Eq. (T2)] k_A hat(A t) + k_B hat(B t) of the scaled maps equals that of the measured sums (1e-12).
    const SyntheticPixels s(static_cast<int>(n), 71);
    TimingSums measured = timingSumsFromMaps(s.A, s.B, robust, s.tL);
    measured.hatAtC *= 1.3;
    measured.hatBtM *= 0.6;
    const double kA = 10.0 / measured.Abar, kB = 10.0 / measured.Bbar;
    const PixelTimes scaled = scaleToTimingSums(robust, s.A, s.B, kA, kB, measured);
    const TimingSums after = timingSumsFromMaps(s.A, s.B, scaled, s.tL);
    CHECK(relativeError(kA * after.hatAtC + kB * after.hatBtC, kA * measured.hatAtC + kB * measured.hatBtC) <
          1e-12);
    CHECK(relativeError(kA * after.hatAtM + kB * after.hatBtM, kA * measured.hatAtM + kB * measured.hatBtM) <
          1e-12);
    // One factor per map: the shape is kept.
    CHECK(relativeError(scaled.cameraTime[0] / scaled.cameraTime[n - 1],
                        robust.cameraTime[0] / robust.cameraTime[n - 1]) < 1e-14);
    // A zero target gives the zero map; a zero map under a positive target the uniform one.
    TimingSums noMerge = measured;
    noMerge.hatAtM = noMerge.hatBtM = 0.0;
    const PixelTimes zero = scaleToTimingSums(robust, s.A, s.B, kA, kB, noMerge);
    CHECK(*std::max_element(zero.mergeTime.begin(), zero.mergeTime.end()) == 0.0);
    PixelTimes empty = robust;
    std::fill(empty.mergeTime.begin(), empty.mergeTime.end(), 0.0);
    const PixelTimes uniform = scaleToTimingSums(empty, s.A, s.B, kA, kB, measured);
    CHECK(uniform.mergeTime[0] > 0.0);
    CHECK(uniform.mergeTime[0] == uniform.mergeTime[n - 1]);
    CHECK_THROWS_AS(scaleToTimingSums(robust, s.A, s.B, 0.0, kB, measured), InputError);
}

TEST_CASE("objectives: degenerate inputs have defined answers", "[objectives]") {
    const SyntheticPixels s(8, 81);
    ObjectiveSettings settings;
    SECTION("empty and mismatched maps") {
        ObjectiveInputs inputs = s.inputs();
        inputs.luminance.pop_back();
        CHECK_THROWS_AS(optimiseForObjective(inputs, settings), InputError);
        CHECK_THROWS_AS(makeMeanVarianceProblem({}, {}, PixelTimes{}, s.tL), InputError);
        CHECK_THROWS_AS(relativeWeights({}), InputError);
        CHECK_THROWS_AS(timingSumsFromMaps({1.0}, {1.0, 2.0}, s.times, s.tL), InputError);
    }
    SECTION("no pixel sees anything: zero maps, zero noise") {
        ObjectiveInputs inputs = s.inputs();
        std::fill(inputs.A.begin(), inputs.A.end(), 0.0);
        std::fill(inputs.B.begin(), inputs.B.end(), 0.0);
        std::fill(inputs.C.begin(), inputs.C.end(), 0.0);
        for (Objective objective : {Objective::Homogeneous, Objective::Rms, Objective::Relative}) {
            settings.objective = objective;
            const ObjectiveRays chosen = optimiseForObjective(inputs, settings);
            CHECK(*std::max_element(chosen.rays.cameraRayMap.begin(), chosen.rays.cameraRayMap.end()) == 0.0);
            CHECK(chosen.real.worstSigma == 0.0);
            CHECK(chosen.rays.emptyPixelCount == inputs.A.size());
            // Paper rounding still traces one path per pixel: time, but no noise.
            CHECK(chosen.paper.meanCameraRays == 1.0);
            CHECK(chosen.paper.meanSigma == 0.0);
        }
        // rms: any n_C reaches the limit 0, so the lower bound is taken.
        settings.objective = Objective::Rms;
        CHECK(optimiseForObjective(inputs, settings).rays.meanCameraRays == settings.ncMin);
    }
    SECTION("zero and negative means: the floor; a black image has no relative noise") {
        std::vector<double> luminance = s.I;
        luminance[0] = 0.0;
        luminance[1] = -0.5;
        const RelativeWeights weights = relativeWeights(luminance, 0.01);
        CHECK(weights.flooredPixelCount == 2);
        CHECK(weights.weights[0] == 1.0 / (weights.floorLuminance * weights.floorLuminance));
        CHECK(weights.weights[1] == weights.weights[0]);
        CHECK(std::isfinite(weights.weights[0]));
        CHECK(relativeError(weights.floorLuminance, 0.01 * weights.meanLuminance) < 1e-15);
        // A black image: infinite weights; the relative objective refuses it, the others report relative
        // noise 0 (no pixel has noise).
        CHECK(relativeWeights(std::vector<double>(8, 0.0)).weights[0] == kInfinity);
        ObjectiveInputs black = s.inputs();
        std::fill(black.luminance.begin(), black.luminance.end(), 0.0);
        for (std::vector<double>* map : {&black.A, &black.B, &black.C})
            std::fill(map->begin(), map->end(), 0.0);
        ObjectiveSettings blackSettings;
        const ObjectiveRays homogeneous = optimiseForObjective(black, blackSettings);
        CHECK(homogeneous.real.worstRelativeSigma == 0.0);
        CHECK(homogeneous.paper.meanRelativeSigma == 0.0);
        blackSettings.objective = Objective::Relative;
        CHECK_THROWS_WITH(optimiseForObjective(black, blackSettings), Catch::Contains("black"));
        CHECK_THROWS_AS(relativeWeights(s.I, 0.0), InputError);
        CHECK_THROWS_AS(relativeWeights(s.I, 1.5), InputError);
        std::vector<double> bad = s.I;
        bad[3] = std::nan("");
        CHECK_THROWS_AS(relativeWeights(bad), InputError);
        // A pixel with mean 0 and A, B > 0 (inconsistent estimates) gets finite rays.
        ObjectiveInputs inputs = s.inputs();
        inputs.luminance[2] = 0.0;
        settings.objective = Objective::Relative;
        const ObjectiveRays chosen = optimiseForObjective(inputs, settings);
        CHECK(std::isfinite(chosen.rays.cameraRayMap[2]));
        CHECK(chosen.relative.flooredPixelCount == 1);
    }
    SECTION("negative estimates are clamped and counted") {
        ObjectiveInputs inputs = s.inputs();
        inputs.A[0] = -2.0;
        inputs.B[1] = -0.1;
        inputs.A[2] = inputs.B[2] = 0.0;
        for (Objective objective : {Objective::Rms, Objective::Relative}) {
            settings.objective = objective;
            const ObjectiveRays chosen = optimiseForObjective(inputs, settings);
            CHECK(chosen.rays.negativePixelCount == 2);
            CHECK(chosen.rays.emptyPixelCount == 1);
            CHECK(chosen.rays.cameraRayMap[2] == 0.0);
            CHECK(chosen.rays.cameraRayMap[0] > 0.0);
        }
    }
    SECTION("eps extremes: 0 takes ncMax, a huge eps ncMin; invalid eps is refused") {
        const MeanVarianceProblem problem = s.problem();
        const OptimalRays zero = optimiseMeanVariance(problem, 0.0, 5.0, 50.0);
        CHECK(zero.cameraRaysForTolerance == kInfinity);
        CHECK(zero.meanCameraRays == 50.0);
        const OptimalRays huge = optimiseMeanVariance(problem, 1e6, 5.0, 50.0);
        CHECK(huge.cameraRaysForTolerance < 5.0);
        CHECK(huge.meanCameraRays == 5.0);
        // A tiny eps: the tolerance interval is narrow but found (n_C finite and large).
        const OptimalRays tiny = optimiseMeanVariance(problem, 1e-8, 1e-6, 1e12);
        CHECK(std::isfinite(tiny.cameraRaysForTolerance));
        CHECK(tiny.cameraRaysForTolerance >
              optimiseMeanVariance(problem, 1e-4, 1e-6, 1e12).cameraRaysForTolerance);
        for (double bad : {-0.1, kInfinity, std::nan("")})
            CHECK_THROWS_AS(optimiseMeanVariance(problem, bad, 5.0, 50.0), InputError);
        CHECK_THROWS_AS(optimiseMeanVariance(problem, 0.1, 50.0, 5.0), InputError);
        CHECK_THROWS_AS(optimiseMeanVariance(problem, 0.1, 5.0, 50.0, 0.5), InputError);
    }
    SECTION("free light paths, one light path, a free camera path") {
        // t_L = 0: (R2) does not depend on n_C, any n_C reaches the limit.
        const OptimalRays noLightCost =
            optimiseMeanVariance(makeMeanVarianceProblem(s.A, s.B, s.times, 0.0), 0.1, 5.0, 50.0);
        CHECK(noLightCost.cameraRaysForTolerance == 0.0);
        CHECK(noLightCost.meanCameraRays == 5.0);
        // nlMax = 1: N_L = 1.
        CHECK(optimiseMeanVariance(s.problem(), 0.1, 5.0, 50.0, 1.0).lightPathCount == 1);
        // A pixel with noise but no cost would take every ray: refused, naming the pixel.
        PixelTimes times = s.times;
        times.cameraTime[4] = times.mergeTime[4] = 0.0;
        CHECK_THROWS_WITH(makeMeanVarianceProblem(s.A, s.B, times, s.tL), Catch::Contains("pixel 4"));
        times.cameraTime[4] = -1e-6;
        CHECK_THROWS_AS(makeMeanVarianceProblem(s.A, s.B, times, s.tL), InputError);
    }
    SECTION("a pixel with no rays under (P1) has infinite noise if it has noise") {
        std::vector<double> rays(s.A.size(), 3.0);
        rays[0] = 0.0;
        const NoiseMeasures measures =
            predictNoise(s.model(false, relativeWeights(s.I).weights), 100.0, rays);
        CHECK(measures.worstSigma == kInfinity);
        rays[0] = -1.0;
        CHECK_THROWS_AS(predictNoise(s.model(false, relativeWeights(s.I).weights), 100.0, rays), InputError);
    }
}

namespace {

// A fresh folder for the files of one test, removed at the end.
struct ScratchFolder {
    std::string path;
    ScratchFolder() {
        static int count = 0;
        path = "/tmp/bdpm-test-objectives-" + std::to_string(::getpid()) + "-" + std::to_string(count++);
        std::filesystem::remove_all(path);
        std::filesystem::create_directories(path);
    }
    ~ScratchFolder() {
        std::error_code ignored;
        std::filesystem::remove_all(path, ignored);
    }
    std::string file(const std::string& name) const { return path + "/" + name; }
};

// Runs `bdpm ARGS`; returns the exit status, stderr in *err.
int runBdpm(const std::string& args, const ScratchFolder& folder, std::string* err) {
    const std::string errPath = folder.file("stderr.txt");
    const int wait = std::system(
        (std::string(BDPM_BINARY_DIR) + "/bdpm " + args + " >" + folder.file("stdout.txt") + " 2>" + errPath)
            .c_str());
    std::ifstream in(errPath);
    std::ostringstream text;
    text << in.rdbuf();
    *err = text.str();
    return wait != -1 && WIFEXITED(wait) ? WEXITSTATUS(wait) : -1;
}

}  // namespace

TEST_CASE("objectives: timing maps are read with their errors named", "[objectives]") {
    ScratchFolder folder;
    ExrImage image;
    image.width = 3;
    image.height = 2;
    for (const char* name : {"t_C", "t_M", "N_C_A", "N_C_B"})
        image.channels[name] = std::vector<float>(6, 1.0f);
    image.channels["t_M"][2] = -1e-9f;  // noisy times may be negative
    writeExr(folder.file("good.exr"), image);
    const TimingMaps maps = readTimingMaps(folder.file("good.exr"), 3, 2);
    CHECK(maps.timedPaths[0] == 2.0);
    CHECK(maps.mergeTime[2] == Approx(-1e-9));
    CHECK_THROWS_WITH(readTimingMaps(folder.file("good.exr"), 4, 2), Catch::Contains("3x2"));
    image.channels["N_C_A"][4] = -1.0f;
    writeExr(folder.file("negative.exr"), image);
    CHECK_THROWS_WITH(readTimingMaps(folder.file("negative.exr"), 3, 2), Catch::Contains("negative.exr") &&
                                                                             Catch::Contains("N_C_A") &&
                                                                             Catch::Contains("x 1, y 1"));
    image.channels.erase("t_C");
    writeExr(folder.file("missing.exr"), image);
    CHECK_THROWS_WITH(readTimingMaps(folder.file("missing.exr"), 3, 2), Catch::Contains("t_C"));
    Json timing = Json::object();
    timing["k_A"] = 2.0;
    CHECK_THROWS_WITH(rayScalesFromJson(timing, "timing.json"), Catch::Contains("timing.json"));
    timing["k_B"] = 0.0;
    CHECK_THROWS_AS(rayScalesFromJson(timing, "timing.json"), InputError);
    CHECK(timingMapsBeside("run/timing/timing.json") == "run/timing/timing.exr");
    CHECK(timingMapsBeside("timing.json") == "timing.exr");
}

TEST_CASE(
    "objectives: bdpm optimize writes every objective's map and predictions, and each renders with each "
    "rounding",
    "[objectives][cli]") {
    ScratchFolder folder;
    std::ifstream in(std::string(BDPM_SOURCE_DIR) + "/scenes/cornell_paper.scene");
    std::ostringstream text;
    text << in.rdbuf();
    std::string scene = text.str();
    scene.replace(scene.find("resolution 256 256"), 18, "resolution 20 20");
    std::ofstream(folder.file("small.scene")) << scene;
    const std::string common = " --radius 0.03 --bdd 1 --direct shadow --threads 2";
    std::string err;
    REQUIRE(runBdpm("estimate " + folder.file("small.scene") + " --out " + folder.file("e") +
                        " --iterations 8 --light-paths 1000 --camera-paths 4" + common,
                    folder, &err) == 0);
    REQUIRE(runBdpm("timing " + folder.file("small.scene") + " --coeffs " + folder.file("e/coeffs.exr") +
                        " --out " + folder.file("t") + " --iterations 2 --light-paths 1000" + common,
                    folder, &err) == 0);
    for (const char* objective : {"homogeneous", "rms", "relative"})
        for (const char* exact : {"", " --exact"}) {
            INFO(objective << exact);
            const std::string out = folder.file(std::string("o_") + objective + (*exact ? "_exact" : ""));
            REQUIRE(runBdpm("optimize --coeffs " + folder.file("e/coeffs.exr") + " --timing " +
                                folder.file("t/timing.json") + " --objective " + objective + exact +
                                " --out " + out,
                            folder, &err) == 0);
            const Json optimal = readJsonFile(out + "/optimal.json");
            CHECK(optimal.at("objective").string() == objective);
            CHECK(optimal.at("variance_model").string() == (*exact ? "(D')" : "(4)"));
            for (const char* rule : {"real", "paper", "fractional", "stochastic"})
                for (const char* measure : {"worst_sigma", "mean_sigma", "worst_relative_sigma",
                                            "mean_relative_sigma", "tau", "mean_N_C"}) {
                    INFO(rule << " " << measure);
                    CHECK(optimal.at("predicted").at(rule).at(measure).number() > 0);
                }
            CHECK(optimal.at("predicted").at("real").at("mean_N_C").number() ==
                  Approx(optimal.at("n_C").number()).epsilon(1e-9));
            if (*exact) continue;
            const std::string lightPaths =
                std::to_string(static_cast<long long>(optimal.at("light_paths").number()));
            const ExrImage map = readExr(out + "/optimal.exr");
            for (const char* rounding : {"paper", "fractional", "stochastic"}) {
                INFO(rounding);
                const std::string render = out + "/render_" + rounding;
                REQUIRE(runBdpm("render " + folder.file("small.scene") + " --out " + render +
                                    " --camera-map " + out + "/optimal.exr --light-paths " + lightPaths +
                                    " --iterations 2 --rounding " + rounding + common,
                                folder, &err) == 0);
                const ExrImage image = readExr(render + "/render.exr");
                CHECK(image.channels.at("N_C_target") == map.channels.at("N_C_real"));
                if (std::string(rounding) == "paper")
                    CHECK(image.channels.at("N_C") == map.channels.at("N_C_paper"));
            }
        }
    // A wrong objective, a missing timing map: exit 2 with the value or the file named.
    CHECK(runBdpm("optimize --coeffs " + folder.file("e/coeffs.exr") + " --timing " +
                      folder.file("t/timing.json") + " --objective worst --out " + folder.file("bad"),
                  folder, &err) == 2);
    CHECK(err.find("'worst'") != std::string::npos);
    CHECK(runBdpm("optimize --coeffs " + folder.file("e/coeffs.exr") + " --timing " +
                      folder.file("t/timing.json") + " --timing-maps " + folder.file("none.exr") + " --out " +
                      folder.file("bad"),
                  folder, &err) == 2);
    CHECK(err.find("none.exr") != std::string::npos);
}
