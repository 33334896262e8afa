#include <cmath>
#include <cstdio>
#include <iostream>

#include "ref/cli/commands.h"
#include "ref/cli/run_support.h"
#include "ref/core/error.h"
#include "ref/render/path_tracer.h"
#include "ref/scene/scene_parser.h"

namespace bdpm::cli {
namespace {
DirectLight parseDirectLight(const std::string& name) {
    if (name == "photons") return DirectLight::Photons;
    if (name == "shadow") return DirectLight::NextEvent;
    throw InputError("command line: --direct '" + name + "': expected photons or shadow");
}

RoundingRule parseRounding(const std::string& name) {
    if (name == "paper") return RoundingRule::Paper;
    if (name == "fractional") return RoundingRule::Fractional;
    if (name == "stochastic") return RoundingRule::Stochastic;
    throw InputError("command line: --rounding '" + name + "': expected paper, fractional or stochastic");
}

const char* directLightName(DirectLight directLight) {
    return directLight == DirectLight::Photons ? "photons" : "shadow";
}

const char* roundingName(RoundingRule rule) {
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

}  // namespace

std::vector<OptionSpec> bdpmRenderOptions(const std::string& defaultIterations,
                                          const std::string& defaultLightPaths,
                                          const std::string& defaultCameraPaths) {
    return {
        {"out", "", "output folder (required)"},
        {"iterations", defaultIterations, "iterations K"},
        {"light-paths", defaultLightPaths, "light paths per iteration N_L"},
        {"camera-paths", defaultCameraPaths, "uniform camera paths per pixel N_C"},
        {"camera-map", "",
         "EXR with a real N_C(p) per pixel (channel N_C_real, else N_C); overrides --camera-paths"},
        {"radius", "0.0083", "merge radius R as a fraction of the scene size"},
        {"bdd", "1", "diffuse depth of camera paths (BDD)"},
        {"direct", "photons",
         "direct light at x_1..x_BDD: photons (METHOD.md's reading) or shadow (a shadow ray)"},
        {"seed", "1", "random seed"},
        {"threads", "0", "worker threads (0 = all cores)"},
        {"rounding", "paper",
         "integer N_C(p): paper = max(1, round(x)); fractional = floor/ceil averaging x over iterations; "
         "stochastic"},
        {"time-pixels", "", "also time each pixel's camera paths and merges (t_C, t_M channels)", true},
    };
}

int threadCountFrom(const Arguments& args) {
    const long long threads = args.integer("threads", 0);
    return threads == 0 ? ThreadPool::hardwareThreads() : static_cast<int>(threads);
}

std::vector<double> readCameraRayMap(const std::string& path, const Scene& scene) {
    const ExrImage image = readExr(path);
    if (image.width != scene.camera.width || image.height != scene.camera.height)
        throw InputError(path, 0,
                         "N_C map is " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                             " but the scene renders " + std::to_string(scene.camera.width) + "x" +
                             std::to_string(scene.camera.height));
    const std::string channel = image.has("N_C_real") ? "N_C_real" : "N_C";
    const std::vector<float>& values = image.channel(channel, path);
    std::vector<double> rays(values.begin(), values.end());
    for (size_t p = 0; p < rays.size(); ++p)
        if (!std::isfinite(rays[p]) || rays[p] < 0)
            throw InputError(path, 0,
                             "channel " + channel + " pixel (" + std::to_string(p % image.width) + ", " +
                                 std::to_string(p / image.width) + ") has invalid ray count " +
                                 std::to_string(rays[p]));
    return rays;
}

RenderSettings renderSettingsFrom(const Arguments& args) {
    RenderSettings settings;
    settings.lightPathCount = static_cast<uint32_t>(args.integer("light-paths", 1));
    settings.radiusFraction = args.positiveReal("radius");
    settings.diffuseDepth = static_cast<int>(args.integer("bdd", 0));
    settings.directLight = parseDirectLight(args.text("direct"));
    settings.seed = static_cast<uint64_t>(args.integer("seed", 0));
    settings.rounding = parseRounding(args.text("rounding"));
    settings.timePixels = args.flag("time-pixels");
    return settings;
}

RenderSettings renderSettingsFrom(const Arguments& args, const Scene& scene) {
    RenderSettings settings = renderSettingsFrom(args);
    if (args.given("camera-map")) {
        settings.cameraRays = readCameraRayMap(args.text("camera-map"), scene);
    } else {
        settings.cameraRays.assign(scene.pixelCount(), static_cast<double>(args.integer("camera-paths", 1)));
    }
    return settings;
}

std::vector<IterationRecord> runIterations(BdpmRenderer& renderer, int firstIteration, int count,
                                           const std::string& label, ContributionObserver* observer) {
    std::vector<IterationRecord> records;
    Progress progress(label, count);
    for (int k = 0; k < count && !interrupted(); ++k) {
        records.push_back(renderer.renderIteration(firstIteration + k, observer));
        progress.update(k + 1);
    }
    progress.finish(static_cast<long long>(records.size()));
    return records;
}

Json iterationRecordsJson(const std::vector<IterationRecord>& records) {
    Json list = Json::array();
    for (const IterationRecord& record : records) {
        Json entry = Json::object();
        entry["iteration"] = record.iteration;
        entry["T_L"] = record.lightSeconds;
        entry["T_C"] = record.cameraSeconds;
        entry["T_M"] = record.mergeSeconds;
        entry["cpu_L"] = record.lightCpuSeconds;
        entry["cpu_C"] = record.cameraCpuSeconds;
        entry["cpu_M"] = record.mergeCpuSeconds;
        entry["wall"] = record.wallSeconds;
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

Json runParametersJson(const Arguments& args, const Scene& scene, const RenderSettings& settings,
                       double radius, int threads) {
    Json parameters = Json::object();
    for (const auto& [name, value] : args.allValues()) parameters["options"][name] = value;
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
    parameters["rounding"] = roundingName(settings.rounding);
    double targetSum = 0;
    for (double rays : settings.cameraRays) targetSum += rays;
    parameters["mean_camera_rays_target"] = targetSum / static_cast<double>(settings.cameraRays.size());
    return parameters;
}

int renderCommand(const std::vector<std::string>& argv) {
    Arguments args(
        "render",
        "bdpm render SCENE --out DIR [--iterations K] [--light-paths N] "
        "[--camera-paths N | --camera-map FILE.exr] [--radius F] [--bdd D] [--seed S] [--threads T] "
        "[--rounding paper|fractional|stochastic] [--time-pixels]",
        bdpmRenderOptions("16", "10000", "4"));
    if (!args.parseOrPrintHelp(argv)) return 0;
    args.requireSceneAndOut();
    const Scene scene = parseSceneFile(args.positional()[0]);
    const RenderSettings settings = renderSettingsFrom(args, scene);
    const int iterations = static_cast<int>(args.integer("iterations", 1));
    const int threads = threadCountFrom(args);
    const std::string outDir = args.text("out");
    prepareOutputFolder(outDir);

    // Render K iterations.
    const SceneGeometry geometry(scene);
    ThreadPool pool(threads);
    BdpmRenderer renderer(geometry, settings, pool);
    installInterruptHandler();
    const std::vector<IterationRecord> records = runIterations(renderer, 0, iterations, "render");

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
    addChannel(image, "mean", mean);
    addChannel(image, "variance", variance);
    addChannel(image, "mean_stderr", stderrOfMean);
    addChannel(image, "N_C", cameraRaysUsed);
    addChannel(image, "N_C_target", settings.cameraRays);
    addChannel(image, "iterations", iterationsCounted);
    for (int batch = 0; batch < kVarianceBatches; ++batch) {
        std::vector<double> batchVariance(pixelCount);
        for (int p = 0; p < pixelCount; ++p)
            batchVariance[p] = pixels.batchEstimate[static_cast<size_t>(batch) * pixelCount + p].variance();
        addChannel(image, "variance_batch" + std::to_string(batch), batchVariance);
    }
    if (settings.timePixels) {
        addChannel(image, "t_C", cameraTime);
        addChannel(image, "t_M", mergeTime);
    }

    // Summary.
    Json summary = Json::object();
    summary["command"] = "render";
    summary["parameters"] = runParametersJson(args, scene, settings, renderer.radius(), threads);
    summary["iterations_requested"] = iterations;
    summary["iterations_done"] = static_cast<uint64_t>(records.size());
    summary["interrupted"] = interrupted();
    summary["iterations"] = iterationRecordsJson(records);
    summary["mean_luminance"] = imageMean(mean);
    summary["mean_variance"] = imageMean(variance);
    summary["mean_camera_rays_used"] = imageMean(cameraRaysUsed);
    const std::vector<int> objectOfPixel = firstHitObjects(geometry);
    summary["region_mean_luminance"] = regionMeans(scene, objectOfPixel, mean);
    summary["region_mean_variance"] = regionMeans(scene, objectOfPixel, variance);
    addRegionLabels(image, summary, scene, objectOfPixel);
    writeRunOutputs(outDir, "render", image, "mean", summary);
    std::fprintf(stderr, "render: wrote %s/render.exr, render.png, render.json\n", outDir.c_str());
    return interrupted() ? 130 : 0;
}

int referenceCommand(const std::vector<std::string>& argv) {
    Arguments args("reference", "bdpm reference SCENE --out DIR [--samples N] [--seed S] [--threads T]",
                   {{"out", "", "output folder (required)"},
                    {"samples", "256", "paths per pixel"},
                    {"seed", "1", "random seed"},
                    {"threads", "0", "worker threads (0 = all cores)"}});
    if (!args.parseOrPrintHelp(argv)) return 0;
    args.requireSceneAndOut();
    const Scene scene = parseSceneFile(args.positional()[0]);
    const int samples = static_cast<int>(args.integer("samples", 1));
    const uint64_t seed = static_cast<uint64_t>(args.integer("seed", 0));
    const int threads = threadCountFrom(args);
    const std::string outDir = args.text("out");
    prepareOutputFolder(outDir);

    // Path-trace in passes so that progress and Ctrl-C are responsive.
    const SceneGeometry geometry(scene);
    ThreadPool pool(threads);
    PathTracer tracer(geometry, seed, pool);
    installInterruptHandler();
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
    addChannel(image, "mean", mean);
    addChannel(image, "variance", variance);
    addChannel(image, "mean_stderr", stderrOfMean);
    addChannel(image, "samples", sampleCount);
    Json summary = Json::object();
    summary["command"] = "reference";
    summary["scene"] = scene.sourcePath;
    summary["samples_requested"] = samples;
    summary["samples_done"] = tracer.samplesTaken();
    summary["seed"] = seed;
    summary["threads"] = threads;
    summary["rays"] = rays;
    summary["interrupted"] = interrupted();
    summary["mean_luminance"] = imageMean(mean);
    const std::vector<int> objectOfPixel = firstHitObjects(geometry);
    summary["region_mean_luminance"] = regionMeans(scene, objectOfPixel, mean);
    addRegionLabels(image, summary, scene, objectOfPixel);
    writeRunOutputs(outDir, "reference", image, "mean", summary);
    std::fprintf(stderr, "reference: wrote %s/reference.exr, reference.png, reference.json\n",
                 outDir.c_str());
    return interrupted() ? 130 : 0;
}

}  // namespace bdpm::cli
