// Reading a run folder (only bdpm's EXR + JSON), the profiles, and the statistics helpers.
#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "ref/core/error.h"
#include "ref/io/coefficient_maps.h"
#include "ref/io/timing_sums_json.h"
#include "ref/optimiser/paper_formulas.h"
#include "verify/verify.h"

namespace bdpm {
namespace verify {

Profile profileByName(const std::string& name) {
    Profile p;
    p.name = name;
    p.sweep = {5, 10, 20, 50};
    if (name == "ci") {
        p.width = p.height = 64;
        p.estimateIterations = 640;
        p.estimateCameraPaths = 16;
        p.timingIterations = 8;
        p.radii = {0.0083};
        return p;
    }
    if (name == "default") {
        p.width = p.height = 128;
        p.radii = {0.0083, 0.0015};
        p.estimateIterations = 480;
        p.timingIterations = 16;
        p.renderBudgetSeconds = 14;
        p.minIterations = 48;
        p.maxIterations = 1024;
        p.referenceSamples = 2048;
        p.convergedBudgetSeconds = 40;
        return p;
    }
    if (name == "paper") {
        p.width = p.height = 256;
        p.radii = {0.0083, 0.0015};
        p.estimateIterations = 2560;
        p.timingIterations = 32;
        p.renderBudgetSeconds = 120;
        p.minIterations = 64;
        p.maxIterations = 10000;
        p.referenceSamples = 8192;
        p.convergedBudgetSeconds = 600;
        return p;
    }
    throw InputError("--profile", 0, "unknown profile '" + name + "' (ci, default, paper)");
}

TimingSums readSums(const std::string& path) { return timingSumsFromJson(loadJsonChecked(path), path); }

TimingSums measuredTimeSums(const std::string& radiusDir) {
    TimingSums sums = readSums(radiusDir + "/timing/timing.json");
    const TimingSums replicate = readSums(radiusDir + "/" + timeReplicateName("timing") + "/timing.json");
    for (auto member : {&TimingSums::tL, &TimingSums::hatAtC, &TimingSums::hatAtM, &TimingSums::hatBtC,
                        &TimingSums::hatBtM})
        sums.*member = std::sqrt(sums.*member * replicate.*member);
    return sums;
}

ChosenCoefficients chosenCoefficients(const ExrImage& coeffs, const std::string& coeffsPath,
                                      const std::string& timingPath) {
    const SmoothingSettings smoothing = smoothingFromJson(loadJsonChecked(timingPath), timingPath);
    return {smoothedCoefficient(coeffs, "V", smoothing, coeffsPath),
            smoothedCoefficient(coeffs, "B", smoothing, coeffsPath)};
}

std::string radiusFolder(const std::string& out, double radius) {
    char text[64];
    std::snprintf(text, sizeof text, "/R%.4f", radius);
    return out + text;
}

std::string sweepName(double meanCameraRays) {
    char text[32];
    std::snprintf(text, sizeof text, "nc%g", meanCameraRays);
    return text;
}

namespace {

bool fileExists(const std::string& path) {
    struct stat info;
    return stat(path.c_str(), &info) == 0;
}

double numberAt(const Json& json, const std::string& key, const std::string& path) {
    if (!json.contains(key) || !json.at(key).isNumber())
        throw InputError(path, 0, "missing or non-numeric '" + key + "'");
    const double value = json.at(key).number();
    if (!std::isfinite(value)) throw InputError(path, 0, "'" + key + "' is not finite");
    return value;
}

}  // namespace

Json loadJsonChecked(const std::string& path) {
    if (!fileExists(path)) throw InputError(path, 0, "missing file");
    return readJsonFile(path);
}

ExrImage loadExrChecked(const std::string& path, const std::vector<std::string>& channels) {
    if (!fileExists(path)) throw InputError(path, 0, "missing file");
    ExrImage image = readExr(path);
    for (const std::string& name : channels) {
        const std::vector<float>& values = image.channel(name, path);
        for (size_t i = 0; i < values.size(); ++i)
            if (!std::isfinite(values[i]))
                throw InputError(path, 0,
                                 "channel " + name + " has a non-finite value at pixel (" +
                                     std::to_string(i % image.width) + ", " +
                                     std::to_string(i / image.width) + ")");
    }
    return image;
}

IterationTimes readIterationTimes(const Json& json, const std::string& jsonPath) {
    if (!json.contains("iterations") || !json.at("iterations").isArray() || json.at("iterations").size() < 2)
        throw InputError(jsonPath, 0, "needs at least 2 recorded iterations");
    std::vector<double> walls, cpus;
    for (const Json& it : json.at("iterations").items()) {
        walls.push_back(numberAt(it, "wall", jsonPath));
        cpus.push_back(numberAt(it, "T_L", jsonPath) + numberAt(it, "T_C", jsonPath) +
                       numberAt(it, "T_M", jsonPath));
    }
    IterationTimes times;
    times.iterations = static_cast<int>(walls.size());
    const SampleSummary wall = summarise(walls), cpu = summarise(cpus);
    times.wallMean = wall.mean;
    times.wallStderr = wall.stderrOfMean;
    times.cpuMean = cpu.mean;
    times.cpuStderr = cpu.stderrOfMean;
    return times;
}

std::string timeReplicateName(const std::string& renderName) { return "time_" + renderName; }

RenderRun loadComparedRender(const std::string& radiusDir, const std::string& name, double* logTimeRatio) {
    RenderRun run = loadRender(radiusDir + "/" + name);
    const std::string replicatePath = radiusDir + "/" + timeReplicateName(name) + "/render.json";
    const IterationTimes replicate = readIterationTimes(loadJsonChecked(replicatePath), replicatePath);
    if (!(replicate.wallMean > 0) || !(run.wallMean > 0))
        throw InputError(replicatePath, 0, "iteration times must be > 0");
    if (logTimeRatio) *logTimeRatio = std::log(run.wallMean / replicate.wallMean);
    run.wallMean = std::sqrt(run.wallMean * replicate.wallMean);
    run.cpuMean = std::sqrt(run.cpuMean * replicate.cpuMean);
    run.wallStderr = run.wallMean * std::hypot(0.5 * run.wallStderr / run.wallMean,
                                               0.5 * replicate.wallStderr / replicate.wallMean);
    return run;
}

RenderRun loadRender(const std::string& folder) {
    RenderRun run;
    run.folder = folder;
    const std::string exrPath = folder + "/render.exr";
    const std::string jsonPath = folder + "/render.json";
    std::vector<std::string> channels = {"mean", "variance", "N_C", "N_C_target", "object_id"};
    for (int batch = 0; batch < 8; ++batch) channels.push_back("variance_batch" + std::to_string(batch));
    const ExrImage image = loadExrChecked(exrPath, channels);
    const Json json = loadJsonChecked(jsonPath);
    run.width = image.width;
    run.height = image.height;
    run.mean = image.channel("mean", exrPath);
    run.variance = image.channel("variance", exrPath);
    run.cameraPaths = image.channel("N_C", exrPath);
    run.cameraPathsTarget = image.channel("N_C_target", exrPath);
    run.objectId = image.channel("object_id", exrPath);
    for (int batch = 0; batch < 8; ++batch)
        run.batchVariance.push_back(image.channel("variance_batch" + std::to_string(batch), exrPath));
    for (float v : run.variance)
        if (v < 0) throw InputError(exrPath, 0, "negative variance");
    if (!json.contains("objects") || !json.at("objects").isArray())
        throw InputError(jsonPath, 0, "missing 'objects'");
    for (const Json& name : json.at("objects").items()) run.objects.push_back(name.string());
    if (!json.contains("parameters")) throw InputError(jsonPath, 0, "missing 'parameters'");
    run.lightPaths = numberAt(json.at("parameters"), "light_paths", jsonPath);
    run.meanCameraRaysUsed =
        json.contains("mean_camera_rays_used") ? numberAt(json, "mean_camera_rays_used", jsonPath) : 0.0;
    const IterationTimes times = readIterationTimes(json, jsonPath);
    run.iterations = times.iterations;
    run.wallMean = times.wallMean;
    run.wallStderr = times.wallStderr;
    run.cpuMean = times.cpuMean;
    run.cpuStderr = times.cpuStderr;
    for (size_t i = 0; i < run.mean.size(); ++i) {
        const int id = static_cast<int>(run.objectId[i]);
        if (id >= static_cast<int>(run.objects.size()))
            throw InputError(exrPath, 0, "object_id " + std::to_string(id) + " beyond 'objects'");
    }
    return run;
}

double normalQuantile(double probability) {
    // Bisection on the exact CDF 0.5 erfc(-z / sqrt 2): slow but exact to 1e-12.
    double low = -40, high = 40;
    for (int i = 0; i < 200; ++i) {
        const double mid = 0.5 * (low + high);
        if (0.5 * std::erfc(-mid / std::sqrt(2.0)) < probability)
            low = mid;
        else
            high = mid;
    }
    return 0.5 * (low + high);
}

double studentQuantile(double probability, double dof) {
    // Abramowitz & Stegun 26.7.5: t = z + g1/nu + g2/nu^2 + g3/nu^3 + g4/nu^4.
    const double z = normalQuantile(probability), nu = dof;
    const double z2 = z * z;
    const double g1 = z * (z2 + 1) / 4;
    const double g2 = z * ((5 * z2 + 16) * z2 + 3) / 96;
    const double g3 = z * (((3 * z2 + 19) * z2 + 17) * z2 - 15) / 384;
    const double g4 = z * ((((79 * z2 + 776) * z2 + 1482) * z2 - 1920) * z2 - 945) / 92160;
    return z + g1 / nu + g2 / (nu * nu) + g3 / (nu * nu * nu) + g4 / (nu * nu * nu * nu);
}

double bonferroniT(double familyAlpha, int testCount, bool twoSided, double dof) {
    const double alpha = familyAlpha / std::max(1, testCount);
    return studentQuantile(1.0 - (twoSided ? alpha / 2 : alpha), dof);
}

SampleSummary summarise(const std::vector<double>& values) {
    if (values.size() < 2) throw std::logic_error("summarise: needs at least 2 values");
    SampleSummary summary;
    const double n = static_cast<double>(values.size());
    for (double v : values) summary.mean += v / n;
    double squares = 0;
    for (double v : values) squares += (v - summary.mean) * (v - summary.mean);
    summary.stddev = std::sqrt(squares / (n - 1));
    summary.stderrOfMean = summary.stddev / std::sqrt(n);
    return summary;
}

int blockSize(int width) { return std::max(2, width / 16); }

}  // namespace verify
}  // namespace bdpm
