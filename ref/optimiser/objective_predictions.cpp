#include "ref/optimiser/objective_predictions.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>

#include "ref/core/error.h"
#include "ref/optimiser/paper_formulas.h"

namespace bdpm {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

NoiseMeasures predict(const NoiseModel& model, double lightPathCount, const std::vector<double>& rays,
                      std::optional<RoundingRule> rule) {
    const size_t n = rays.size();
    if (n == 0 || model.A.size() != n || model.B.size() != n || model.C.size() != n ||
        model.relativeWeights.size() != n || model.times.cameraTime.size() != n ||
        model.times.mergeTime.size() != n)
        throw InputError("predictions: maps of different sizes (" + std::to_string(n) + " rays)");
    if (!(lightPathCount > 0.0) || !std::isfinite(lightPathCount))
        throw InputError("predictions: N_L must be finite and > 0, got " + std::to_string(lightPathCount));
    // Camera paths per iteration (their mean over iterations), and the factor on the light term.
    std::vector<double> paths(n);
    std::vector<double> lightTermFactor(n, 1.0);
    for (size_t p = 0; p < n; ++p) {
        const double x = rays[p];
        if (!(x >= 0.0) || !std::isfinite(x))
            throw InputError("predictions: pixel " + std::to_string(p) + " has ray count " +
                             std::to_string(x));
        paths[p] = x;
        if (!rule) continue;
        if (*rule == RoundingRule::Paper) {
            // [Eq. (P2)]
            paths[p] = paperRound(x);
        } else if (x > 0.0) {
            // [Eq. (P3)]
            const double fraction = x - std::floor(x);
            lightTermFactor[p] = 1.0 + fraction * (1.0 - fraction) / (x * x);
        }
    }
    NoiseMeasures measures;
    // [Eq. (2)]
    measures.iterationTime = partialTimes(model.lightPathTime, lightPathCount, model.times.cameraTime,
                                          model.times.mergeTime, paths)
                                 .total();
    double sigmaSum = 0.0, relativeSum = 0.0, pathSum = 0.0;
    for (size_t p = 0; p < n; ++p) {
        // [Eq. (P1)] (4), or (D') with the light term.
        const double reducible = std::max(model.A[p], 0.0) / lightPathCount + std::max(model.B[p], 0.0);
        const double lightTerm =
            model.keepLightTerm ? lightTermFactor[p] * std::max(model.C[p], 0.0) / lightPathCount : 0.0;
        const double variance =
            (reducible == 0.0 ? 0.0 : (paths[p] > 0.0 ? reducible / paths[p] : kInf)) + lightTerm;
        // [Eq. (1)]
        const double sigma = variance == 0.0 ? 0.0 : variance * measures.iterationTime;
        const double relative = sigma == 0.0 ? 0.0 : sigma * model.relativeWeights[p];
        measures.worstSigma = std::max(measures.worstSigma, sigma);
        measures.worstRelativeSigma = std::max(measures.worstRelativeSigma, relative);
        sigmaSum += sigma;
        relativeSum += relative;
        pathSum += paths[p];
    }
    const double pixelCount = static_cast<double>(n);
    measures.meanSigma = sigmaSum / pixelCount;
    measures.meanRelativeSigma = relativeSum / pixelCount;
    measures.meanCameraRays = pathSum / pixelCount;
    return measures;
}

}  // namespace

NoiseMeasures predictNoise(const NoiseModel& model, double lightPathCount, const std::vector<double>& rays) {
    return predict(model, lightPathCount, rays, std::nullopt);
}

NoiseMeasures predictNoise(const NoiseModel& model, double lightPathCount, const std::vector<double>& rays,
                           RoundingRule rule) {
    return predict(model, lightPathCount, rays, rule);
}

}  // namespace bdpm
