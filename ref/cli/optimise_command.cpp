// `bdpm timing` and `bdpm optimize`: the time sums of the paper's section 5, then the optimal rays.
#include <cmath>
#include <cstdio>
#include <iostream>

#include "ref/cli/commands.h"
#include "ref/cli/run_support.h"
#include "ref/core/error.h"
#include "ref/io/coefficient_maps.h"
#include "ref/io/objective_json.h"
#include "ref/io/timing_maps.h"
#include "ref/io/timing_sums_json.h"
#include "ref/optimiser/objectives.h"
#include "ref/optimiser/optimiser.h"
#include "ref/optimiser/ray_rounding.h"
#include "ref/scene/scene_parser.h"

namespace bdpm::cli {
namespace {

// The coefficient maps that the optimiser uses, with negative estimates clamped to 0.
struct CoefficientMaps {
    std::vector<double> A, B, C;
    double Abar = 0, Bbar = 0;
};

// A is the paper's A: V by default [METHOD.md section 3, reading], or V - B - C (exact) on request; each map
// smoothed as `smoothing` says (smoothedCoefficient).
CoefficientMaps readCoefficientMaps(const std::string& path, const std::string& aDefinition,
                                    int expectedWidth, int expectedHeight,
                                    const SmoothingSettings& smoothing) {
    const ExrImage coeffs = readExr(path);
    if (expectedWidth > 0 && (coeffs.width != expectedWidth || coeffs.height != expectedHeight))
        throw InputError(path, 0,
                         "coefficients are " + std::to_string(coeffs.width) + "x" +
                             std::to_string(coeffs.height) + " but the scene renders " +
                             std::to_string(expectedWidth) + "x" + std::to_string(expectedHeight));
    if (aDefinition != "paper" && aDefinition != "exact")
        throw InputError("command line: --a-definition '" + aDefinition + "': expected paper or exact");
    CoefficientMaps maps;
    maps.A = smoothedCoefficient(coeffs, aDefinition == "paper" ? "V" : "A_exact", smoothing, path);
    maps.B = smoothedCoefficient(coeffs, "B", smoothing, path);
    maps.C = smoothedCoefficient(coeffs, "C", smoothing, path);
    return maps;
}

double clampedMean(const std::vector<double>& values) {
    double sum = 0;
    for (double value : values) sum += std::max(0.0, value);
    return values.empty() ? 0.0 : sum / static_cast<double>(values.size());
}

struct TimingRunResult {
    TimingRun run;
    RunningStats cameraTimeSum, mergeTimeSum;  // the recovered hat sums per iteration, for their spread
    std::vector<double> cameraSeconds, mergeSeconds, cameraPaths;
    double meanCameraRays = 0;
};

// One auxiliary run of section 7: N_C(p) = k X(p), stochastically rounded, a few iterations.
TimingRunResult timingRun(const SceneGeometry& geometry, const RenderSettings& base,
                          const std::vector<double>& X, double meanRays, int iterations, ThreadPool& pool,
                          const std::string& label) {
    TimingRunResult result;
    const double Xbar = clampedMean(X);
    result.run.rayScale = Xbar > 0 ? meanRays / Xbar : 0.0;
    if (!(result.run.rayScale > 0)) throw InputError(label + ": the coefficient map is zero everywhere");
    RenderSettings settings = base;
    settings.rounding = RoundingRule::Stochastic;
    settings.timePixels = true;
    settings.cameraRays.resize(X.size());
    for (size_t p = 0; p < X.size(); ++p) settings.cameraRays[p] = result.run.rayScale * std::max(0.0, X[p]);
    result.meanCameraRays = meanRays;
    BdpmRenderer renderer(geometry, settings, pool);
    const std::vector<IterationRecord> records = runIterations(renderer, 0, iterations, label);
    if (records.empty()) throw InputError(label + ": interrupted before the first iteration");
    for (const IterationRecord& record : records) {
        result.run.cameraTime += record.cameraSeconds;
        result.run.mergeTime += record.mergeSeconds;
        result.run.lightTime += record.lightSeconds;
        result.cameraTimeSum.add(cameraTimeSumFromRun(record.cameraSeconds, result.run.rayScale, 1));
        result.mergeTimeSum.add(
            mergeTimeSumFromRun(record.mergeSeconds, result.run.rayScale, settings.lightPathCount, 1));
    }
    result.run.lightPathCount = settings.lightPathCount;
    result.run.iterationCount = static_cast<double>(records.size());
    const PixelAccumulators& pixels = renderer.accumulators();
    result.cameraSeconds = pixels.cameraSeconds;
    result.mergeSeconds = pixels.mergeSeconds;
    result.cameraPaths.assign(pixels.cameraPathCount.begin(), pixels.cameraPathCount.end());
    return result;
}

Json spreadJson(const RunningStats& stats) {
    Json spread = Json::object();
    spread["mean"] = stats.mean();
    spread["stddev"] = std::sqrt(stats.variance());
    spread["iterations"] = stats.count();
    return spread;
}

}  // namespace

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
                   "[--light-paths-low N]",
                   options);
    if (!args.parseOrPrintHelp(argv)) return 0;
    args.requireSceneAndOut();
    args.require({"coeffs"});
    const Scene scene = parseSceneFile(args.positional()[0]);
    SmoothingSettings smoothing;
    smoothing.radius = static_cast<int>(args.integer("smooth", 0));
    smoothing.errorTolerance = args.real("smooth-tolerance");
    if (smoothing.errorTolerance < 0)
        throw InputError("command line: --smooth-tolerance '" + args.text("smooth-tolerance") +
                         "': must be >= 0");
    const CoefficientMaps maps = readCoefficientMaps(args.text("coeffs"), args.text("a-definition"),
                                                     scene.camera.width, scene.camera.height, smoothing);
    const RenderSettings base = renderSettingsFrom(args);
    const int iterations = static_cast<int>(args.integer("iterations", 1));
    const double meanRays = args.positiveReal("mean-rays");
    const long long lowLightPaths =
        args.given("light-paths-low") ? args.integer("light-paths-low", 0) : base.lightPathCount / 10;
    if (lowLightPaths >= base.lightPathCount)
        throw InputError("command line: --light-paths-low '" + std::to_string(lowLightPaths) +
                         "' must be below --light-paths");
    const int threads = threadCountFrom(args);
    const std::string outDir = args.text("out");
    prepareOutputFolder(outDir);

    // The A-run and the B-run of section 7.
    const SceneGeometry geometry(scene);
    ThreadPool pool(threads);
    installInterruptHandler();
    const TimingRunResult runA =
        timingRun(geometry, base, maps.A, meanRays, iterations, pool, "timing A-run");
    const TimingRunResult runB =
        timingRun(geometry, base, maps.B, meanRays, iterations, pool, "timing B-run");
    const TimingSums paperSums =
        recoverTimingSums(runA.run, runB.run, clampedMean(maps.A), clampedMean(maps.B));

    // The same runs at a lower N_L separate the per-query cost from the per-pair merge cost.
    TimingSums sums = paperSums;
    double queryTimeA = 0, queryTimeB = 0;
    // Per pixel, the low-N_L runs pooled: camera seconds, merge seconds, camera paths.
    const int pixelCount = scene.pixelCount();
    std::vector<double> lowCamera(pixelCount, 0.0), lowMerge(pixelCount, 0.0), lowPaths(pixelCount, 0.0);
    if (lowLightPaths > 0) {
        RenderSettings low = base;
        low.lightPathCount = static_cast<uint32_t>(lowLightPaths);
        const TimingRunResult runALow =
            timingRun(geometry, low, maps.A, meanRays, iterations, pool, "timing A-run, low N_L");
        const TimingRunResult runBLow =
            timingRun(geometry, low, maps.B, meanRays, iterations, pool, "timing B-run, low N_L");
        sums = recoverTimingSumsTwoLevels(runA.run, runALow.run, runB.run, runBLow.run, clampedMean(maps.A),
                                          clampedMean(maps.B));
        queryTimeA = splitQueryCost(runA.run, runALow.run).queryTimeSum;
        queryTimeB = splitQueryCost(runB.run, runBLow.run).queryTimeSum;
        for (int p = 0; p < pixelCount; ++p) {
            lowCamera[p] = runALow.cameraSeconds[p] + runBLow.cameraSeconds[p];
            lowMerge[p] = runALow.mergeSeconds[p] + runBLow.mergeSeconds[p];
            lowPaths[p] = runALow.cameraPaths[p] + runBLow.cameraPaths[p];
        }
    }

    // The cross-check: per-pixel t_C(p), t_M(p) from the A- and B-runs pooled, and the sums they give, to
    // compare with the sums above. With the low-N_L runs, each pixel's merge time per camera path is split as
    // the sums are [Eq. (2), Sec. 5, extension]: the slope in N_L is t_M(p), the per-query intercept joins
    // t_C(p). Unclamped: single pixels are noisy and may come out negative, their sums are not biased.
    std::vector<double> cameraTime(pixelCount, 0.0), mergeTime(pixelCount, 0.0);
    double directAtC = 0, directAtM = 0, directBtC = 0, directBtM = 0;
    const double highLightPaths = static_cast<double>(base.lightPathCount);
    for (int p = 0; p < pixelCount; ++p) {
        const double paths = runA.cameraPaths[p] + runB.cameraPaths[p];
        if (paths == 0) continue;
        const double mergePerPath = (runA.mergeSeconds[p] + runB.mergeSeconds[p]) / paths;
        cameraTime[p] = (runA.cameraSeconds[p] + runB.cameraSeconds[p]) / paths;
        mergeTime[p] = mergePerPath / highLightPaths;
        if (lowPaths[p] > 0) {
            const double lowMergePerPath = lowMerge[p] / lowPaths[p];
            mergeTime[p] = (mergePerPath - lowMergePerPath) / (highLightPaths - double(lowLightPaths));
            cameraTime[p] =
                (runA.cameraSeconds[p] + runB.cameraSeconds[p] + lowCamera[p]) / (paths + lowPaths[p]) +
                (mergePerPath - highLightPaths * mergeTime[p]);
        }
        directAtC += std::max(0.0, maps.A[p]) * cameraTime[p];
        directAtM += std::max(0.0, maps.A[p]) * mergeTime[p];
        directBtC += std::max(0.0, maps.B[p]) * cameraTime[p];
        directBtM += std::max(0.0, maps.B[p]) * mergeTime[p];
    }
    ExrImage image;
    image.width = scene.camera.width;
    image.height = scene.camera.height;
    addChannel(image, "t_C", cameraTime);
    addChannel(image, "t_M", mergeTime);
    addChannel(image, "N_C_A", runA.cameraPaths);
    addChannel(image, "N_C_B", runB.cameraPaths);

    Json summary = Json::object();
    summary["command"] = "timing";
    summary["coeffs"] = args.text("coeffs");
    summary["scene"] = scene.sourcePath;
    summary["a_definition"] = args.text("a-definition");
    addSmoothing(summary, smoothing);
    summary["light_paths"] = static_cast<uint64_t>(base.lightPathCount);
    summary["iterations_per_run"] = iterations;
    summary["k_A"] = runA.run.rayScale;
    summary["k_B"] = runB.run.rayScale;
    addTimingSums(summary, sums);
    summary["light_paths_low"] = static_cast<int64_t>(lowLightPaths);
    summary["query_time"]["hat_A_q"] = queryTimeA;
    summary["query_time"]["hat_B_q"] = queryTimeB;
    addTimingSums(summary["paper_single_level"], paperSums);
    summary["spread"]["hat_A_tC"] = spreadJson(runA.cameraTimeSum);
    summary["spread"]["hat_A_tM"] = spreadJson(runA.mergeTimeSum);
    summary["spread"]["hat_B_tC"] = spreadJson(runB.cameraTimeSum);
    summary["spread"]["hat_B_tM"] = spreadJson(runB.mergeTimeSum);
    summary["direct"]["hat_A_tC"] = directAtC;
    summary["direct"]["hat_A_tM"] = directAtM;
    summary["direct"]["hat_B_tC"] = directBtC;
    summary["direct"]["hat_B_tM"] = directBtM;
    summary["direct"]["ratio_hat_A_tC"] = directAtC / sums.hatAtC;
    summary["direct"]["ratio_hat_A_tM"] = directAtM / sums.hatAtM;
    summary["direct"]["ratio_hat_B_tC"] = directBtC / sums.hatBtC;
    summary["direct"]["ratio_hat_B_tM"] = directBtM / sums.hatBtM;
    writeExr(outDir + "/timing.exr", image);
    writeFileAtomic(outDir + "/timing.json", summary.dump() + "\n");
    std::fprintf(stderr,
                 "timing: t_L %.3g s, hat(A t_C) %.3g, hat(A t_M) %.3g, hat(B t_C) %.3g, hat(B t_M) %.3g\n",
                 sums.tL, sums.hatAtC, sums.hatAtM, sums.hatBtC, sums.hatBtM);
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
         {"exact", "", "keep the light term C in (5) (METHOD.md section 5, exact variant)", true},
         {"objective", "homogeneous",
          "homogeneous (the paper: worst pixel), rms (mean variance) or relative (worst D/I^2)"},
         {"timing-maps", "", "timing.exr written by bdpm timing (default: beside --timing)"},
         {"relative-floor", "0.01", "relative measures divide by max(I, this fraction of the mean I)^2"},
         {"seed", "1", "seed of the fractional allocation shown in N_C_fractional"},
         {"out", "", "output folder (required)"}});
    if (!args.parseOrPrintHelp(argv)) return 0;
    args.require({"coeffs", "timing", "out"});
    const std::string timingPath = args.text("timing");
    const Json timing = readJsonFile(timingPath);
    const SmoothingSettings smoothing = smoothingFromJson(timing, timingPath);
    const CoefficientMaps maps =
        readCoefficientMaps(args.text("coeffs"), timing.at("a_definition").string(), 0, 0, smoothing);
    // Abar and Bbar are taken again from the clamped maps by optimise().
    const TimingSums sums = timingSumsFromJson(timing, timingPath);
    const double eps = args.real("eps");
    const double ncMin = args.positiveReal("nc-min"), ncMax = args.positiveReal("nc-max");
    const std::string outDir = args.text("out");
    prepareOutputFolder(outDir);
    const ExrImage coeffs = readExr(args.text("coeffs"));
    const std::string timingMapsPath =
        args.given("timing-maps") ? args.text("timing-maps") : timingMapsBeside(timingPath);
    const ObjectiveInputs inputs{maps.A,
                                 maps.B,
                                 maps.C,
                                 smoothedCoefficient(coeffs, "mean", smoothing, args.text("coeffs")),
                                 sums,
                                 objectivePixelTimes(timingMapsPath, timing, timingPath, coeffs,
                                                     args.text("coeffs"), maps.A, maps.B, sums)};
    ObjectiveSettings settings;
    settings.objective = parseObjective(args.text("objective"));
    settings.eps = eps;
    settings.ncMin = ncMin;
    settings.ncMax = ncMax;
    settings.keepLightTerm = args.flag("exact");
    settings.relativeFloor = args.positiveReal("relative-floor");
    const ObjectiveRays chosen = optimiseForObjective(inputs, settings);
    const OptimalRays& rays = chosen.rays;

    // The map: real values and the integers of both rounding rules.
    const uint64_t seed = static_cast<uint64_t>(args.integer("seed", 0));
    std::vector<double> paperRays(rays.cameraRayMap.size()), fractionalRays(rays.cameraRayMap.size());
    for (size_t p = 0; p < rays.cameraRayMap.size(); ++p) {
        paperRays[p] = paperRound(rays.cameraRayMap[p]);
        fractionalRays[p] = fractionalAllocation(rays.cameraRayMap[p], seed, 0, p);
    }
    ExrImage image;
    image.width = coeffs.width;
    image.height = coeffs.height;
    addChannel(image, "N_C_real", rays.cameraRayMap);
    addChannel(image, "N_C_paper", paperRays);
    addChannel(image, "N_C_fractional", fractionalRays);
    if (coeffs.has("object_id")) image.channels["object_id"] = coeffs.channels.at("object_id");
    image.attributes = coeffs.attributes;

    Json summary = Json::object();
    summary["command"] = "optimize";
    summary["coeffs"] = args.text("coeffs");
    summary["timing"] = timingPath;
    summary["timing_maps"] = timingMapsPath;
    addObjectivePredictions(summary, chosen, settings);
    summary["eps"] = eps;
    summary["nc_min"] = ncMin;
    summary["nc_max"] = ncMax;
    summary["a_definition"] = timing.at("a_definition");
    addSmoothing(summary, smoothing);
    addTimingSums(summary, rays.sums);
    summary["sigma_inf"] = rays.sigmaInf;
    summary["light_paths_inf"] = rays.lightPathsInf;
    summary["camera_rays_for_tolerance"] = rays.cameraRaysForTolerance;
    summary["n_C"] = rays.meanCameraRays;
    summary["n_C_clamped"] = rays.cameraRaysClamped;
    summary["light_paths_real"] = rays.lightPathsReal;
    summary["light_paths"] = rays.lightPathCount;
    summary["light_paths_clamped"] = rays.lightPathsClamped;
    summary["sigma_predicted"] = rays.sigmaPredicted;
    summary["tau_predicted"] = rays.iterationTimePredicted;
    summary["mean_N_C_paper_rounding"] = imageMean(paperRays);
    summary["negative_pixels"] = static_cast<uint64_t>(rays.negativePixelCount);
    summary["empty_pixels"] = static_cast<uint64_t>(rays.emptyPixelCount);
    summary["light_term_kept"] = rays.lightTermKept;
    if (rays.lightTermKept) {
        summary["exact_variant"]["noise_level_paper"] = rays.noiseLevelPaper;
        summary["exact_variant"]["worst_variance_of_paper_map"] = rays.worstVarianceOfPaperMap;
        summary["exact_variant"]["noise_level_with_light_term"] = rays.noiseLevelWithLightTerm;
        summary["exact_variant"]["max_relative_ray_change"] = rays.maxRelativeRayChange;
        summary["exact_variant"]["irreducible_pixels"] = static_cast<uint64_t>(rays.irreduciblePixelCount);
    }
    writeExr(outDir + "/optimal.exr", image);
    writeFileAtomic(outDir + "/optimal.json", summary.dump() + "\n");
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
