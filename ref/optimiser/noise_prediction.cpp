#include "ref/optimiser/noise_prediction.h"

#include <limits>

#include "ref/core/error.h"
#include "ref/optimiser/paper_formulas.h"

namespace bdpm {

PredictedVariance predictVariance(const std::vector<double>& V, const std::vector<double>& B,
                                  const std::vector<double>& C, double lightPathCount,
                                  const std::vector<double>& cameraPathCount) {
    const size_t pixelCount = V.size();
    if (B.size() != pixelCount || C.size() != pixelCount || cameraPathCount.size() != pixelCount)
        throw InputError("predict: maps of unequal sizes");
    if (!(lightPathCount >= 1)) throw InputError("predict: N_L must be >= 1");
    const double none = std::numeric_limits<double>::quiet_NaN();
    PredictedVariance predicted;
    predicted.exact.assign(pixelCount, none);
    predicted.paper.assign(pixelCount, none);
    predicted.paperWithExactCross.assign(pixelCount, none);
    predicted.noLightTerm.assign(pixelCount, none);
    for (size_t p = 0; p < pixelCount; ++p) {
        const double rays = cameraPathCount[p];
        if (!(rays > 0)) continue;
        predicted.exact[p] = varianceExact(V[p], B[p], C[p], lightPathCount, rays);
        predicted.paper[p] = variancePaper(V[p], B[p], C[p], lightPathCount, rays);
        predicted.paperWithExactCross[p] =
            variancePaper(crossTermExact(V[p], B[p], C[p]), B[p], C[p], lightPathCount, rays);
        predicted.noLightTerm[p] = varianceNoLightTerm(V[p], B[p], lightPathCount, rays);
    }
    return predicted;
}

}  // namespace bdpm
