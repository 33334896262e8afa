// Denoising of the per-pixel coefficient estimates before they choose the rays.
#pragma once

#include <vector>

namespace bdpm {

// Why: the paper estimates A, B, C from 10^4 iterations; with the hundreds we can afford, the per-pixel B has
// a relative standard error of 0.2-0.7 on the Cornell box (heavy tails: camera paths that reach the hot spot
// under the light), and (5) would spread rays by the noise of B instead of by B.
struct SmoothingSettings {
    int radius = 0;  // half-width of the (2r+1)^2 window; 0 = per pixel, as the paper
    // > 0: a neighbour enters the mean only if it differs from the centre by at most this many combined
    // standard errors (hypot of the two), so that a peak or an edge the estimate resolves (the hot spot
    // under the light, the faces of a box) is kept while noise is averaged; 0 = plain box filter.
    double errorTolerance = 0.0;
};

// The mean over the window's pixels of the same object as the centre (and, with errorTolerance > 0, within
// the tolerance of it), so that the walls' coefficients never mix with the ceiling's. Pixels with object
// id < 0 (they see nothing) are left as they are. standardErrors may be empty when errorTolerance = 0.
// Throws InputError on mismatched sizes, a negative radius or a negative or non-finite tolerance.
std::vector<double> smoothWithinObjects(const std::vector<double>& values,
                                        const std::vector<double>& standardErrors,
                                        const std::vector<int>& objectIds, int width, int height,
                                        const SmoothingSettings& settings);

}  // namespace bdpm
