#include "ref/io/objective_json.h"

#include "ref/io/run_schema.h"

namespace bdpm {

Json noiseMeasuresJson(const NoiseMeasures& measures) {
    Json json = Json::object();
    json["worst_sigma"] = measures.worstSigma;
    json["mean_sigma"] = measures.meanSigma;
    json["worst_relative_sigma"] = measures.worstRelativeSigma;
    json["mean_relative_sigma"] = measures.meanRelativeSigma;
    json["tau"] = measures.iterationTime;
    json["mean_N_C"] = measures.meanCameraRays;
    return json;
}

void addObjectivePredictions(Json& object, const ObjectiveRays& rays, const ObjectiveSettings& settings) {
    object[run_schema::key::kObjective] = objectiveName(rays.objective);
    Json floor = Json::object();
    floor["fraction"] = settings.relativeFloor;
    floor["luminance"] = rays.relative.floorLuminance;
    floor["mean_luminance"] = rays.relative.meanLuminance;
    floor["floored_pixels"] = static_cast<uint64_t>(rays.relative.flooredPixelCount);
    object[run_schema::key::kRelativeFloor] = floor;
    object[run_schema::key::kVarianceModel] = settings.keepLightTerm ? "(D')" : "(4)";
    Json predicted = Json::object();
    predicted["real"] = noiseMeasuresJson(rays.real);
    predicted["paper"] = noiseMeasuresJson(rays.paper);
    predicted["fractional"] = noiseMeasuresJson(rays.fractional);
    predicted["stochastic"] = noiseMeasuresJson(rays.stochastic);
    object[run_schema::key::kPredicted] = predicted;
}

}  // namespace bdpm
