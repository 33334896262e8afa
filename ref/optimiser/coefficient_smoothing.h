// Denoising of the per-pixel coefficient estimates before they choose the rays.
#pragma once

#include <vector>

namespace bdpm {

// Box filter of half-width radius (a (2r+1)^2 window) over the pixels of the same object only, so that the
// walls' coefficients never mix with the ceiling's. Pixels with object id < 0 (they see nothing) are left as
// they are. Why: the paper estimates A, B, C from 10^4 iterations; with the hundreds we can afford, the
// per-pixel B has a relative standard error of 0.6 on the Cornell box (heavy tails: camera paths that reach
// the hot spot under the light), and (5) would spread rays by the noise of B instead of B. radius = 0 returns
// the map unchanged.
std::vector<double> smoothWithinObjects(const std::vector<double>& values, const std::vector<int>& objectIds,
                                        int width, int height, int radius);

}  // namespace bdpm
