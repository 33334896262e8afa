#include "ref/render/render_json.h"

#include "ref/io/run_schema.h"

namespace bdpm {
namespace {

template <class Enum>
struct NamedValue {
    Enum value;
    const char* name;
};
constexpr NamedValue<DirectLight> kDirectLightNames[] = {{DirectLight::NextEvent, "shadow"},
                                                         {DirectLight::Photons, "photons"}};
constexpr NamedValue<RoundingRule> kRoundingNames[] = {{RoundingRule::Paper, "paper"},
                                                       {RoundingRule::Fractional, "fractional"},
                                                       {RoundingRule::Stochastic, "stochastic"}};
constexpr NamedValue<RenderPipeline> kPipelineNames[] = {{RenderPipeline::Paths, "paths"},
                                                         {RenderPipeline::Wavefront, "wavefront"}};

template <class Enum, size_t N>
const char* nameIn(const NamedValue<Enum> (&table)[N], Enum value) {
    for (const NamedValue<Enum>& entry : table)
        if (entry.value == value) return entry.name;
    return "";
}

template <class Enum, size_t N>
bool valueIn(const NamedValue<Enum> (&table)[N], const std::string& name, Enum& value) {
    for (const NamedValue<Enum>& entry : table)
        if (name == entry.name) {
            value = entry.value;
            return true;
        }
    return false;
}

}  // namespace

const char* directLightName(DirectLight directLight) { return nameIn(kDirectLightNames, directLight); }

const char* roundingName(RoundingRule rule) { return nameIn(kRoundingNames, rule); }

const char* pipelineName(RenderPipeline pipeline) { return nameIn(kPipelineNames, pipeline); }

bool directLightFromName(const std::string& name, DirectLight& directLight) {
    return valueIn(kDirectLightNames, name, directLight);
}

bool roundingFromName(const std::string& name, RoundingRule& rule) {
    return valueIn(kRoundingNames, name, rule);
}

bool pipelineFromName(const std::string& name, RenderPipeline& pipeline) {
    return valueIn(kPipelineNames, name, pipeline);
}

Json iterationRecordsJson(const std::vector<IterationRecord>& records) {
    Json list = Json::array();
    for (const IterationRecord& record : records) list.push(iterationRecordJson(record));
    return list;
}

Json iterationRecordJson(const IterationRecord& record) {
    using namespace run_schema::key;
    Json entry = Json::object();
    entry[kIteration] = record.iteration;
    entry[kLightSeconds] = record.lightSeconds;
    entry[kCameraSeconds] = record.cameraSeconds;
    entry[kMergeSeconds] = record.mergeSeconds;
    entry[kLightCpuSeconds] = record.lightCpuSeconds;
    entry[kCameraCpuSeconds] = record.cameraCpuSeconds;
    entry[kMergeCpuSeconds] = record.mergeCpuSeconds;
    entry[kWallSeconds] = record.wallSeconds;
    entry[kLightRays] = record.lightRays;
    entry[kPhotons] = record.photons;
    entry[kCameraPathCount] = record.cameraPaths;
    entry[kCameraRays] = record.cameraRays;
    entry[kShadowRays] = record.shadowRays;
    entry[kQueries] = record.queries;
    entry[kPhotonsTested] = record.photonsTested;
    entry[kPhotonsFound] = record.photonsFound;
    return entry;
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
    parameters[kPipeline] = pipelineName(settings.pipeline);
    double targetSum = 0;
    for (double rays : settings.cameraRays) targetSum += rays;
    parameters[kMeanCameraRaysTarget] =
        settings.cameraRays.empty() ? 0.0 : targetSum / static_cast<double>(settings.cameraRays.size());
    return parameters;
}

}  // namespace bdpm
