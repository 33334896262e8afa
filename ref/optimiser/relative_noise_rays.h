// The relative objective (beyond the paper, paper_notes.md section 6): noise homogeneous relative to
// brightness, i.e. the paper's worst-pixel rule (5)-(9) applied to the relative variance D(p)/I(p)^2. Reading
// and derivation: paper_notes.md, "Beyond the paper: objectives".
#pragma once

#include <cstddef>
#include <vector>

#include "ref/optimiser/paper_formulas.h"
#include "ref/optimiser/pixel_times.h"

namespace bdpm {

// The floor of the luminance a variance is divided by, as a fraction of the image's mean luminance: a pixel
// darker than 1 % of the mean is held to the relative noise of a pixel at 1 % of the mean. It guards the
// near-zero means only. On the 64x64 Cornell box it binds at the 64 black pixels and at 14 partly covered
// edge pixels below 1 % of the mean, whose means have 20 % standard errors (40 % in 1/I^2). The shadow band
// at 2-5 % of the mean is resolved (13 % errors) and keeps its weight, though the relative objective then
// gives its 206 pixels most of the camera rays: that is what homogeneous relative noise costs there.
// Measured in paper_notes.md, "Beyond the paper: objectives"; `bdpm optimize --relative-floor` changes it.
constexpr double kRelativeLuminanceFloor = 0.01;

struct RelativeWeights {
    std::vector<double> weights;        // w(p) = 1 / max(I(p), f Ibar)^2
    double meanLuminance = 0.0;         // Ibar, the mean of max(I, 0) over all pixels
    double floorLuminance = 0.0;        // f Ibar
    std::size_t flooredPixelCount = 0;  // pixels with I(p) < f Ibar (the floor is used)
};

// [Eq. (Q1)] A black image (Ibar = 0) has nothing to be relative to: every weight is +inf (a pixel without
// noise then has relative noise 0, see predictNoise; the relative objective refuses it). Throws InputError on
// an empty map, a non-finite luminance or f not in (0, 1].
RelativeWeights relativeWeights(const std::vector<double>& luminance,
                                double floorFraction = kRelativeLuminanceFloor);

// [Eq. (Q2)] w(p) X(p), the sign kept (the optimiser clamps and counts negative estimates).
std::vector<double> weightedMap(const std::vector<double>& values, const std::vector<double>& weights);

// [Eq. (Q3)] The time sums of (S)-(9) for any maps X = A, B from per-pixel times: hat(X t_Y) =
// sum_p max(X(p), 0) t_Y(p), Xbar the mean of max(X, 0), t_L as given. Throws InputError on mismatched sizes.
TimingSums timingSumsFromMaps(const std::vector<double>& A, const std::vector<double>& B,
                              const PixelTimes& times, double lightPathTime);

}  // namespace bdpm
