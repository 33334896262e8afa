// `bdpm timing` and `bdpm optimize`: the time sums of the paper's section 5, then the optimal rays.
#include <cstdio>

#include "ref/cli/commands.h"
#include "ref/cli/run_support.h"
#include "ref/core/error.h"
#include "ref/distributed/ranks.h"
#include "ref/io/coefficient_maps.h"
#include "ref/io/objective_json.h"
#include "ref/io/optimal_rays_json.h"
#include "ref/io/run_outputs.h"
#include "ref/io/run_schema.h"
#include "ref/io/timing_maps.h"
#include "ref/io/timing_sums_json.h"
#include "ref/optimiser/objectives.h"
#include "ref/optimiser/optimiser.h"
#include "ref/optimiser/ray_rounding.h"
#include "ref/render/timing_runs.h"

namespace bdpm::cli {

using namespace run_schema;

int timingCommand(const std::vector<std::string>& argv) {
    std::vector<OptionSpec> options = bdpmRenderOptions("4", "10000", "");
    options.push_back({"coeffs", "", "coeffs.exr written by bdpm estimate (required)"});
    options.push_back({"mean-rays", "10", "mean camera rays per pixel of the auxiliary runs"});
    options.push_back({"a-definition", "paper", "A of (D'): paper = V, exact = V - B - C"});
    options.push_back(
        {"smooth", "0",
         "half-width of a box filter within objects applied to A, B, C before use (0 = per pixel, "
         "as the paper); bdpm optimize takes the same from timing.json"});
    options.push_back({"smooth-tolerance", "0",
                       "with --smooth: average only neighbours within this many combined standard errors "
                       "of the pixel (0 = plain box filter)"});
    options.push_back(
        {"light-paths-low", "",
         "N_L of a second pair of runs that separates the per-query merge cost; default a tenth of "
         "--light-paths, 0 = the paper's single pair of runs"});
    Arguments args("timing",
                   "bdpm timing SCENE --coeffs FILE --out DIR [--iterations K] [--light-paths N] "
                   "[--light-paths-low N] [--smooth R [--smooth-tolerance K]]",
                   options);
    if (!args.parseOrPrintHelp(argv)) return 0;
    const Scene scene = sceneFrom(args);
    args.require({"coeffs"});
    SmoothingSettings smoothing;
    smoothing.radius = static_cast<int>(args.integer("smooth", 0));
    smoothing.errorTolerance = args.real("smooth-tolerance");
    if (smoothing.errorTolerance < 0)
        throw InputError("command line: --smooth-tolerance '" + args.text("smooth-tolerance") +
                         "': must be >= 0");
    const std::string aDefinition = args.text("a-definition");
    if (aDefinition != "paper" && aDefinition != "exact")
        throw InputError("command line: --a-definition '" + aDefinition + "': expected paper or exact");
    const std::string coeffsPath = args.text("coeffs");
    const ExrImage coeffs = readExr(coeffsPath);
    coeffs.requireSize(scene.camera.width, scene.camera.height, "the scene", coeffsPath);
    const CoefficientMaps maps = coefficientMaps(coeffs, aDefinition, smoothing, coeffsPath);
    TimingRunSettings settings;
    settings.base = renderSettingsFrom(args);
    settings.iterations = static_cast<int>(args.integer("iterations", 1));
    settings.meanCameraRays = args.positiveReal("mean-rays");
    const long long lowLightPaths = args.given("light-paths-low") ? args.integer("light-paths-low", 0)
                                                                  : settings.base.lightPathCount / 10;
    if (lowLightPaths >= settings.base.lightPathCount)
        throw InputError("command line: --light-paths-low '" + std::to_string(lowLightPaths) +
                         "' must be below --light-paths");
    settings.lowLightPaths = static_cast<uint32_t>(lowLightPaths);
    const MemoryEstimate memory = timingMemory(scene, timingRunSettings(maps.A, maps.B, settings),
                                               threadCountFrom(args), settings.iterations);
    checkMemoryFor(args, memory, "bdpm timing");
    SceneRun run(args, scene);
    // Under mpirun every rank measures its own machine into DIR/rank<r>, with progress from rank 0.
    const Ranks& ranks = Ranks::world();
    const bool perRank = ranks.size() > 1;
    const std::string outDir = perRank ? run.outDir + "/" + file::rankFolder(ranks.rank()) : run.outDir;
    if (perRank) prepareOutputFolder(outDir);

    ProgressMonitor progress;
    QuietMonitor quiet;
    const TimingMeasurement measurement =
        measureTimingSums(run.geometry, run.pool, maps.A, maps.B, settings,
                          ranks.isRoot() ? static_cast<RunMonitor&>(progress) : quiet);

    ExrImage image;
    image.width = scene.camera.width;
    image.height = scene.camera.height;
    addChannel(image, channel::kCameraTime, measurement.pixelTimes.cameraTime);
    addChannel(image, channel::kMergeTime, measurement.pixelTimes.mergeTime);
    addChannel(image, channel::kCameraPathsA, measurement.cameraPathsA);
    addChannel(image, channel::kCameraPathsB, measurement.cameraPathsB);
    image.channels[channel::kObjectId] = coeffs.channel(channel::kObjectId, coeffsPath);
    Json summary = timingMeasurementJson(measurement, settings);
    summary[key::kCommand] = "timing";
    summary[key::kCoeffs] = coeffsPath;
    summary[key::kScene] = scene.sourcePath;
    summary[key::kADefinition] = aDefinition;
    addSmoothing(summary, smoothing);
    summary[key::kMemory] = memoryEstimateJson(memory);
    if (perRank) summary[key::kMeasuredOn] = measuredOnJson(ranks);
    writeExr(outDir + "/" + file::kTimingExr, image);
    writeSummary(outDir + "/" + file::kTimingJson, summary);
    const auto print = [](const std::string& who, const TimingSums& sums) {
        std::fprintf(
            stderr,
            "timing%s: t_L %.3g s, hat(A t_C) %.3g, hat(A t_M) %.3g, hat(B t_C) %.3g, hat(B t_M) %.3g\n",
            who.c_str(), sums.tL, sums.hatAtC, sums.hatAtM, sums.hatBtC, sums.hatBtM);
    };
    if (!perRank) {
        print("", measurement.sums);
        return 0;
    }
    // Rank 0 lists every rank's measurement, each of its own machine.
    const std::optional<Json> index = timingRanksJson(summary, ranks);
    if (!index) return 0;
    writeSummary(run.outDir + "/" + file::kTimingRanksJson, *index);
    for (const Json& entry : index->at(key::kPerRank).items())
        print(" (measured per rank: rank " + std::to_string(entry.at(key::kRank).integer()) + " on " +
                  entry.at(key::kHost).string() + ", " + run.outDir + "/" + entry.at(key::kFolder).string() +
                  ")",
              timingSumsFromJson(entry, file::kTimingRanksJson));
    std::fprintf(stderr,
                 "timing: wrote %s/%s; each rank's times belong to its machine (paper_notes.md section 7)\n",
                 run.outDir.c_str(), file::kTimingRanksJson);
    return 0;
}

int optimiseCommand(const std::vector<std::string>& argv) {
    Arguments args(
        "optimize",
        "bdpm optimize --coeffs FILE --timing FILE --eps E [--nc-min 5 --nc-max 50] [--exact] "
        "[--objective homogeneous|rms|relative] --out DIR",
        {{"coeffs", "", "coeffs.exr written by bdpm estimate (required)"},
         {"timing", "", "timing.json written by bdpm timing (required)"},
         {"eps", "0.1", "accepted excess of the noise over its limit sigma_inf: (1 + eps) sigma_inf"},
         {"nc-min", "5", "lower bound of the mean camera rays n_C"},
         {"nc-max", "50", "upper bound of the mean camera rays n_C"},
         {"exact", "", "keep the light term C in (5) (the exact variant, paper_notes.md section 2.4)", true},
         {"objective", "homogeneous",
          "homogeneous (the paper: worst pixel), rms (mean variance) or relative (worst D/I^2)"},
         {"timing-maps", "", "timing.exr written by bdpm timing (default: beside --timing)"},
         {"relative-floor", "0.01", "relative measures divide by max(I, this fraction of the mean I)^2"},
         {"seed", "1", "seed of the fractional allocation shown in N_C_fractional"},
         {"out", "", "output folder (required)"}});
    if (!args.parseOrPrintHelp(argv)) return 0;
    args.require({"coeffs", "timing", "out"});
    const std::string coeffsPath = args.text("coeffs"), timingPath = args.text("timing");
    const Json timing = readJsonFile(timingPath);
    const ExrImage coeffs = readExr(coeffsPath);
    const SmoothingSettings smoothing = smoothingFromJson(timing, timingPath);
    std::string aDefinition;
    try {
        aDefinition = timing.at(key::kADefinition).string();
    } catch (const std::runtime_error& error) {
        throw InputError(timingPath, 0, error.what());
    }
    const CoefficientMaps maps = coefficientMaps(coeffs, aDefinition, smoothing, coeffsPath);
    // Abar and Bbar are taken again from the clamped maps by optimise().
    const TimingSums sums = timingSumsFromJson(timing, timingPath);
    const double eps = args.real("eps");
    const double ncMin = args.positiveReal("nc-min"), ncMax = args.positiveReal("nc-max");
    const uint64_t seed = static_cast<uint64_t>(args.integer("seed", 0));
    const std::string timingMapsPath =
        args.given("timing-maps") ? args.text("timing-maps") : timingMapsBeside(timingPath);
    const ObjectiveInputs inputs{
        maps.A,
        maps.B,
        maps.C,
        smoothedCoefficient(coeffs, channel::kMean, smoothing, coeffsPath),
        sums,
        objectivePixelTimes(timingMapsPath, timing, timingPath, coeffs, coeffsPath, maps.A, maps.B, sums)};
    ObjectiveSettings settings;
    settings.objective = parseObjective(args.text("objective"));
    settings.eps = eps;
    settings.ncMin = ncMin;
    settings.ncMax = ncMax;
    settings.keepLightTerm = args.flag("exact");
    settings.relativeFloor = args.positiveReal("relative-floor");
    const ObjectiveRays chosen = optimiseForObjective(inputs, settings);
    const OptimalRays& rays = chosen.rays;
    const std::string outDir = args.text("out");
    prepareOutputFolder(outDir);

    // The map: real values and the integers of both rounding rules.
    const std::vector<double> paperRays = roundCameraRayMap(RoundingRule::Paper, rays.cameraRayMap, seed, 0);
    ExrImage image;
    image.width = coeffs.width;
    image.height = coeffs.height;
    image.attributes = coeffs.attributes;
    addChannel(image, channel::kCameraRaysReal, rays.cameraRayMap);
    addChannel(image, channel::kCameraRaysPaper, paperRays);
    addChannel(image, channel::kCameraRaysFractional,
               roundCameraRayMap(RoundingRule::Fractional, rays.cameraRayMap, seed, 0));
    image.channels[channel::kObjectId] = coeffs.channel(channel::kObjectId, coeffsPath);
    Json summary = Json::object();
    summary[key::kCommand] = "optimize";
    summary[key::kCoeffs] = coeffsPath;
    summary[key::kTiming] = timingPath;
    summary[key::kTimingMaps] = timingMapsPath;
    addObjectivePredictions(summary, chosen, settings);
    summary[key::kEps] = eps;
    summary[key::kCameraRaysMin] = ncMin;
    summary[key::kCameraRaysMax] = ncMax;
    summary[key::kADefinition] = aDefinition;
    addSmoothing(summary, smoothing);
    addOptimalRays(summary, rays, paperRays);
    writeExr(outDir + "/" + file::kOptimalExr, image);
    writeFileAtomic(outDir + "/" + file::kOptimalJson, summary.dump() + "\n");
    std::printf(
        "optimal rays: N_L = %llu, n_C = %.3f (mean after paper rounding %.3f); predicted sigma = %.4g, "
        "tau = %.4g s; sigma_inf = %.4g\n",
        static_cast<unsigned long long>(rays.lightPathCount), rays.meanCameraRays, imageMean(paperRays),
        rays.sigmaPredicted, rays.iterationTimePredicted, rays.sigmaInf);
    std::printf(
        "objective %s, predicted for the real map: worst sigma %.4g, mean sigma %.4g, worst relative %.4g, "
        "mean relative %.4g\n",
        objectiveName(chosen.objective), chosen.real.worstSigma, chosen.real.meanSigma,
        chosen.real.worstRelativeSigma, chosen.real.meanRelativeSigma);
    return 0;
}

}  // namespace bdpm::cli
