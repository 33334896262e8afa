#include "ref/optimiser/optimiser.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "ref/core/error.h"
#include "ref/optimiser/input_checks.h"

namespace bdpm {

namespace {

constexpr const char* kWhere = "optimiser";

void requirePositiveFinite(double value, const std::string& what) {
    input_checks::requirePositiveFinite(kWhere, value, what);
}

void requireNonNegativeFinite(double value, const std::string& what) {
    input_checks::requireNonNegativeFinite(kWhere, value, what);
}

void validateRun(const TimingRun& run, const char* which) {
    const std::string prefix = std::string(which) + " run ";
    requireNonNegativeFinite(run.cameraTime, prefix + "T_C");
    requireNonNegativeFinite(run.mergeTime, prefix + "T_M");
    requireNonNegativeFinite(run.lightTime, prefix + "T_L");
    requirePositiveFinite(run.rayScale, prefix + "k");
    requirePositiveFinite(run.lightPathCount, prefix + "N_L");
    requirePositiveFinite(run.iterationCount, prefix + "iteration count");
}

// The integer N_L: (S) is convex in N_L, so the better of floor and ceil of N_L* is the integer optimum.
uint64_t integerLightPaths(const TimingSums& sums, double lightPathsReal, double meanCameraRays,
                           double nlMax) {
    const double cap = std::floor(nlMax);
    if (!(lightPathsReal < cap)) return static_cast<uint64_t>(cap);
    const double below = std::max(1.0, std::floor(lightPathsReal));
    const double above = std::min(cap, std::max(1.0, std::ceil(lightPathsReal)));
    const bool aboveIsBetter =
        sigmaOfRays(sums, above, meanCameraRays) < sigmaOfRays(sums, below, meanCameraRays);
    return static_cast<uint64_t>(aboveIsBetter ? above : below);
}

}  // namespace

double lightPathTimeFromRun(double lightTime, double lightPathCount, double iterationCount) {
    // [Eq. (2)] tau_L = t_L N_L per iteration.
    return lightTime / (lightPathCount * iterationCount);
}

double cameraTimeSumFromRun(double cameraTime, double rayScale, double iterationCount) {
    // [Eq. (2)] tau_C = sum_p k X(p) t_C(p) = k hat(X t_C) per iteration.
    return cameraTime / (rayScale * iterationCount);
}

double mergeTimeSumFromRun(double mergeTime, double rayScale, double lightPathCount, double iterationCount) {
    // [Eq. (2)] tau_M = N_L sum_p k X(p) t_M(p) = k N_L hat(X t_M) per iteration.
    return mergeTime / (rayScale * lightPathCount * iterationCount);
}

TimingSums recoverTimingSums(const TimingRun& runA, const TimingRun& runB, double Abar, double Bbar) {
    validateRun(runA, "A");
    validateRun(runB, "B");
    requireNonNegativeFinite(Abar, "Abar");
    requireNonNegativeFinite(Bbar, "Bbar");
    TimingSums sums;
    sums.tL = lightPathTimeFromRun(
        runA.lightTime + runB.lightTime, 1.0,
        runA.lightPathCount * runA.iterationCount + runB.lightPathCount * runB.iterationCount);
    sums.Abar = Abar;
    sums.Bbar = Bbar;
    sums.hatAtC = cameraTimeSumFromRun(runA.cameraTime, runA.rayScale, runA.iterationCount);
    sums.hatAtM =
        mergeTimeSumFromRun(runA.mergeTime, runA.rayScale, runA.lightPathCount, runA.iterationCount);
    sums.hatBtC = cameraTimeSumFromRun(runB.cameraTime, runB.rayScale, runB.iterationCount);
    sums.hatBtM =
        mergeTimeSumFromRun(runB.mergeTime, runB.rayScale, runB.lightPathCount, runB.iterationCount);
    return sums;
}

QueryCostSplit splitQueryCost(const TimingRun& high, const TimingRun& low) {
    validateRun(high, "high-N_L");
    validateRun(low, "low-N_L");
    if (high.rayScale != low.rayScale)
        throw InputError("timing: the two runs of one map need the same k, got " +
                         std::to_string(high.rayScale) + " and " + std::to_string(low.rayScale));
    if (!(high.lightPathCount > low.lightPathCount))
        throw InputError("timing: N_L,high = " + std::to_string(high.lightPathCount) +
                         " must exceed N_L,low = " + std::to_string(low.lightPathCount));
    // [Eq. (2), Sec. 5, extension] Per iteration and per unit of k: merge time m(N_L) = hat(X q) + N_L hat(X
    // t_M).
    const double mergeHigh = high.mergeTime / (high.rayScale * high.iterationCount);
    const double mergeLow = low.mergeTime / (low.rayScale * low.iterationCount);
    QueryCostSplit split;
    split.mergeTimeSum = std::max(0.0, (mergeHigh - mergeLow) / (high.lightPathCount - low.lightPathCount));
    split.queryTimeSum = std::max(0.0, mergeLow - low.lightPathCount * split.mergeTimeSum);
    // [Eq. (2)] tau_C does not depend on N_L: both runs measure it.
    split.cameraTimeSum =
        (high.cameraTime + low.cameraTime) / (high.rayScale * (high.iterationCount + low.iterationCount)) +
        split.queryTimeSum;
    return split;
}

TimingSums recoverTimingSumsTwoLevels(const TimingRun& runAHigh, const TimingRun& runALow,
                                      const TimingRun& runBHigh, const TimingRun& runBLow, double Abar,
                                      double Bbar) {
    requireNonNegativeFinite(Abar, "Abar");
    requireNonNegativeFinite(Bbar, "Bbar");
    const QueryCostSplit a = splitQueryCost(runAHigh, runALow);
    const QueryCostSplit b = splitQueryCost(runBHigh, runBLow);
    TimingSums sums;
    double lightTime = 0, lightPaths = 0;
    for (const TimingRun* run : {&runAHigh, &runALow, &runBHigh, &runBLow}) {
        lightTime += run->lightTime;
        lightPaths += run->lightPathCount * run->iterationCount;
    }
    sums.tL = lightPathTimeFromRun(lightTime, 1.0, lightPaths);
    sums.Abar = Abar;
    sums.Bbar = Bbar;
    sums.hatAtC = a.cameraTimeSum;
    sums.hatAtM = a.mergeTimeSum;
    sums.hatBtC = b.cameraTimeSum;
    sums.hatBtM = b.mergeTimeSum;
    return sums;
}

OptimalRays optimise(const std::vector<double>& A, const std::vector<double>& B, const std::vector<double>& C,
                     const TimingSums& sums, double eps, double ncMin, double ncMax, bool keepLightTerm,
                     double nlMax) {
    if (keepLightTerm)
        input_checks::requireMapsOfOneSize(kWhere, {{"A", A.size()}, {"B", B.size()}, {"C", C.size()}});
    else
        input_checks::requireMapsOfOneSize(kWhere, {{"A", A.size()}, {"B", B.size()}});
    requireNonNegativeFinite(eps, "eps");
    requirePositiveFinite(ncMin, "ncMin");
    requirePositiveFinite(ncMax, "ncMax");
    if (ncMin > ncMax)
        throw InputError("optimiser: ncMin " + std::to_string(ncMin) + " > ncMax " + std::to_string(ncMax));
    if (!(nlMax >= 1.0)) throw InputError("optimiser: nlMax must be >= 1, got " + std::to_string(nlMax));
    validateTimingSums(sums);

    OptimalRays result;
    // Abar, Bbar of the clamped maps, so that the mean of (5) is n_C.
    const CameraRayMap probe = cameraRayMap(A, B, 1.0, 1.0);
    result.sums = sums;
    result.sums.Abar = probe.Abar;
    result.sums.Bbar = probe.Bbar;
    result.negativePixelCount = probe.negativePixelCount;
    result.emptyPixelCount = probe.emptyPixelCount;

    // [Eq. (6)] the limit, then [Eqs. (7)-(8)] n_C for (1 + eps), clamped.
    result.sigmaInf = sigmaInf(result.sums);
    result.lightPathsInf = lightPathsInf(result.sums);
    const RaysForTolerance tolerance = raysForTolerance(result.sums, eps);
    result.cameraRaysForTolerance = tolerance.meanCameraRays;
    result.meanCameraRays = std::min(ncMax, std::max(ncMin, tolerance.meanCameraRays));
    result.cameraRaysClamped = result.meanCameraRays != tolerance.meanCameraRays;

    // [Eq. (6)] N_L at the clamped n_C, then the integer N_L.
    result.lightPathsReal = optimalLightPaths(result.sums, result.meanCameraRays);
    result.lightPathCount =
        integerLightPaths(result.sums, result.lightPathsReal, result.meanCameraRays, nlMax);
    result.lightPathsClamped = !(result.lightPathsReal >= 1.0 && result.lightPathsReal <= std::floor(nlMax));
    const double lightPaths = static_cast<double>(result.lightPathCount);

    // [Eq. (5)] the map, [Eq. (S)] and [Eq. (9)] its predictions.
    const CameraRayMap paperMap = cameraRayMap(A, B, lightPaths, result.meanCameraRays);
    result.sigmaPredicted = sigmaOfRays(result.sums, lightPaths, result.meanCameraRays);
    result.iterationTimePredicted = iterationTime(result.sums, lightPaths, result.meanCameraRays);
    result.noiseLevelPaper = (result.sums.Abar / lightPaths + result.sums.Bbar) / result.meanCameraRays;
    if (!keepLightTerm) {
        result.cameraRayMap = paperMap.rays;
        return result;
    }

    // [Eq. (5), exact variant] and its distance from the paper's map.
    const ExactCameraRayMap exactMap = cameraRayMapWithLightTerm(A, B, C, lightPaths, result.meanCameraRays);
    result.lightTermKept = true;
    result.noiseLevelWithLightTerm = exactMap.noiseLevel;
    result.negativePixelCount = exactMap.negativePixelCount;
    result.irreduciblePixelCount = exactMap.irreduciblePixelCount;
    for (std::size_t p = 0; p < A.size(); ++p) {
        if (paperMap.rays[p] <= 0.0) continue;
        // [Eq. (D')] with C under (5).
        const double variance = variancePaper(std::max(A[p], 0.0), std::max(B[p], 0.0), std::max(C[p], 0.0),
                                              lightPaths, paperMap.rays[p]);
        result.worstVarianceOfPaperMap = std::max(result.worstVarianceOfPaperMap, variance);
        result.maxRelativeRayChange =
            std::max(result.maxRelativeRayChange, std::abs(exactMap.rays[p] / paperMap.rays[p] - 1.0));
    }
    result.cameraRayMap = exactMap.rays;
    return result;
}

}  // namespace bdpm
