#include "ref/render/render_json.h"

#include "ref/io/run_schema.h"

namespace bdpm {
namespace {

struct DirectLightName {
    DirectLight value;
    const char* name;
};
constexpr DirectLightName kDirectLightNames[] = {{DirectLight::NextEvent, "shadow"},
                                                 {DirectLight::Photons, "photons"}};

struct RoundingName {
    RoundingRule value;
    const char* name;
};
constexpr RoundingName kRoundingNames[] = {{RoundingRule::Paper, "paper"},
                                           {RoundingRule::Fractional, "fractional"},
                                           {RoundingRule::Stochastic, "stochastic"}};

}  // namespace

const char* directLightName(DirectLight directLight) {
    for (const DirectLightName& entry : kDirectLightNames)
        if (entry.value == directLight) return entry.name;
    return "";
}

const char* roundingName(RoundingRule rule) {
    for (const RoundingName& entry : kRoundingNames)
        if (entry.value == rule) return entry.name;
    return "";
}

bool directLightFromName(const std::string& name, DirectLight& directLight) {
    for (const DirectLightName& entry : kDirectLightNames)
        if (name == entry.name) {
            directLight = entry.value;
            return true;
        }
    return false;
}

bool roundingFromName(const std::string& name, RoundingRule& rule) {
    for (const RoundingName& entry : kRoundingNames)
        if (name == entry.name) {
            rule = entry.value;
            return true;
        }
    return false;
}

Json iterationRecordsJson(const std::vector<IterationRecord>& records) {
    using namespace run_schema::key;
    Json list = Json::array();
    for (const IterationRecord& record : records) {
        Json entry = Json::object();
        entry[kIteration] = record.iteration;
        entry[kLightSeconds] = record.lightSeconds;
        entry[kCameraSeconds] = record.cameraSeconds;
        entry[kMergeSeconds] = record.mergeSeconds;
        entry[kWallSeconds] = record.wallSeconds;
        entry[kLightRays] = record.lightRays;
        entry[kPhotons] = record.photons;
        entry[kCameraPathCount] = record.cameraPaths;
        entry[kCameraRays] = record.cameraRays;
        entry[kShadowRays] = record.shadowRays;
        entry[kQueries] = record.queries;
        entry[kPhotonsTested] = record.photonsTested;
        entry[kPhotonsFound] = record.photonsFound;
        list.push(entry);
    }
    return list;
}

Json renderParametersJson(const Scene& scene, const RenderSettings& settings, int threads) {
    using namespace run_schema::key;
    Json parameters = Json::object();
    parameters[kScene] = scene.sourcePath;
    parameters[kWidth] = scene.camera.width;
    parameters[kHeight] = scene.camera.height;
    parameters[kSceneSize] = scene.sceneSize();
    parameters[kRadiusFraction] = settings.radiusFraction;
    parameters[kRadius] = settings.radiusFraction * scene.sceneSize();
    parameters[kLightPaths] = settings.lightPathCount;
    parameters[kDiffuseDepth] = settings.diffuseDepth;
    parameters[kDirectLight] = directLightName(settings.directLight);
    parameters[kSeed] = settings.seed;
    parameters[kThreads] = threads;
    parameters[kRounding] = roundingName(settings.rounding);
    double targetSum = 0;
    for (double rays : settings.cameraRays) targetSum += rays;
    parameters[kMeanCameraRaysTarget] =
        settings.cameraRays.empty() ? 0.0 : targetSum / static_cast<double>(settings.cameraRays.size());
    return parameters;
}

}  // namespace bdpm
