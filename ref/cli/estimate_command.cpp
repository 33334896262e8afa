// `bdpm estimate`, `bdpm merge`, `bdpm predict`: the per-pixel coefficients V, B, C and the noise they
// predict.
#include <algorithm>
#include <cstdio>
#include <sstream>

#include "ref/camera/first_hit_objects.h"
#include "ref/cli/commands.h"
#include "ref/cli/run_support.h"
#include "ref/core/error.h"
#include "ref/distributed/ranks.h"
#include "ref/io/camera_ray_map.h"
#include "ref/io/run_outputs.h"
#include "ref/io/run_schema.h"
#include "ref/optimiser/noise_prediction.h"
#include "ref/render/render_json.h"
#include "ref/scene/scene_parser.h"
#include "ref/statistics/coefficient_estimate.h"
#include "ref/statistics/estimate_run.h"

namespace bdpm::cli {

using namespace run_schema;

int estimateCommand(const std::vector<std::string>& argv) {
    std::vector<OptionSpec> options = bdpmRenderOptions("64", "10000", "8");
    options.push_back({"resume", "",
                       "continue the estimate in --out from its last checkpoint up to --iterations in all "
                       "(default: those it was started with); without one there, start afresh",
                       true});
    options.push_back(
        {"checkpoint-every", "30s",
         "save coeffs.state (and coeffs.exr, .json) every K iterations, every Ns seconds, or 0: "
         "only at the end"});
    Arguments args(
        "estimate",
        "bdpm estimate SCENE --out DIR [render options] [--resume] [--checkpoint-every K|Ns]   (uniform N_C "
        ">= 2 camera paths)",
        options);
    if (!args.parseOrPrintHelp(argv)) return 0;
    const Scene scene = sceneFrom(args);
    if (args.given("camera-map"))
        throw InputError("command line: bdpm estimate takes a uniform --camera-paths");
    const RenderSettings settings = renderSettingsFrom(args, scene);
    const long long cameraPaths = args.integer("camera-paths", 2);
    if (settings.lightPathCount < 2)
        throw InputError("command line: --light-paths must be >= 2 for the estimators");
    const CheckpointSchedule checkpoints =
        CheckpointSchedule::parse(args.text("checkpoint-every"), "--checkpoint-every");
    const bool resume = args.flag("resume");
    const Ranks& ranks = Ranks::world();
    // The iterations of the whole estimate: --iterations, or with --resume and without it those the saved
    // estimate was started with (rank 0 reads the folder; the other ranks learn them below).
    const long long saved =
        ranks.isRoot() && resume && !args.given("iterations") ? requestedIterationsOf(args.text("out")) : 0;
    long long requested = saved > 0 ? saved : args.integer("iterations", 1);
    const MemoryEstimate memory = estimateMemory(scene, settings, threadCountFrom(args), requested);
    checkMemoryFor(args, memory, "bdpm estimate");
    SceneRun run(args, scene);

    Json parameters = renderParametersJson(scene, settings, run.threads);
    parameters[key::kOptions] = optionsJson(args);
    parameters[key::kCameraPathCount] = cameraPaths;
    // Start afresh, or continue the saved estimate with the iterations that follow it (rank 0 holds it).
    const bool resumed = ranks.isRoot() && resume && hasSavedEstimate(run.outDir);
    if (ranks.isRoot() && resume && !resumed)
        std::fprintf(stderr, "estimate: no %s in %s to resume, starting afresh\n", file::kCoeffsState,
                     run.outDir.c_str());
    SavedEstimate estimate = resumed
                                 ? estimateToResume(run.outDir, parameters)
                                 : SavedEstimate{VarianceAccumulator(scene.camera.width, scene.camera.height,
                                                                     settings.lightPathCount, cameraPaths),
                                                 parameters, Json::array()};
    EstimatePlan plan;
    plan.checkpoints = checkpoints;
    std::istringstream agreed(ranks.broadcast(std::to_string(requested) + " " +
                                              std::to_string(estimate.accumulator.iterationCount())));
    agreed >> plan.requested >> plan.firstIteration;
    requested = plan.requested;
    if (resumed)
        std::fprintf(stderr, "estimate: resuming %s after %lld of %lld iterations\n", run.outDir.c_str(),
                     plan.firstIteration, plan.requested);
    if (ranks.isRoot() && ranks.size() > 1)
        std::fprintf(stderr, "estimate: %d MPI ranks, iteration i on rank i mod %d\n", ranks.size(),
                     ranks.size());

    const std::vector<int> objectOfPixel = firstHitObjects(run.geometry);
    BdpmRenderer renderer(run.geometry, settings, run.pool);
    ProgressMonitor progress;
    QuietMonitor quiet;
    runEstimate(
        renderer, run.threads, estimate, plan, ranks.isRoot() ? static_cast<RunMonitor&>(progress) : quiet,
        ranks, [&](const SavedEstimate& sums, bool final, bool stopped) {
            CoefficientOutputs outputs =
                coefficientOutputs(sums.accumulator, scene.objectNames(), objectOfPixel, parameters,
                                   sums.iterationRecords, requested, stopped);
            outputs.summary[key::kMemory] = memoryEstimateJson(memory);
            outputs.summary[key::kRanks] = std::max<long long>(sums.ranks, ranks.size());
            writeCoefficientOutputs(run.outDir, sums.accumulator, outputs);
            if (final)
                std::fprintf(stderr, "estimate: %lld iterations in %s/%s, %s, %s\n",
                             static_cast<long long>(sums.accumulator.iterationCount()), run.outDir.c_str(),
                             file::kCoeffsExr, file::kCoeffsJson, file::kCoeffsState);
        });
    return exitStatus();
}

int mergeCommand(const std::vector<std::string>& argv) {
    Arguments args("merge", "bdpm merge DIR1 DIR2 [DIR...] --out DIR   (estimates with different seeds)",
                   {{"out", "", "output folder (required)"}});
    if (!args.parseOrPrintHelp(argv)) return 0;
    if (args.positional().size() < 2)
        throw InputError("command line: bdpm merge needs at least two estimate folders");
    args.require({"out"});
    const SavedEstimate merged = mergeEstimates(args.positional());
    const Scene scene = parseSceneFile(merged.parameters.at(key::kScene).string());
    const SceneGeometry geometry(scene);
    const std::string outDir = args.text("out");
    prepareOutputFolder(outDir);
    CoefficientOutputs outputs = coefficientOutputs(
        merged.accumulator, scene.objectNames(), firstHitObjects(geometry), merged.parameters,
        merged.iterationRecords, merged.accumulator.iterationCount(), false);
    outputs.summary[key::kMemory] = Json::object();  // no estimate: only the peak
    outputs.summary[key::kRanks] = merged.ranks;
    writeCoefficientOutputs(outDir, merged.accumulator, outputs);
    std::fprintf(stderr, "merge: %lld iterations in %s/%s\n",
                 static_cast<long long>(merged.accumulator.iterationCount()), outDir.c_str(),
                 file::kCoeffsExr);
    return 0;
}

int predictCommand(const std::vector<std::string>& argv) {
    Arguments args(
        "predict",
        "bdpm predict --coeffs FILE --out DIR --light-paths N (--camera-paths N | --camera-map FILE)",
        {{"coeffs", "", "coeffs.exr written by bdpm estimate (required)"},
         {"out", "", "output folder (required)"},
         {"light-paths", "", "N_L (required)"},
         {"camera-paths", "", "uniform N_C"},
         {"camera-map", "", "EXR with N_C(p) (see --camera-map-channel)"},
         {"camera-map-channel", channel::kCameraPaths,
          "channel of --camera-map: N_C is render.exr's camera paths actually used per iteration"}});
    if (!args.parseOrPrintHelp(argv)) return 0;
    args.require({"coeffs", "out", "light-paths"});
    if (args.given("camera-paths") == args.given("camera-map"))
        throw InputError("command line: bdpm predict needs exactly one of --camera-paths and --camera-map");
    const std::string coeffsPath = args.text("coeffs");
    const ExrImage coeffs = readExr(coeffsPath);
    const double lightPaths = static_cast<double>(args.integer("light-paths", 1));
    const std::vector<double> cameraRays =
        args.given("camera-map") ? readCameraRayMap(args.text("camera-map"), args.text("camera-map-channel"),
                                                    coeffs.width, coeffs.height)
                                 : std::vector<double>(static_cast<size_t>(coeffs.width) * coeffs.height,
                                                       static_cast<double>(args.integer("camera-paths", 1)));
    const auto coefficient = [&](const char* name) {
        const std::vector<float>& values = coeffs.channel(name, coeffsPath);
        return std::vector<double>(values.begin(), values.end());
    };
    const PredictedVariance predicted = predictVariance(coefficient(channel::kV), coefficient(channel::kB),
                                                        coefficient(channel::kC), lightPaths, cameraRays);
    const std::string outDir = args.text("out");
    prepareOutputFolder(outDir);

    ExrImage image;
    image.width = coeffs.width;
    image.height = coeffs.height;
    image.attributes = coeffs.attributes;
    addChannel(image, channel::kVarianceExact, predicted.exact);
    addChannel(image, channel::kVariancePaper, predicted.paper);
    addChannel(image, channel::kVariancePaperExactA, predicted.paperWithExactCross);
    addChannel(image, channel::kVarianceNoLightTerm, predicted.noLightTerm);
    addChannel(image, channel::kCameraPaths, cameraRays);
    image.channels[channel::kObjectId] = coeffs.channel(channel::kObjectId, coeffsPath);
    Json summary = Json::object();
    summary[key::kCommand] = "predict";
    summary[key::kCoeffs] = coeffsPath;
    summary[key::kLightPaths] = lightPaths;
    summary[key::kMeanD] = imageMean(predicted.exact);
    summary[key::kMeanDPaper] = imageMean(predicted.paper);
    summary[key::kMeanD4] = imageMean(predicted.noLightTerm);
    writeExr(outDir + "/" + file::kPredictedExr, image);
    writeFileAtomic(outDir + "/" + file::kPredictedJson, summary.dump() + "\n");
    std::fprintf(stderr, "predict: wrote %s/%s\n", outDir.c_str(), file::kPredictedExr);
    return 0;
}

}  // namespace bdpm::cli
