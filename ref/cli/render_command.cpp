#include <cmath>
#include <cstdio>
#include <iostream>

#include "ref/camera/first_hit_objects.h"
#include "ref/cli/commands.h"
#include "ref/cli/run_support.h"
#include "ref/core/error.h"
#include "ref/io/run_outputs.h"
#include "ref/io/run_schema.h"
#include "ref/render/path_tracer.h"
#include "ref/render/render_json.h"

namespace bdpm::cli {

using namespace run_schema;

int renderCommand(const std::vector<std::string>& argv) {
    Arguments args(
        "render",
        "bdpm render SCENE --out DIR [--iterations K] [--light-paths N] "
        "[--camera-paths N | --camera-map FILE.exr [--camera-map-channel NAME]] [--radius F] [--bdd D] "
        "[--direct shadow|photons] [--seed S] [--threads T] [--rounding paper|fractional|stochastic] "
        "[--time-pixels]",
        bdpmRenderOptions("16", "10000", "4"));
    if (!args.parseOrPrintHelp(argv)) return 0;
    const Scene scene = sceneFrom(args);
    const RenderSettings settings = renderSettingsFrom(args, scene);
    const int iterations = static_cast<int>(args.integer("iterations", 1));
    SceneRun run(args, scene);

    // Render K iterations.
    BdpmRenderer renderer(run.geometry, settings, run.pool);
    ProgressMonitor monitor;
    const std::vector<IterationRecord> records = renderIterations(renderer, 0, iterations, "render", monitor);

    // Per-pixel outputs.
    const PixelAccumulators& pixels = renderer.accumulators();
    const int pixelCount = scene.pixelCount();
    const std::vector<double> mean = pixels.meanLuminance();
    std::vector<double> variance(pixelCount), stderrOfMean(pixelCount), cameraRaysUsed(pixelCount),
        iterationsCounted(pixelCount), cameraTime(pixelCount), mergeTime(pixelCount);
    const double doneIterations = static_cast<double>(std::max<size_t>(1, records.size()));
    for (int p = 0; p < pixelCount; ++p) {
        const RunningStats& estimate = pixels.iterationEstimate[p];
        variance[p] = estimate.variance();
        stderrOfMean[p] = estimate.standardError();
        iterationsCounted[p] = static_cast<double>(estimate.count());
        cameraRaysUsed[p] = static_cast<double>(pixels.cameraPathCount[p]) / doneIterations;
        const double paths = static_cast<double>(pixels.cameraPathCount[p]);
        cameraTime[p] = paths > 0 ? pixels.cameraSeconds[p] / paths : 0.0;
        mergeTime[p] = paths > 0 ? pixels.mergeSeconds[p] / (paths * settings.lightPathCount) : 0.0;
    }
    ExrImage image;
    image.width = scene.camera.width;
    image.height = scene.camera.height;
    addChannel(image, channel::kMean, mean);
    addChannel(image, channel::kVariance, variance);
    addChannel(image, channel::kMeanStderr, stderrOfMean);
    addChannel(image, channel::kCameraPaths, cameraRaysUsed);
    addChannel(image, channel::kCameraPathsTarget, settings.cameraRays);
    addChannel(image, channel::kIterations, iterationsCounted);
    static_assert(run_schema::kVarianceBatches == bdpm::kVarianceBatches,
                  "the renderer's batches are the run schema's");
    for (int batch = 0; batch < run_schema::kVarianceBatches; ++batch) {
        std::vector<double> batchVariance(pixelCount);
        for (int p = 0; p < pixelCount; ++p)
            batchVariance[p] = pixels.batchEstimate[static_cast<size_t>(batch) * pixelCount + p].variance();
        addChannel(image, channel::varianceBatch(batch), batchVariance);
    }
    if (settings.timePixels) {
        addChannel(image, channel::kCameraTime, cameraTime);
        addChannel(image, channel::kMergeTime, mergeTime);
    }

    // Summary.
    Json summary = Json::object();
    summary[key::kCommand] = "render";
    summary[key::kParameters] = renderParametersJson(scene, settings, run.threads);
    summary[key::kParameters][key::kOptions] = optionsJson(args);
    summary[key::kIterationsRequested] = iterations;
    summary[key::kIterationsDone] = records.size();
    summary[key::kInterrupted] = interrupted();
    summary[key::kIterationRecords] = iterationRecordsJson(records);
    summary[key::kMeanLuminance] = imageMean(mean);
    summary[key::kMeanVariance] = imageMean(variance);
    summary[key::kMeanCameraRaysUsed] = imageMean(cameraRaysUsed);
    const std::vector<int> objectOfPixel = firstHitObjects(run.geometry);
    summary[key::kRegionMeanLuminance] = regionMeans(scene.objectNames(), objectOfPixel, mean);
    summary[key::kRegionMeanVariance] = regionMeans(scene.objectNames(), objectOfPixel, variance);
    addRegionLabels(image, summary, scene.objectNames(), objectOfPixel);
    writeRunOutputs(run.outDir, file::kRenderExr, file::kRenderPng, file::kRenderJson, image, channel::kMean,
                    summary);
    std::fprintf(stderr, "render: wrote %s/%s, %s, %s\n", run.outDir.c_str(), file::kRenderExr,
                 file::kRenderPng, file::kRenderJson);
    return exitStatus();
}

int referenceCommand(const std::vector<std::string>& argv) {
    Arguments args("reference", "bdpm reference SCENE --out DIR [--samples N] [--seed S] [--threads T]",
                   {{"out", "", "output folder (required)"},
                    {"samples", "256", "paths per pixel"},
                    {"seed", "1", "random seed"},
                    {"threads", "0", "worker threads (0 = all cores)"}});
    if (!args.parseOrPrintHelp(argv)) return 0;
    const Scene scene = sceneFrom(args);
    const int samples = static_cast<int>(args.integer("samples", 1));
    const uint64_t seed = static_cast<uint64_t>(args.integer("seed", 0));
    SceneRun run(args, scene);

    // Path-trace in passes so that progress and Ctrl-C are responsive.
    PathTracer tracer(run.geometry, seed, run.pool);
    constexpr int kSamplesPerPass = 8;
    Progress progress("reference", samples);
    uint64_t rays = 0;
    while (tracer.samplesTaken() < samples && !interrupted()) {
        rays += tracer.renderPass(std::min(kSamplesPerPass, samples - tracer.samplesTaken())).rays;
        progress.update(tracer.samplesTaken());
    }
    progress.finish(tracer.samplesTaken());

    const int pixelCount = scene.pixelCount();
    std::vector<double> mean(pixelCount), variance(pixelCount), stderrOfMean(pixelCount),
        sampleCount(pixelCount);
    for (int p = 0; p < pixelCount; ++p) {
        const RunningStats& pixel = tracer.pixels()[p];
        mean[p] = pixel.mean();
        variance[p] = pixel.variance();
        stderrOfMean[p] = pixel.standardError();
        sampleCount[p] = static_cast<double>(pixel.count());
    }
    ExrImage image;
    image.width = scene.camera.width;
    image.height = scene.camera.height;
    addChannel(image, channel::kMean, mean);
    addChannel(image, channel::kVariance, variance);
    addChannel(image, channel::kMeanStderr, stderrOfMean);
    addChannel(image, channel::kSamples, sampleCount);
    Json summary = Json::object();
    summary[key::kCommand] = "reference";
    summary[key::kScene] = scene.sourcePath;
    summary[key::kSamplesRequested] = samples;
    summary[key::kSamplesDone] = tracer.samplesTaken();
    summary[key::kSeed] = seed;
    summary[key::kThreads] = run.threads;
    summary[key::kRayCount] = rays;
    summary[key::kInterrupted] = interrupted();
    summary[key::kMeanLuminance] = imageMean(mean);
    const std::vector<int> objectOfPixel = firstHitObjects(run.geometry);
    summary[key::kRegionMeanLuminance] = regionMeans(scene.objectNames(), objectOfPixel, mean);
    addRegionLabels(image, summary, scene.objectNames(), objectOfPixel);
    writeRunOutputs(run.outDir, file::kReferenceExr, file::kReferencePng, file::kReferenceJson, image,
                    channel::kMean, summary);
    std::fprintf(stderr, "reference: wrote %s/%s, %s, %s\n", run.outDir.c_str(), file::kReferenceExr,
                 file::kReferencePng, file::kReferenceJson);
    return exitStatus();
}

}  // namespace bdpm::cli
