#include "ref/optimiser/relative_noise_rays.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "ref/core/error.h"
#include "ref/optimiser/input_checks.h"

namespace bdpm {

RelativeWeights relativeWeights(const std::vector<double>& luminance, double floorFraction) {
    if (luminance.empty()) throw InputError("relative objective: empty luminance map");
    if (!(floorFraction > 0.0 && floorFraction <= 1.0))
        throw InputError("relative objective: the luminance floor must be in (0, 1] of the mean, got " +
                         std::to_string(floorFraction));
    double sum = 0.0;
    for (size_t p = 0; p < luminance.size(); ++p) {
        if (!std::isfinite(luminance[p]))
            throw InputError("relative objective: pixel " + std::to_string(p) + " has luminance " +
                             std::to_string(luminance[p]));
        sum += std::max(luminance[p], 0.0);
    }
    RelativeWeights result;
    result.meanLuminance = sum / static_cast<double>(luminance.size());
    result.floorLuminance = floorFraction * result.meanLuminance;
    result.weights.resize(luminance.size());
    for (size_t p = 0; p < luminance.size(); ++p) {
        if (luminance[p] < result.floorLuminance) ++result.flooredPixelCount;
        // [Eq. (Q1)]
        const double guarded = std::max(luminance[p], result.floorLuminance);
        result.weights[p] = 1.0 / (guarded * guarded);
    }
    return result;
}

std::vector<double> weightedMap(const std::vector<double>& values, const std::vector<double>& weights) {
    if (values.size() != weights.size())
        throw InputError("relative objective: a map of " + std::to_string(values.size()) + " values and " +
                         std::to_string(weights.size()) + " weights");
    std::vector<double> weighted(values.size());
    // [Eq. (Q2)]
    for (size_t p = 0; p < values.size(); ++p) weighted[p] = weights[p] * values[p];
    return weighted;
}

TimingSums timingSumsFromMaps(const std::vector<double>& A, const std::vector<double>& B,
                              const PixelTimes& times, double lightPathTime) {
    const size_t n = A.size();
    input_checks::requireMapsOfOneSize(
        "time sums",
        {{"A", n}, {"B", B.size()}, {"t_C", times.cameraTime.size()}, {"t_M", times.mergeTime.size()}});
    TimingSums sums;
    sums.tL = lightPathTime;
    for (size_t p = 0; p < n; ++p) {
        const double a = std::max(A[p], 0.0), b = std::max(B[p], 0.0);
        // [Eq. (Q3)]
        sums.Abar += a;
        sums.Bbar += b;
        sums.hatAtC += a * times.cameraTime[p];
        sums.hatAtM += a * times.mergeTime[p];
        sums.hatBtC += b * times.cameraTime[p];
        sums.hatBtM += b * times.mergeTime[p];
    }
    sums.Abar /= static_cast<double>(n);
    sums.Bbar /= static_cast<double>(n);
    return sums;
}

}  // namespace bdpm
