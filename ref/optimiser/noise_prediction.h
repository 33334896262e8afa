// `bdpm predict`: the one-iteration variance that the coefficients predict for a given N_L and N_C(p) map,
// by (D), (D') with both readings of A, and (4).
#pragma once

#include <vector>

namespace bdpm {

struct PredictedVariance {
    std::vector<double> exact;                // (D) with V, B, C
    std::vector<double> paper;                // (D') with A = V (the paper's reading)
    std::vector<double> paperWithExactCross;  // (D') with A = V - B - C: equal to (D)
    std::vector<double> noLightTerm;          // (4) with A = V
};

// [Eqs. (D), (D'), (4)] Pixel by pixel; a pixel with N_C(p) = 0 has no estimate and gets NaN in every map.
// Throws InputError on maps of unequal sizes or N_L < 1.
PredictedVariance predictVariance(const std::vector<double>& V, const std::vector<double>& B,
                                  const std::vector<double>& C, double lightPathCount,
                                  const std::vector<double>& cameraPathCount);

}  // namespace bdpm
