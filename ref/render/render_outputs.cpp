#include "ref/render/render_outputs.h"

#include <cmath>

#include "ref/io/run_schema.h"

namespace bdpm {

namespace {

void addChannel(ExrImage& image, const std::string& name, const std::vector<double>& values) {
    image.channels[name].assign(values.begin(), values.end());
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
    addChannel(image, run_schema::channel::kMean, pixels.meanLuminance());
    addChannel(image, run_schema::channel::kVariance, iterationVariance(pixels.pathEstimate, meanPaths));
    addChannel(image, run_schema::channel::kMeanStderr, stderrOfMean);
    addChannel(image, run_schema::channel::kCameraPaths, meanPaths);
    addChannel(image, run_schema::channel::kCameraPathsTarget, settings.cameraRays);
    addChannel(image, run_schema::channel::kIterations, iterationsCounted);
    for (int batch = 0; batch < run_schema::kVarianceBatches; ++batch) {
        // Each batch's per-path variance over the render's mean paths per iteration, as `variance`: the
        // batch's own mean paths would weigh a batch that drew few of a pixel's paths by their inverse.
        const auto first = pixels.batchEstimate.begin() + static_cast<std::ptrdiff_t>(batch) * pixelCount;
        const std::vector<WeightedRunningStats> batchStats(first, first + pixelCount);
        addChannel(image, run_schema::channel::varianceBatch(batch),
                   iterationVariance(batchStats, meanPaths));
    }
    if (settings.timePixels) {
        addChannel(image, run_schema::channel::kCameraTime, cameraTime);
        addChannel(image, run_schema::channel::kMergeTime, mergeTime);
    }
    image.channels[run_schema::channel::kObjectId].assign(objectOfPixel.begin(), objectOfPixel.end());
    return image;
}

Json checkpointsJson(const std::vector<Checkpoint>& checkpoints) {
    Json list = Json::array();
    for (const Checkpoint& checkpoint : checkpoints) {
        Json entry = Json::object();
        entry[run_schema::key::kCheckpointIterations] = checkpoint.iterations;
        entry[run_schema::key::kCheckpointCpuSeconds] = checkpoint.cpuSeconds;
        entry[run_schema::key::kCheckpointPhaseSeconds] = checkpoint.phaseSeconds;
        entry[run_schema::key::kCheckpointWallSeconds] = checkpoint.wallSeconds;
        list.push(entry);
    }
    return list;
}

ExrImage checkpointImage(const Scene& scene, const std::vector<Checkpoint>& checkpoints) {
    ExrImage image;
    image.width = scene.camera.width;
    image.height = scene.camera.height;
    for (const Checkpoint& checkpoint : checkpoints)
        addChannel(image, run_schema::channel::checkpointMean(checkpoint.iterations), checkpoint.mean);
    return image;
}

}  // namespace bdpm
