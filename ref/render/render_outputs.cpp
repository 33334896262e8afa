#include "ref/render/render_outputs.h"

#include <cmath>

#include "ref/core/error.h"
#include "ref/io/run_schema.h"

namespace bdpm {

const char* directLightName(DirectLight directLight) {
    return directLight == DirectLight::Photons ? "photons" : "shadow";
}

DirectLight directLightFromName(const std::string& name, const std::string& where) {
    if (name == "photons") return DirectLight::Photons;
    if (name == "shadow") return DirectLight::NextEvent;
    throw InputError(where, 0, "direct light '" + name + "': expected photons or shadow");
}

const char* roundingRuleName(RoundingRule rule) {
    switch (rule) {
        case RoundingRule::Paper:
            return "paper";
        case RoundingRule::Fractional:
            return "fractional";
        case RoundingRule::Stochastic:
            return "stochastic";
    }
    return "";
}

RoundingRule roundingRuleFromName(const std::string& name, const std::string& where) {
    if (name == "paper") return RoundingRule::Paper;
    if (name == "fractional") return RoundingRule::Fractional;
    if (name == "stochastic") return RoundingRule::Stochastic;
    throw InputError(where, 0, "rounding '" + name + "': expected paper, fractional or stochastic");
}
namespace {

void addChannel(ExrImage& image, const std::string& name, const std::vector<double>& values) {
    image.channels[name].assign(values.begin(), values.end());
}

// Iterations of batch b among the first `iterationsDone`.
int batchIterations(int batch, int iterationsDone) {
    int count = 0;
    for (int k = 0; k < iterationsDone; ++k) count += schema::varianceBatchOf(k) == batch;
    return count;
}

}  // namespace

std::vector<double> iterationVariance(const std::vector<WeightedRunningStats>& pathEstimate,
                                      const std::vector<double>& meanCameraPaths) {
    std::vector<double> variance(pathEstimate.size(), 0.0);
    for (size_t p = 0; p < variance.size(); ++p)
        if (meanCameraPaths[p] > 0) variance[p] = pathEstimate[p].variancePerWeight() / meanCameraPaths[p];
    return variance;
}

ExrImage renderImage(const Scene& scene, const RenderSettings& settings, const PixelAccumulators& pixels,
                     int iterationsDone, const std::vector<int>& objectOfPixel) {
    const int pixelCount = scene.pixelCount();
    const double iterations = static_cast<double>(std::max(1, iterationsDone));
    std::vector<double> meanPaths(pixelCount), stderrOfMean(pixelCount), iterationsCounted(pixelCount),
        cameraTime(pixelCount), mergeTime(pixelCount);
    for (int p = 0; p < pixelCount; ++p) {
        const double paths = static_cast<double>(pixels.cameraPathCount[p]);
        meanPaths[p] = paths / iterations;
        stderrOfMean[p] = paths > 0 ? std::sqrt(pixels.pathEstimate[p].variancePerWeight() / paths) : 0.0;
        iterationsCounted[p] = static_cast<double>(pixels.pathEstimate[p].count());
        cameraTime[p] = paths > 0 ? pixels.cameraSeconds[p] / paths : 0.0;
        mergeTime[p] = paths > 0 ? pixels.mergeSeconds[p] / (paths * settings.lightPathCount) : 0.0;
    }
    ExrImage image;
    image.width = scene.camera.width;
    image.height = scene.camera.height;
    addChannel(image, schema::kMean, pixels.meanLuminance());
    addChannel(image, schema::kVariance, iterationVariance(pixels.pathEstimate, meanPaths));
    addChannel(image, schema::kMeanStderr, stderrOfMean);
    addChannel(image, schema::kCameraPathsUsed, meanPaths);
    addChannel(image, schema::kCameraPathsTarget, settings.cameraRays);
    addChannel(image, schema::kIterationsCounted, iterationsCounted);
    for (int batch = 0; batch < schema::kVarianceBatches; ++batch) {
        // Each batch's variance over the camera paths it had per iteration of the batch.
        const int count = batchIterations(batch, iterationsDone);
        const auto first = pixels.batchEstimate.begin() + static_cast<std::ptrdiff_t>(batch) * pixelCount;
        const std::vector<WeightedRunningStats> batchStats(first, first + pixelCount);
        std::vector<double> batchPaths(pixelCount, 0.0);
        for (int p = 0; p < pixelCount; ++p)
            if (count > 0) batchPaths[p] = batchStats[p].weightSum() / count;
        addChannel(image, schema::varianceBatch(batch), iterationVariance(batchStats, batchPaths));
    }
    if (settings.timePixels) {
        addChannel(image, schema::kCameraTime, cameraTime);
        addChannel(image, schema::kMergeTime, mergeTime);
    }
    image.channels[schema::kObjectId].assign(objectOfPixel.begin(), objectOfPixel.end());
    return image;
}

Json renderParametersJson(const Scene& scene, const RenderSettings& settings, double radius, int threads) {
    Json parameters = Json::object();
    parameters["scene"] = scene.sourcePath;
    parameters["width"] = scene.camera.width;
    parameters["height"] = scene.camera.height;
    parameters["scene_size"] = scene.sceneSize();
    parameters["radius_fraction"] = settings.radiusFraction;
    parameters["radius"] = radius;
    parameters["light_paths"] = static_cast<uint64_t>(settings.lightPathCount);
    parameters["bdd"] = settings.diffuseDepth;
    parameters["direct"] = directLightName(settings.directLight);
    parameters["seed"] = settings.seed;
    parameters["threads"] = threads;
    parameters["rounding"] = roundingRuleName(settings.rounding);
    double targetSum = 0;
    for (double rays : settings.cameraRays) targetSum += rays;
    parameters["mean_camera_rays_target"] = targetSum / static_cast<double>(settings.cameraRays.size());
    return parameters;
}

Json iterationRecordsJson(const std::vector<IterationRecord>& records) {
    Json list = Json::array();
    for (const IterationRecord& record : records) {
        Json entry = Json::object();
        entry["iteration"] = record.iteration;
        entry[schema::kLightSeconds] = record.lightSeconds;
        entry[schema::kCameraSeconds] = record.cameraSeconds;
        entry[schema::kMergeSeconds] = record.mergeSeconds;
        entry[schema::kLightCpu] = record.lightCpuSeconds;
        entry[schema::kCameraCpu] = record.cameraCpuSeconds;
        entry[schema::kMergeCpu] = record.mergeCpuSeconds;
        entry[schema::kWallSeconds] = record.wallSeconds;
        entry["light_rays"] = record.lightRays;
        entry["photons"] = record.photons;
        entry["camera_paths"] = record.cameraPaths;
        entry["camera_rays"] = record.cameraRays;
        entry["shadow_rays"] = record.shadowRays;
        entry["queries"] = record.queries;
        entry["photons_tested"] = record.photonsTested;
        entry["photons_found"] = record.photonsFound;
        list.push(entry);
    }
    return list;
}

Json checkpointsJson(const std::vector<Checkpoint>& checkpoints) {
    Json list = Json::array();
    for (const Checkpoint& checkpoint : checkpoints) {
        Json entry = Json::object();
        entry["iterations"] = checkpoint.iterations;
        entry["cpu_seconds"] = checkpoint.cpuSeconds;
        entry["phase_seconds"] = checkpoint.phaseSeconds;
        entry["wall_seconds"] = checkpoint.wallSeconds;
        list.push(entry);
    }
    return list;
}

ExrImage checkpointImage(const Scene& scene, const std::vector<Checkpoint>& checkpoints) {
    ExrImage image;
    image.width = scene.camera.width;
    image.height = scene.camera.height;
    for (const Checkpoint& checkpoint : checkpoints)
        addChannel(image, schema::checkpointMean(checkpoint.iterations), checkpoint.mean);
    return image;
}

}  // namespace bdpm
