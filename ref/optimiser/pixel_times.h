// Per-pixel times t_C(p), t_M(p) fit for choosing rays: the objectives beyond the paper weight every pixel
// by its own time, where the paper's (5) needs only four sums.
#pragma once

#include <vector>

#include "ref/optimiser/paper_formulas.h"
#include "ref/optimiser/pixel_timing.h"

namespace bdpm {

// Why: a per-pixel timer also counts the time slices the shared machine gives to other processes. On the
// 64x64 Cornell box (`bdpm timing`, 2 threads on a loaded 2-core machine) 124 of 4096 pixels had t_C(p) above
// 5 times the median (up to 2000 times: one time slice on one path), 27 were negative and 83 untimed (no
// path in the timing runs); the median pixel was 5.7e-7 s, the 10-90 % range 4.8e-7 to 7.4e-7 s. A spike is
// the machine, not the pixel, and the rms map's sqrt(g/s) would follow it. The window median removes sparse
// spikes (a 5x5 median breaks only where 13 of 25 pixels are spikes) and keeps the variation across the
// image on scales above the window. The waiting is real time all the same: the medians' sums were 0.11-0.29
// of the measured sums (the raw maps' 0.39-1.25), so (T2) puts it back, spread evenly.
constexpr int kTimeMedianRadius = 2;

// [Eq. (T1)] Each map separately (PixelTimes of pixel_timing.h, here with every time >= 0): the median over
// the (2r+1)^2 window of the timed pixels (timedPaths > 0) with the centre's object id (the object's median
// where the window has none or its median is <= 0, the image's where the object's is missing or <= 0, 0 where
// nothing is timed), clamped to >= 0. Throws InputError on mismatched sizes, a negative radius, a non-finite
// time or a negative or non-finite path count.
PixelTimes robustPixelTimes(const std::vector<double>& cameraTime, const std::vector<double>& mergeTime,
                            const std::vector<double>& timedPaths, const std::vector<int>& objectIds,
                            int width, int height, int radius = kTimeMedianRadius);

// [Eq. (T2)] Each map scaled by one factor so that it gives the time sums that `bdpm timing` measured
// with its phase timers: the timing runs traced k_A A(p) + k_B B(p) camera paths through p per iteration, so
// k_A hat(A t) + k_B hat(B t) of the map must equal that of the measured sums (t = t_C, then t_M). The time
// slices the medians removed come back spread evenly, and every objective's predictions share the time
// scale of the paper's (9). A zero target gives the zero map; a zero map under a positive target the
// uniform one that meets it. A, B are the maps the timing runs used (negative values count as 0).
// Throws InputError on mismatched sizes, k_A or k_B not finite and > 0, or invalid sums.
PixelTimes scaleToTimingSums(const PixelTimes& times, const std::vector<double>& A,
                             const std::vector<double>& B, double kA, double kB, const TimingSums& sums);

}  // namespace bdpm
