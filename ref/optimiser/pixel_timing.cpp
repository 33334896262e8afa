#include "ref/optimiser/pixel_timing.h"

#include <algorithm>
#include <string>

#include "ref/core/error.h"

namespace bdpm {
namespace {

void checkTotals(const PixelTimerTotals& runs, size_t pixelCount, const char* what) {
    if (runs.cameraSeconds.size() != pixelCount || runs.mergeSeconds.size() != pixelCount ||
        runs.cameraPaths.size() != pixelCount)
        throw InputError(std::string("per-pixel timers (") + what + "): maps of unequal sizes");
    if (!(runs.lightPathCount > 0))
        throw InputError(std::string("per-pixel timers (") + what + "): N_L must be > 0");
}

double weightedSum(const std::vector<double>& X, const std::vector<double>& t) {
    double sum = 0;
    for (size_t p = 0; p < X.size(); ++p) sum += std::max(0.0, X[p]) * t[p];
    return sum;
}

double clampedMean(const std::vector<double>& X) {
    double sum = 0;
    for (double value : X) sum += std::max(0.0, value);
    return X.empty() ? 0.0 : sum / static_cast<double>(X.size());
}

}  // namespace

PixelTimes pixelTimesOneLevel(const PixelTimerTotals& runs) {
    const size_t pixelCount = runs.cameraPaths.size();
    checkTotals(runs, pixelCount, "one N_L");
    PixelTimes times;
    times.cameraTime.assign(pixelCount, 0.0);
    times.mergeTime.assign(pixelCount, 0.0);
    for (size_t p = 0; p < pixelCount; ++p) {
        const double paths = runs.cameraPaths[p];
        if (!(paths > 0)) continue;
        times.cameraTime[p] = runs.cameraSeconds[p] / paths;
        times.mergeTime[p] = runs.mergeSeconds[p] / (paths * runs.lightPathCount);
    }
    return times;
}

PixelTimes pixelTimesTwoLevels(const PixelTimerTotals& high, const PixelTimerTotals& low) {
    const size_t pixelCount = high.cameraPaths.size();
    checkTotals(high, pixelCount, "high N_L");
    checkTotals(low, pixelCount, "low N_L");
    if (!(high.lightPathCount > low.lightPathCount))
        throw InputError("per-pixel timers: the high N_L must exceed the low N_L");
    PixelTimes times = pixelTimesOneLevel(high);
    for (size_t p = 0; p < pixelCount; ++p) {
        const double paths = high.cameraPaths[p], lowPaths = low.cameraPaths[p];
        if (!(paths > 0) || !(lowPaths > 0)) continue;
        // Merge seconds per camera path at each N_L: q(p) + N_L t_M(p).
        const double mergePerPath = high.mergeSeconds[p] / paths;
        const double lowMergePerPath = low.mergeSeconds[p] / lowPaths;
        times.mergeTime[p] = (mergePerPath - lowMergePerPath) / (high.lightPathCount - low.lightPathCount);
        const double queryTime = mergePerPath - high.lightPathCount * times.mergeTime[p];
        times.cameraTime[p] = (high.cameraSeconds[p] + low.cameraSeconds[p]) / (paths + lowPaths) + queryTime;
    }
    return times;
}

TimingSums timingSumsOfMaps(const std::vector<double>& A, const std::vector<double>& B,
                            const PixelTimes& times, double lightPathTime) {
    if (A.size() != B.size() || A.size() != times.cameraTime.size() || A.size() != times.mergeTime.size())
        throw InputError("time sums of the per-pixel maps: maps of unequal sizes");
    TimingSums sums;
    sums.tL = lightPathTime;
    sums.Abar = clampedMean(A);
    sums.Bbar = clampedMean(B);
    sums.hatAtC = weightedSum(A, times.cameraTime);
    sums.hatAtM = weightedSum(A, times.mergeTime);
    sums.hatBtC = weightedSum(B, times.cameraTime);
    sums.hatBtM = weightedSum(B, times.mergeTime);
    return sums;
}

}  // namespace bdpm
