#include <cmath>
#include <cstdio>
#include <iostream>

#include "ref/cli/commands.h"
#include "ref/cli/run_support.h"
#include "ref/core/error.h"
#include "ref/io/camera_map.h"
#include "ref/io/run_schema.h"
#include "ref/render/path_tracer.h"
#include "ref/render/render_outputs.h"
#include "ref/render/render_set_file.h"
#include "ref/scene/scene_parser.h"

namespace bdpm::cli {
namespace {

// Writes one member of a render set into dir: render.exr/.png/.json and checkpoints.exr.
void writeRenderFolder(const std::string& dir, const Scene& scene, const std::vector<int>& objectOfPixel,
                       const RenderSet& set, size_t m, int threads, const Json& options) {
    const BdpmRenderer& renderer = set.renderer(m);
    const RenderSettings& settings = set.member(m).settings;
    const PixelAccumulators& pixels = renderer.accumulators();
    ExrImage image = renderImage(scene, settings, pixels, set.iterationsDone(m), objectOfPixel);
    std::vector<double> mean(image.channels.at(schema::kMean).begin(), image.channels.at(schema::kMean).end());
    std::vector<double> variance(image.channels.at(schema::kVariance).begin(),
                                 image.channels.at(schema::kVariance).end());
    std::vector<double> raysUsed(image.channels.at(schema::kCameraPathsUsed).begin(),
                                 image.channels.at(schema::kCameraPathsUsed).end());
    Json summary = Json::object();
    summary["command"] = "render";
    summary["name"] = set.member(m).name;
    summary["parameters"] = renderParametersJson(scene, settings, renderer.radius(), threads);
    summary["parameters"]["options"] = options;
    summary["parameters"]["camera_map"] = set.member(m).cameraMap;
    summary["iterations_requested"] = set.member(m).iterations;
    summary["iterations_done"] = set.iterationsDone(m);
    summary["interrupted"] = interrupted();
    summary["iterations"] = iterationRecordsJson(set.records(m));
    summary["checkpoints"] = checkpointsJson(set.checkpoints(m));
    summary["mean_luminance"] = imageMean(mean);
    summary["mean_variance"] = imageMean(variance);
    summary["mean_camera_rays_used"] = imageMean(raysUsed);
    summary["region_mean_luminance"] = regionMeans(scene, objectOfPixel, mean);
    summary["region_mean_variance"] = regionMeans(scene, objectOfPixel, variance);
    addRegionLabels(image, summary, scene, objectOfPixel);
    writeExr(dir + "/" + schema::kCheckpointsExr, checkpointImage(scene, set.checkpoints(m)));
    writeRunOutputs(dir, "render", image, schema::kMean, summary);
}

// Renders the set with progress on stderr and Ctrl-C between rotations, then writes member m into folder(m).
int renderAndWrite(const Scene& scene, std::vector<RenderSetMember> members, int threads, const Json& options,
                   const std::string& label, const std::function<std::string(size_t)>& folder) {
    const SceneGeometry geometry(scene);
    ThreadPool pool(threads);
    RenderSet set(geometry, std::move(members), pool);
    installInterruptHandler();
    Progress progress(label, set.rotations());
    int rotationsDone = 0;
    set.run([] { return interrupted(); },
            [&](int done, int) {
                rotationsDone = done;
                progress.update(done);
            });
    progress.finish(rotationsDone);
    const std::vector<int> objectOfPixel = firstHitObjects(geometry);
    for (size_t m = 0; m < set.size(); ++m) {
        prepareOutputFolder(folder(m));
        writeRenderFolder(folder(m), scene, objectOfPixel, set, m, threads, options);
    }
    return interrupted() ? 130 : 0;
}

Json optionsJson(const Arguments& args) {
    Json options = Json::object();
    for (const auto& [name, value] : args.allValues()) options[name] = value;
    return options;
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
         "direct light at x_1..x_BDD: photons (first-generation photons) or shadow (a shadow ray)"},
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
    return bdpm::readCameraRayMap(path, scene.camera.width, scene.camera.height, CameraMapChannel::Real);
}

RenderSettings renderSettingsFrom(const Arguments& args) {
    RenderSettings settings;
    settings.lightPathCount = static_cast<uint32_t>(args.integer("light-paths", 1));
    settings.radiusFraction = args.positiveReal("radius");
    settings.diffuseDepth = static_cast<int>(args.integer("bdd", 0));
    settings.directLight = directLightFromName(args.text("direct"), "command line: --direct");
    settings.seed = static_cast<uint64_t>(args.integer("seed", 0));
    settings.rounding = roundingRuleFromName(args.text("rounding"), "command line: --rounding");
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

Json runParametersJson(const Arguments& args, const Scene& scene, const RenderSettings& settings,
                       double radius, int threads) {
    Json parameters = renderParametersJson(scene, settings, radius, threads);
    parameters["options"] = optionsJson(args);
    return parameters;
}

int renderCommand(const std::vector<std::string>& argv) {
    Arguments args(
        "render",
        "bdpm render SCENE --out DIR [--iterations K] [--light-paths N] "
        "[--camera-paths N | --camera-map FILE.exr] [--radius F] [--bdd D] [--direct photons|shadow] "
        "[--seed S] [--threads T] [--rounding paper|fractional|stochastic] [--time-pixels]",
        bdpmRenderOptions("16", "10000", "4"));
    if (!args.parseOrPrintHelp(argv)) return 0;
    args.requireSceneAndOut();
    const Scene scene = parseSceneFile(args.positional()[0]);
    const std::string outDir = args.text("out");
    prepareOutputFolder(outDir);
    const int iterations = static_cast<int>(args.integer("iterations", 1));
    const std::string map = args.given("camera-map") ? args.text("camera-map") : "";
    return renderAndWrite(scene, {{"render", renderSettingsFrom(args, scene), iterations, map}},
                          threadCountFrom(args), optionsJson(args), "render", [&](size_t) { return outDir; });
}

int renderSetCommand(const std::vector<std::string>& argv) {
    std::vector<OptionSpec> options = bdpmRenderOptions("16", "10000", "4");
    options.push_back({"set", "", "JSON file listing the members (required; see bdpm render-set --help)"});
    Arguments args("render-set",
                   "bdpm render-set SCENE --set FILE.json --out DIR [--iterations K] [render options]\n"
                   "  renders every member of FILE.json iteration by iteration in a fixed rotation, so that\n"
                   "  their times are comparable, into DIR/NAME/ (render.exr, render.json, checkpoints.exr).\n"
                   "  FILE.json: {\"members\": [{\"name\": N, \"light_paths\": L, \"camera_map\": EXR |\n"
                   "  \"camera_paths\": C, \"rounding\": R, \"seed\": S, \"iterations\": K,\n"
                   "  \"time_pixels\": B}, ...]}; missing fields take the options' values. A member with\n"
                   "  fewer iterations than the longest spreads them evenly over the rotations.",
                   options);
    if (!args.parseOrPrintHelp(argv)) return 0;
    args.requireSceneAndOut();
    args.require({"set"});
    const Scene scene = parseSceneFile(args.positional()[0]);
    std::vector<RenderSetMember> members =
        readRenderSetFile(args.text("set"), scene, renderSettingsFrom(args, scene),
                          static_cast<int>(args.integer("iterations", 1)),
                          args.given("camera-map") ? args.text("camera-map") : "");
    const std::string outDir = args.text("out");
    prepareOutputFolder(outDir);
    std::vector<std::string> names;
    for (const RenderSetMember& member : members) names.push_back(member.name);
    return renderAndWrite(scene, std::move(members), threadCountFrom(args), optionsJson(args), "render-set",
                          [&](size_t m) { return outDir + "/" + names[m]; });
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
