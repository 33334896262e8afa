// The per-pixel times t_C(p), t_M(p) of timing.exr from runs with per-pixel timers (the paper's section 5
// cross-check, and a picture), and the time sums those maps give.
#pragma once

#include <vector>

#include "ref/optimiser/paper_formulas.h"

namespace bdpm {

// What per-pixel timers measured in one or more runs at the same N_L, summed over runs and iterations.
struct PixelTimerTotals {
    double lightPathCount = 0;          // N_L of the runs
    std::vector<double> cameraSeconds;  // per pixel: camera-path time without merging
    std::vector<double> mergeSeconds;   // per pixel: grid queries and merging
    std::vector<double> cameraPaths;    // per pixel: camera paths traced
};

// t_C(p) in seconds per camera path, t_M(p) in seconds per (camera path, light path) pair.
struct PixelTimes {
    std::vector<double> cameraTime;
    std::vector<double> mergeTime;
};

// [Eq. (2), Sec. 5] The paper's model from one N_L: t_C(p) = camera seconds / paths and t_M(p) = merge
// seconds / (paths N_L). Pixels without camera paths get 0. Throws InputError on maps of unequal sizes or
// N_L <= 0.
PixelTimes pixelTimesOneLevel(const PixelTimerTotals& runs);

// [Eq. (2), Sec. 5, extension] The same split as the time sums (splitQueryCost), pixel by pixel: the merge
// time per camera path is q(p) + N_L t_M(p), so t_M(p) is its slope between the two N_L and the intercept
// q(p), which does not grow with N_L, joins t_C(p) (whose camera part pools both levels). Not clamped:
// single pixels are noisy and may come out negative, but the sums of the maps are not biased. A pixel
// without paths at the low N_L falls back to pixelTimesOneLevel; one without paths at the high N_L gets 0.
// Throws InputError on maps of unequal sizes or unless high N_L > low N_L > 0.
PixelTimes pixelTimesTwoLevels(const PixelTimerTotals& high, const PixelTimerTotals& low);

// [Eq. (2), Sec. 5] The four sums hat(X t_Y) = sum_p max(X(p), 0) t_Y(p) of the maps, with t_L given and
// Abar, Bbar the means of the clamped A, B: the per-pixel counterpart of recoverTimingSums.
TimingSums timingSumsOfMaps(const std::vector<double>& A, const std::vector<double>& B,
                            const PixelTimes& times, double lightPathTime);

}  // namespace bdpm
