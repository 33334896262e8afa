// `bdpm estimate`, `bdpm merge`, `bdpm predict`: the per-pixel coefficients V, B, C and the noise they
// predict.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "ref/cli/commands.h"
#include "ref/cli/run_support.h"
#include "ref/core/error.h"
#include "ref/optimiser/paper_formulas.h"
#include "ref/scene/scene_parser.h"
#include "ref/statistics/decomposition_observer.h"

namespace bdpm::cli {
namespace {

const char* kStateFile = "coeffs.state";

// Parameters that must agree between a resumed run, or two merged ones, and the estimate they extend.
const char* kFixedParameters[] = {"scene",       "width", "height", "radius_fraction",
                                  "light_paths", "bdd",   "direct"};

void checkCompatible(const Json& expected, const Json& actual, const std::string& what) {
    for (const char* key : kFixedParameters)
        if (expected.at(key).dump(0) != actual.at(key).dump(0))
            throw InputError(what + ": parameter '" + key + "' is " + actual.at(key).dump(0) +
                             ", the estimate has " + expected.at(key).dump(0));
}

// Writes DIR/coeffs.exr, coeffs.png, coeffs.json and coeffs.state from an accumulator.
void writeCoefficients(const std::string& dir, const VarianceAccumulator& accumulator, const Json& parameters,
                       const Json& iterationRecords, const std::vector<int>& objectOfPixel,
                       const Scene& scene, bool wasInterrupted) {
    const int pixelCount = accumulator.width() * accumulator.height();
    std::vector<double> V(pixelCount), B(pixelCount), C(pixelCount), A(pixelCount), mean(pixelCount),
        variance(pixelCount), Vse(pixelCount), Bse(pixelCount), Cse(pixelCount), Ase(pixelCount),
        meanSe(pixelCount), iterations(pixelCount);
    for (int p = 0; p < pixelCount; ++p) {
        const PixelVarianceStats& pixel = accumulator.pixel(p % accumulator.width(), p / accumulator.width());
        V[p] = pixel.pairVariance.mean();
        B[p] = pixel.cameraTerm.mean();
        C[p] = pixel.lightTerm.mean();
        A[p] = pixel.exactA.mean();
        mean[p] = pixel.luminance.mean();
        variance[p] = pixel.luminance.variance();
        Vse[p] = pixel.pairVariance.standardError();
        Bse[p] = pixel.cameraTerm.standardError();
        Cse[p] = pixel.lightTerm.standardError();
        Ase[p] = pixel.exactA.standardError();
        meanSe[p] = pixel.luminance.standardError();
        iterations[p] = static_cast<double>(pixel.luminance.count());
    }
    ExrImage image;
    image.width = accumulator.width();
    image.height = accumulator.height();
    addChannel(image, "V", V);
    addChannel(image, "B", B);
    addChannel(image, "C", C);
    addChannel(image, "A_exact", A);
    addChannel(image, "mean", mean);
    addChannel(image, "variance", variance);
    addChannel(image, "V_stderr", Vse);
    addChannel(image, "B_stderr", Bse);
    addChannel(image, "C_stderr", Cse);
    addChannel(image, "A_exact_stderr", Ase);
    addChannel(image, "mean_stderr", meanSe);
    addChannel(image, "iterations", iterations);

    Json summary = Json::object();
    summary["command"] = "estimate";
    summary["parameters"] = parameters;
    summary["iterations_done"] = accumulator.iterationCount();
    summary["interrupted"] = wasInterrupted;
    summary["iterations"] = iterationRecords;
    summary["Vbar"] = imageMean(V);
    summary["Bbar"] = imageMean(B);
    summary["Cbar"] = imageMean(C);
    summary["Abar_exact"] = imageMean(A);
    summary["mean_luminance"] = imageMean(mean);
    summary["mean_variance"] = imageMean(variance);
    summary["region_V"] = regionMeans(scene, objectOfPixel, V);
    summary["region_B"] = regionMeans(scene, objectOfPixel, B);
    summary["region_C"] = regionMeans(scene, objectOfPixel, C);
    summary["region_A_exact"] = regionMeans(scene, objectOfPixel, A);
    summary["region_mean_luminance"] = regionMeans(scene, objectOfPixel, mean);
    summary["region_variance"] = regionMeans(scene, objectOfPixel, variance);
    const NegativeEstimateCounts negativeIterations = accumulator.negativeEstimates();
    const NegativeEstimateCounts negativePixels = accumulator.negativeMeans();
    summary["negative_estimates"]["per_iteration"]["V"] = negativeIterations.pairVariance;
    summary["negative_estimates"]["per_iteration"]["B"] = negativeIterations.cameraTerm;
    summary["negative_estimates"]["per_iteration"]["C"] = negativeIterations.lightTerm;
    summary["negative_estimates"]["pixel_means"]["V"] = negativePixels.pairVariance;
    summary["negative_estimates"]["pixel_means"]["B"] = negativePixels.cameraTerm;
    summary["negative_estimates"]["pixel_means"]["C"] = negativePixels.lightTerm;
    addRegionLabels(image, summary, scene, objectOfPixel);
    accumulator.save(dir + "/" + kStateFile);
    writeRunOutputs(dir, "coeffs", image, "mean", summary);
}

}  // namespace

int estimateCommand(const std::vector<std::string>& argv) {
    std::vector<OptionSpec> options = bdpmRenderOptions("64", "10000", "8");
    options.push_back(
        {"resume", "", "add --iterations more iterations to the estimate already in --out", true});
    Arguments args(
        "estimate",
        "bdpm estimate SCENE --out DIR [render options] [--resume]   (uniform N_C >= 2 camera paths)",
        options);
    if (!args.parseOrPrintHelp(argv)) return 0;
    args.requireSceneAndOut();
    if (args.given("camera-map"))
        throw InputError("command line: bdpm estimate takes a uniform --camera-paths");
    const Scene scene = parseSceneFile(args.positional()[0]);
    const RenderSettings settings = renderSettingsFrom(args, scene);
    const long long cameraPaths = args.integer("camera-paths", 2);
    if (settings.lightPathCount < 2)
        throw InputError("command line: --light-paths must be >= 2 for the estimators");
    const int iterations = static_cast<int>(args.integer("iterations", 1));
    const int threads = threadCountFrom(args);
    const std::string outDir = args.text("out");
    prepareOutputFolder(outDir);

    const SceneGeometry geometry(scene);
    ThreadPool pool(threads);
    Json parameters =
        runParametersJson(args, scene, settings, settings.radiusFraction * scene.sceneSize(), threads);
    parameters["camera_paths"] = static_cast<int64_t>(cameraPaths);

    // Start afresh, or continue a saved estimate with the iterations that follow it.
    VarianceAccumulator accumulator(scene.camera.width, scene.camera.height, settings.lightPathCount,
                                    cameraPaths);
    Json records = Json::array();
    if (args.flag("resume")) {
        const Json previous = readJsonFile(outDir + "/coeffs.json");
        checkCompatible(previous.at("parameters"), parameters, outDir + "/coeffs.json");
        if (previous.at("parameters").at("seed").dump(0) != parameters.at("seed").dump(0) ||
            previous.at("parameters").at("camera_paths").dump(0) != parameters.at("camera_paths").dump(0))
            throw InputError(outDir + "/coeffs.json: --resume needs the same --seed and --camera-paths");
        accumulator = VarianceAccumulator::load(outDir + "/" + kStateFile);
        records = previous.at("iterations");
    }
    const int firstIteration = static_cast<int>(accumulator.iterationCount());

    // Render with the decomposition observer.
    BdpmRenderer renderer(geometry, settings, pool);
    DecompositionObserver observer(accumulator, threads, settings.lightPathCount);
    installInterruptHandler();
    Progress progress("estimate", iterations);
    for (int k = 0; k < iterations && !interrupted(); ++k) {
        records.push(iterationRecordsJson({renderer.renderIteration(firstIteration + k, &observer)}).at(0));
        accumulator.finishIteration();
        progress.update(k + 1);
    }
    progress.finish(accumulator.iterationCount() - firstIteration);
    writeCoefficients(outDir, accumulator, parameters, records, firstHitObjects(geometry), scene,
                      interrupted());
    std::fprintf(stderr, "estimate: %lld iterations in %s/coeffs.exr, coeffs.json, %s\n",
                 static_cast<long long>(accumulator.iterationCount()), outDir.c_str(), kStateFile);
    return interrupted() ? 130 : 0;
}

int mergeCommand(const std::vector<std::string>& argv) {
    Arguments args("merge", "bdpm merge DIR1 DIR2 [DIR...] --out DIR   (estimates with different seeds)",
                   {{"out", "", "output folder (required)"}});
    if (!args.parseOrPrintHelp(argv)) return 0;
    if (args.positional().size() < 2)
        throw InputError("command line: bdpm merge needs at least two estimate folders");
    args.require({"out"});
    const std::string outDir = args.text("out");
    prepareOutputFolder(outDir);

    // Sums of sums: every accumulator adds into the first.
    const std::string& first = args.positional()[0];
    const Json firstSummary = readJsonFile(first + "/coeffs.json");
    VarianceAccumulator accumulator = VarianceAccumulator::load(first + "/" + kStateFile);
    Json records = firstSummary.at("iterations");
    Json seeds = Json::array();
    seeds.push(firstSummary.at("parameters").at("seed"));
    for (size_t k = 1; k < args.positional().size(); ++k) {
        const std::string& dir = args.positional()[k];
        const Json summary = readJsonFile(dir + "/coeffs.json");
        checkCompatible(firstSummary.at("parameters"), summary.at("parameters"), dir + "/coeffs.json");
        for (const Json& seed : seeds.items())
            if (seed.dump(0) == summary.at("parameters").at("seed").dump(0))
                throw InputError(dir + "/coeffs.json: seed " + seed.dump(0) +
                                 " is already merged (the same random numbers would count twice)");
        seeds.push(summary.at("parameters").at("seed"));
        try {
            accumulator.merge(VarianceAccumulator::load(dir + "/" + kStateFile));
        } catch (const std::invalid_argument& error) {
            throw InputError(dir + "/" + kStateFile + ": " + error.what());
        }
        for (const Json& record : summary.at("iterations").items()) records.push(record);
    }
    Json parameters = firstSummary.at("parameters");
    parameters["seed"] = seeds;
    const Scene scene = parseSceneFile(firstSummary.at("parameters").at("scene").string());
    const SceneGeometry geometry(scene);
    writeCoefficients(outDir, accumulator, parameters, records, firstHitObjects(geometry), scene, false);
    std::fprintf(stderr, "merge: %lld iterations in %s/coeffs.exr\n",
                 static_cast<long long>(accumulator.iterationCount()), outDir.c_str());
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
         {"camera-map", "", "EXR with N_C(p) (channel N_C, else N_C_real): the integers actually used"}});
    if (!args.parseOrPrintHelp(argv)) return 0;
    args.require({"coeffs", "out", "light-paths"});
    if (args.given("camera-paths") == args.given("camera-map"))
        throw InputError("command line: bdpm predict needs exactly one of --camera-paths and --camera-map");
    const std::string coeffsPath = args.text("coeffs");
    const ExrImage coeffs = readExr(coeffsPath);
    const int pixelCount = coeffs.width * coeffs.height;
    const double lightPaths = static_cast<double>(args.integer("light-paths", 1));
    std::vector<double> cameraRays(pixelCount);
    if (args.given("camera-paths")) {
        cameraRays.assign(pixelCount, static_cast<double>(args.integer("camera-paths", 1)));
    } else {
        const std::string mapPath = args.text("camera-map");
        const ExrImage map = readExr(mapPath);
        if (map.width != coeffs.width || map.height != coeffs.height)
            throw InputError(mapPath, 0,
                             "N_C map is " + std::to_string(map.width) + "x" + std::to_string(map.height) +
                                 ", the coefficients are " + std::to_string(coeffs.width) + "x" +
                                 std::to_string(coeffs.height));
        const std::vector<float>& values = map.channel(map.has("N_C") ? "N_C" : "N_C_real", mapPath);
        cameraRays.assign(values.begin(), values.end());
    }
    const std::string outDir = args.text("out");
    prepareOutputFolder(outDir);

    // (D), (D') with A = V and with A = V - B - C, and (4), pixel by pixel.
    const std::vector<float>& V = coeffs.channel("V", coeffsPath);
    const std::vector<float>& B = coeffs.channel("B", coeffsPath);
    const std::vector<float>& C = coeffs.channel("C", coeffsPath);
    std::vector<double> exact(pixelCount), paper(pixelCount), paperExactA(pixelCount), noLight(pixelCount);
    for (int p = 0; p < pixelCount; ++p) {
        const double rays = cameraRays[p];
        if (!(rays > 0)) {
            exact[p] = paper[p] = paperExactA[p] = noLight[p] = std::nan("");
            continue;
        }
        exact[p] = varianceExact(V[p], B[p], C[p], lightPaths, rays);
        paper[p] = variancePaper(V[p], B[p], C[p], lightPaths, rays);
        paperExactA[p] = variancePaper(crossTermExact(V[p], B[p], C[p]), B[p], C[p], lightPaths, rays);
        noLight[p] = varianceNoLightTerm(V[p], B[p], lightPaths, rays);
    }
    ExrImage image;
    image.width = coeffs.width;
    image.height = coeffs.height;
    addChannel(image, "D", exact);
    addChannel(image, "D_paper", paper);
    addChannel(image, "D_paper_exactA", paperExactA);
    addChannel(image, "D_4", noLight);
    addChannel(image, "N_C", cameraRays);
    if (coeffs.has("object_id")) image.channels["object_id"] = coeffs.channels.at("object_id");
    image.attributes = coeffs.attributes;
    writeExr(outDir + "/predicted.exr", image);
    Json summary = Json::object();
    summary["command"] = "predict";
    summary["coeffs"] = coeffsPath;
    summary["light_paths"] = lightPaths;
    summary["mean_D"] = imageMean(exact);
    summary["mean_D_paper"] = imageMean(paper);
    summary["mean_D_4"] = imageMean(noLight);
    writeFileAtomic(outDir + "/predicted.json", summary.dump() + "\n");
    std::fprintf(stderr, "predict: wrote %s/predicted.exr\n", outDir.c_str());
    return 0;
}

}  // namespace bdpm::cli
