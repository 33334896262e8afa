#include "ref/io/optimal_rays_json.h"

#include "ref/io/run_outputs.h"
#include "ref/io/run_schema.h"
#include "ref/io/timing_sums_json.h"

namespace bdpm {

void addOptimalRays(Json& summary, const OptimalRays& rays, const std::vector<double>& paperRoundedMap) {
    using namespace run_schema::key;
    addTimingSums(summary, rays.sums);
    summary[kSigmaInf] = rays.sigmaInf;
    summary[kLightPathsInf] = rays.lightPathsInf;
    summary[kCameraRaysForTolerance] = rays.cameraRaysForTolerance;
    summary[kMeanCameraRays] = rays.meanCameraRays;
    summary[kMeanCameraRaysClamped] = rays.cameraRaysClamped;
    summary[kLightPathsReal] = rays.lightPathsReal;
    summary[kLightPaths] = rays.lightPathCount;
    summary[kLightPathsClamped] = rays.lightPathsClamped;
    summary[kSigmaPredicted] = rays.sigmaPredicted;
    summary[kTauPredicted] = rays.iterationTimePredicted;
    summary[kMeanCameraRaysPaperRounding] = imageMean(paperRoundedMap);
    summary[kNegativePixels] = rays.negativePixelCount;
    summary[kEmptyPixels] = rays.emptyPixelCount;
    summary[kLightTermKept] = rays.lightTermKept;
    if (!rays.lightTermKept) return;
    Json& exact = summary[kExactVariant];
    exact[kNoiseLevelPaper] = rays.noiseLevelPaper;
    exact[kWorstVarianceOfPaperMap] = rays.worstVarianceOfPaperMap;
    exact[kNoiseLevelWithLightTerm] = rays.noiseLevelWithLightTerm;
    exact[kMaxRelativeRayChange] = rays.maxRelativeRayChange;
    exact[kIrreduciblePixels] = rays.irreduciblePixelCount;
}

}  // namespace bdpm
