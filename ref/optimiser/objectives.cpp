#include "ref/optimiser/objectives.h"

#include <string>

#include "ref/core/error.h"
#include "ref/optimiser/input_checks.h"
#include "ref/optimiser/mean_variance_rays.h"

namespace bdpm {

Objective parseObjective(const std::string& name) {
    if (name == "homogeneous") return Objective::Homogeneous;
    if (name == "rms") return Objective::Rms;
    if (name == "relative") return Objective::Relative;
    throw InputError("command line: --objective '" + name + "': expected homogeneous, rms or relative");
}

const char* objectiveName(Objective objective) {
    switch (objective) {
        case Objective::Homogeneous:
            return "homogeneous";
        case Objective::Rms:
            return "rms";
        case Objective::Relative:
            return "relative";
    }
    return "unknown";
}

ObjectiveRays optimiseForObjective(const ObjectiveInputs& inputs, const ObjectiveSettings& settings) {
    const size_t n = inputs.A.size();
    input_checks::requireMapsOfOneSize(
        "objectives",
        {{"A", n}, {"B", inputs.B.size()}, {"C", inputs.C.size()}, {"I", inputs.luminance.size()}});
    ObjectiveRays result;
    result.objective = settings.objective;
    result.relative = relativeWeights(inputs.luminance, settings.relativeFloor);
    if (settings.objective == Objective::Relative && result.relative.meanLuminance == 0.0)
        throw InputError(
            "relative objective: the image is black (mean luminance 0): no noise relative to it");
    switch (settings.objective) {
        case Objective::Homogeneous:
            // [Eqs. (5)-(9)] unchanged.
            result.rays = optimise(inputs.A, inputs.B, inputs.C, inputs.sums, settings.eps, settings.ncMin,
                                   settings.ncMax, settings.keepLightTerm, settings.nlMax);
            break;
        case Objective::Rms: {
            // [Eqs. (R1)-(R5)]
            const MeanVarianceProblem problem =
                makeMeanVarianceProblem(inputs.A, inputs.B, inputs.times, inputs.sums.tL);
            result.rays =
                optimiseMeanVariance(problem, settings.eps, settings.ncMin, settings.ncMax, settings.nlMax);
            result.rays.sums = timingSumsFromMaps(problem.A, problem.B, inputs.times, inputs.sums.tL);
            break;
        }
        case Objective::Relative: {
            // [Eqs. (Q1)-(Q3)], then (5)-(9) on the weighted maps.
            const std::vector<double>& w = result.relative.weights;
            const std::vector<double> A = weightedMap(inputs.A, w), B = weightedMap(inputs.B, w),
                                      C = weightedMap(inputs.C, w);
            result.rays =
                optimise(A, B, C, timingSumsFromMaps(A, B, inputs.times, inputs.sums.tL), settings.eps,
                         settings.ncMin, settings.ncMax, settings.keepLightTerm, settings.nlMax);
            break;
        }
    }
    // [Eqs. (P1)-(P3)] every measure for the chosen N_L and map.
    const NoiseModel model{
        inputs.A,     inputs.B,      inputs.C, settings.keepLightTerm, result.relative.weights,
        inputs.times, inputs.sums.tL};
    const double lightPaths = static_cast<double>(result.rays.lightPathCount);
    const std::vector<double>& map = result.rays.cameraRayMap;
    result.real = predictNoise(model, lightPaths, map);
    result.paper = predictNoise(model, lightPaths, map, RoundingRule::Paper);
    result.fractional = predictNoise(model, lightPaths, map, RoundingRule::Fractional);
    result.stochastic = predictNoise(model, lightPaths, map, RoundingRule::Stochastic);
    return result;
}

}  // namespace bdpm
