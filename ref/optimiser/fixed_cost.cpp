#include "ref/optimiser/fixed_cost.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "ref/core/error.h"

namespace bdpm {

TimingSums sumsWithFixedCost(const TimingSums& sums, double fixedTime, double meanCameraRays) {
    validateTimingSums(sums);
    if (!(fixedTime >= 0) || !std::isfinite(fixedTime))
        throw InputError("fixed cost: tau_0 must be finite and >= 0, got " + std::to_string(fixedTime));
    if (!(meanCameraRays > 0))
        throw InputError("fixed cost: n_C must be > 0, got " + std::to_string(meanCameraRays));
    // [Eq. (2')] tau_0 under (5): the same as tau_0/n_C per unit of A/N_L + B in the camera sums.
    TimingSums primed = sums;
    primed.hatAtC += fixedTime * sums.Abar / meanCameraRays;
    primed.hatBtC += fixedTime * sums.Bbar / meanCameraRays;
    return primed;
}

FixedCostTimingSums recoverTimingSumsWithFixedCost(const TimingRun& runAHigh, const TimingRun& runALow,
                                                   const TimingRun& runAFewRays, const TimingRun& runBHigh,
                                                   const TimingRun& runBLow, double Abar, double Bbar) {
    if (runAFewRays.lightPathCount != runAHigh.lightPathCount || !(runAFewRays.rayScale < runAHigh.rayScale))
        throw InputError(
            "timing: the run with fewer rays needs the N_L of the A-run at N_L,high and a smaller k");
    // Everything per iteration.
    auto perIteration = [](const TimingRun& run, double time) { return time / run.iterationCount; };
    // [Eq. (2'), extension] The camera time's intercept in k: tau_0C.
    const double cameraHigh = perIteration(runAHigh, runAHigh.cameraTime);
    const double cameraFew = perIteration(runAFewRays, runAFewRays.cameraTime);
    const double cameraSlope = (cameraHigh - cameraFew) / (runAHigh.rayScale - runAFewRays.rayScale);
    FixedCostTimingSums result;
    result.fixedCameraTime = std::max(0.0, cameraHigh - runAHigh.rayScale * cameraSlope);
    // The light time's line in N_L over every run (least squares): slope t_L, intercept tau_0L.
    double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (const TimingRun* run : {&runAHigh, &runALow, &runAFewRays, &runBHigh, &runBLow}) {
        const double x = run->lightPathCount, y = perIteration(*run, run->lightTime);
        n += 1, sx += x, sy += y, sxx += x * x, sxy += x * y;
    }
    const double spread = n * sxx - sx * sx;
    if (!(spread > 0)) throw InputError("timing: the runs need two different N_L");
    const double lightSlope = std::max(0.0, (n * sxy - sx * sy) / spread);
    result.fixedLightTime = std::max(0.0, (sy - lightSlope * sx) / n);
    result.fixedTime = result.fixedLightTime + result.fixedCameraTime;
    // The paper's sums from the four runs with the fixed camera time taken out.
    auto withoutFixed = [&](TimingRun run) {
        run.cameraTime = std::max(0.0, run.cameraTime - result.fixedCameraTime * run.iterationCount);
        return run;
    };
    result.sums = recoverTimingSumsTwoLevels(withoutFixed(runAHigh), withoutFixed(runALow),
                                             withoutFixed(runBHigh), withoutFixed(runBLow), Abar, Bbar);
    result.sums.tL = lightSlope;
    return result;
}

}  // namespace bdpm
