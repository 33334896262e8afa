#include "ref/optimiser/mean_variance_rays.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "ref/core/error.h"
#include "ref/optimiser/input_checks.h"
#include "ref/optimiser/paper_formulas.h"

namespace bdpm {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Golden-section search for a minimum of f on [lo, hi] (unimodal there); stops at a width of 1e-10, a
// relative precision of 1e-10 in N_L = e^u.
template <typename F>
double goldenMinimum(const F& f, double lo, double hi) {
    const double ratio = 0.5 * (std::sqrt(5.0) - 1.0);
    double left = hi - ratio * (hi - lo), right = lo + ratio * (hi - lo);
    double fLeft = f(left), fRight = f(right);
    while (hi - lo > 1e-10) {
        if (fLeft <= fRight) {
            hi = right;
            right = left;
            fRight = fLeft;
            left = hi - ratio * (hi - lo);
            fLeft = f(left);
        } else {
            lo = left;
            left = right;
            fLeft = fRight;
            right = lo + ratio * (hi - lo);
            fRight = f(right);
        }
    }
    const double middle = 0.5 * (lo + hi);
    // The ends are candidates too: a minimum at the boundary of [1, nlMax].
    double best = middle, fBest = f(middle);
    for (double end : {lo, hi}) {
        const double value = f(end);
        if (value < fBest) best = end, fBest = value;
    }
    return best;
}

// The best point of a grid of `intervals` steps on [lo, hi], then golden-section search between its
// neighbours: the global minimum to the grid's resolution for a function that need not be unimodal.
template <typename F>
double gridThenGoldenMinimum(const F& f, double lo, double hi, int intervals) {
    if (!(hi > lo)) return lo;
    const double step = (hi - lo) / intervals;
    int best = 0;
    double fBest = f(lo);
    for (int k = 1; k <= intervals; ++k) {
        const double value = f(k == intervals ? hi : lo + k * step);
        if (value < fBest) best = k, fBest = value;
    }
    return goldenMinimum(f, std::max(lo, lo + (best - 1) * step), std::min(hi, lo + (best + 1) * step));
}

// The u in [from, to] (either order) where the increasing-away-from-`from` function f first reaches 0, by
// bisection; f(from) < 0. Returns `to` if f(to) < 0.
template <typename F>
double crossing(const F& f, double from, double to) {
    if (f(to) < 0.0) return to;
    for (int step = 0; step < 200 && std::abs(to - from) > 1e-12; ++step) {
        const double middle = 0.5 * (from + to);
        (f(middle) < 0.0 ? from : to) = middle;
    }
    return from;
}

void requireFiniteNonNegative(double value, const std::string& what) {
    input_checks::requireNonNegativeFinite("rms objective", value, what);
}

}  // namespace

MeanVarianceProblem makeMeanVarianceProblem(const std::vector<double>& A, const std::vector<double>& B,
                                            const PixelTimes& times, double lightPathTime) {
    const size_t n = A.size();
    input_checks::requireMapsOfOneSize(
        "rms objective",
        {{"A", n}, {"B", B.size()}, {"t_C", times.cameraTime.size()}, {"t_M", times.mergeTime.size()}});
    requireFiniteNonNegative(lightPathTime, "t_L");
    MeanVarianceProblem problem;
    problem.lightPathTime = lightPathTime;
    problem.times = times;
    problem.A.resize(n);
    problem.B.resize(n);
    for (size_t p = 0; p < n; ++p) {
        if (!std::isfinite(A[p]) || !std::isfinite(B[p]))
            throw InputError("rms objective: pixel " + std::to_string(p) + " has A " + std::to_string(A[p]) +
                             ", B " + std::to_string(B[p]));
        requireFiniteNonNegative(times.cameraTime[p], "t_C of pixel " + std::to_string(p));
        requireFiniteNonNegative(times.mergeTime[p], "t_M of pixel " + std::to_string(p));
        if (A[p] < 0.0 || B[p] < 0.0) ++problem.negativePixelCount;
        problem.A[p] = std::max(A[p], 0.0);
        problem.B[p] = std::max(B[p], 0.0);
        if (problem.A[p] == 0.0 && problem.B[p] == 0.0)
            ++problem.emptyPixelCount;
        else if (times.cameraTime[p] == 0.0 && times.mergeTime[p] == 0.0)
            throw InputError("rms objective: pixel " + std::to_string(p) +
                             " has A + B > 0 but its camera path costs nothing (t_C = t_M = 0)");
    }
    return problem;
}

MeanVarianceTerms meanVarianceTerms(const MeanVarianceProblem& problem, double lightPathCount) {
    // [Eq. (R2)] rbar and Wbar, each root taken separately so that neither product over- or underflows.
    double ratioSum = 0.0, productSum = 0.0;
    for (size_t p = 0; p < problem.A.size(); ++p) {
        const double noise = problem.A[p] / lightPathCount + problem.B[p];
        if (noise == 0.0) continue;
        const double rootNoise = std::sqrt(noise);
        const double rootCost =
            std::sqrt(problem.times.cameraTime[p] + lightPathCount * problem.times.mergeTime[p]);
        ratioSum += rootNoise / rootCost;
        productSum += rootNoise * rootCost;
    }
    const double pixelCount = static_cast<double>(problem.A.size());
    return {ratioSum / pixelCount, productSum / pixelCount};
}

std::vector<double> meanVarianceRayMap(const MeanVarianceProblem& problem, double lightPathCount,
                                       double meanCameraRays) {
    const MeanVarianceTerms terms = meanVarianceTerms(problem, lightPathCount);
    std::vector<double> rays(problem.A.size(), 0.0);
    if (terms.rootRatioMean == 0.0) return rays;
    for (size_t p = 0; p < rays.size(); ++p) {
        const double noise = problem.A[p] / lightPathCount + problem.B[p];
        if (noise == 0.0) continue;
        const double cost = problem.times.cameraTime[p] + lightPathCount * problem.times.mergeTime[p];
        // [Eq. (R1)]
        rays[p] = meanCameraRays * (std::sqrt(noise) / std::sqrt(cost)) / terms.rootRatioMean;
    }
    return rays;
}

double meanVarianceSigma(const MeanVarianceProblem& problem, double lightPathCount, double meanCameraRays) {
    const MeanVarianceTerms terms = meanVarianceTerms(problem, lightPathCount);
    const double pixelCount = static_cast<double>(problem.A.size());
    // [Eq. (R2)]; the first term is 0 for n_C = +inf.
    const double lightTerm =
        problem.lightPathTime * lightPathCount * terms.rootRatioMean * terms.rootProductMean;
    return (lightTerm == 0.0 ? 0.0 : lightTerm / meanCameraRays) +
           pixelCount * terms.rootProductMean * terms.rootProductMean;
}

double meanVarianceLimit(const MeanVarianceProblem& problem, double lightPathCount) {
    const double rootProductMean = meanVarianceTerms(problem, lightPathCount).rootProductMean;
    // [Eq. (R3)]
    return static_cast<double>(problem.A.size()) * rootProductMean * rootProductMean;
}

OptimalRays optimiseMeanVariance(const MeanVarianceProblem& problem, double eps, double ncMin, double ncMax,
                                 double nlMax) {
    requireFiniteNonNegative(eps, "eps");
    if (!(ncMin > 0.0) || !(ncMin <= ncMax) || !std::isfinite(ncMax))
        throw InputError("rms objective: need 0 < ncMin <= ncMax finite, got " + std::to_string(ncMin) +
                         ", " + std::to_string(ncMax));
    if (!(nlMax >= 1.0)) throw InputError("rms objective: nlMax must be >= 1, got " + std::to_string(nlMax));
    const double maxLightPaths = std::floor(std::min(nlMax, 1e300));
    // Everything is a function of u = ln N_L on [0, ln nlMax].
    const double uMax = std::log(maxLightPaths);
    auto limit = [&](double u) { return meanVarianceLimit(problem, std::exp(u)); };
    auto lightCost = [&](double u) {
        const MeanVarianceTerms terms = meanVarianceTerms(problem, std::exp(u));
        return problem.lightPathTime * std::exp(u) * terms.rootRatioMean * terms.rootProductMean;
    };

    OptimalRays result;
    result.negativePixelCount = problem.negativePixelCount;
    result.emptyPixelCount = problem.emptyPixelCount;
    // [Eq. (R3)] convex in u: golden-section search finds its minimum.
    const double uInf = goldenMinimum(limit, 0.0, uMax);
    result.sigmaInf = limit(uInf);
    result.lightPathsInf = std::exp(uInf);

    // [Eq. (R4)] n_C(u) = a(u) / (E - (L(u) - L*)) on the interval where L(u) < L* + E; its minimum.
    const double excess = eps * result.sigmaInf;
    const bool anyCameraRays = problem.lightPathTime == 0.0 || problem.emptyPixelCount == problem.A.size();
    double uTolerance = uInf;
    if (anyCameraRays) {
        result.cameraRaysForTolerance = 0.0;
    } else if (excess == 0.0) {
        result.cameraRaysForTolerance = kInf;
    } else {
        auto overshoot = [&](double u) { return limit(u) - result.sigmaInf - excess; };
        const double uLow = crossing(overshoot, uInf, 0.0);
        const double uHigh = crossing(overshoot, uInf, uMax);
        auto raysAt = [&](double u) {
            const double room = excess - (limit(u) - result.sigmaInf);
            return room > 0.0 ? lightCost(u) / room : kInf;
        };
        uTolerance = gridThenGoldenMinimum(raysAt, uLow, uHigh, 64);
        if (raysAt(uInf) <= raysAt(uTolerance)) uTolerance = uInf;
        result.cameraRaysForTolerance = raysAt(uTolerance);
    }
    result.meanCameraRays = std::min(ncMax, std::max(ncMin, result.cameraRaysForTolerance));
    result.cameraRaysClamped = result.meanCameraRays != result.cameraRaysForTolerance;

    // [Eq. (R5)] N_L: the tolerance's own where n_C was not clamped, else the minimum of (R2) at n_C.
    double uChosen = uTolerance;
    if (result.cameraRaysClamped) {
        auto sigmaAt = [&](double u) {
            return meanVarianceSigma(problem, std::exp(u), result.meanCameraRays);
        };
        uChosen =
            gridThenGoldenMinimum(sigmaAt, 0.0, uMax, std::max(1, static_cast<int>(std::ceil(4.0 * uMax))));
    }
    result.lightPathsReal = std::exp(uChosen);
    result.lightPathsClamped = uChosen <= 1e-9 || uChosen >= uMax - 1e-9;
    const double below = std::max(1.0, std::floor(result.lightPathsReal));
    const double above = std::min(maxLightPaths, std::max(1.0, std::ceil(result.lightPathsReal)));
    const double lightPaths = meanVarianceSigma(problem, above, result.meanCameraRays) <
                                      meanVarianceSigma(problem, below, result.meanCameraRays)
                                  ? above
                                  : below;
    result.lightPathCount = static_cast<uint64_t>(lightPaths);

    // [Eq. (R1)] the map, [Eq. (R2)] and [Eq. (2)] its predictions.
    result.cameraRayMap = meanVarianceRayMap(problem, lightPaths, result.meanCameraRays);
    result.sigmaPredicted = meanVarianceSigma(problem, lightPaths, result.meanCameraRays);
    result.iterationTimePredicted = partialTimes(problem.lightPathTime, lightPaths, problem.times.cameraTime,
                                                 problem.times.mergeTime, result.cameraRayMap)
                                        .total();
    return result;
}

}  // namespace bdpm
