#include "verify/run_folder.h"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>

#include "ref/core/error.h"
#include "ref/io/coefficient_maps.h"
#include "ref/io/run_schema.h"
#include "ref/io/timing_sums_json.h"
#include "ref/optimiser/optimiser.h"
#include "verify/layout.h"

namespace bdpm::verify {
namespace {

bool fileExists(const std::string& path) {
    struct stat info;
    return stat(path.c_str(), &info) == 0;
}

Json loadJsonChecked(const std::string& path) {
    if (!fileExists(path)) throw InputError(path, 0, "missing file");
    return readJsonFile(path);
}

// Reads an EXR and checks that the named channels exist and hold only finite values.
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

double numberAt(const Json& json, const std::string& key, const std::string& path) {
    if (!json.isObject() || !json.contains(key) || !json.at(key).isNumber())
        throw InputError(path, 0, "missing or non-numeric '" + key + "'");
    const double value = json.at(key).number();
    if (!std::isfinite(value)) throw InputError(path, 0, "'" + key + "' is not finite");
    return value;
}

std::string stringAt(const Json& json, const std::string& key, const std::string& path) {
    if (!json.isObject() || !json.contains(key) || !json.at(key).isString())
        throw InputError(path, 0, "missing or non-string '" + key + "'");
    return json.at(key).string();
}

std::vector<double> numbersAt(const Json& json, const std::string& key, const std::string& path) {
    if (!json.contains(key) || !json.at(key).isArray())
        throw InputError(path, 0, "missing array '" + key + "'");
    std::vector<double> values;
    for (const Json& item : json.at(key).items()) {
        if (!item.isNumber() || !std::isfinite(item.number()))
            throw InputError(path, 0, "'" + key + "' holds a non-number");
        values.push_back(item.number());
    }
    return values;
}

std::vector<double> toDouble(const std::vector<float>& values) { return {values.begin(), values.end()}; }

// Mean over iterations of one per-iteration time, with the replicates that leave out one batch.
Replicated iterationMean(const RenderRun& run, const std::function<double(const IterationTime&)>& value) {
    std::vector<double> sums(run_schema::kVarianceBatches, 0.0), counts(run_schema::kVarianceBatches, 0.0);
    double total = 0;
    for (const IterationTime& it : run.iterations) {
        const int batch = run_schema::varianceBatchOf(it.iteration);
        sums[batch] += value(it);
        counts[batch] += 1;
        total += value(it);
    }
    const double n = static_cast<double>(run.iterations.size());
    Replicated result;
    result.value = total / n;
    for (int b = 0; b < run_schema::kVarianceBatches; ++b)
        result.leaveOut.push_back(n > counts[b] ? (total - sums[b]) / (n - counts[b]) : result.value);
    return result;
}

void requireClose(double actual, double expected, double tolerance, const std::string& path,
                  const std::string& what) {
    if (!(std::fabs(actual - expected) <= tolerance * std::max(1.0, std::fabs(expected))))
        throw InputError(path, 0,
                         "does not match its role: " + what + " is " + std::to_string(actual) +
                             ", expected " + std::to_string(expected));
}

}  // namespace

Manifest loadManifest(const std::string& out) {
    const std::string path = out + "/" + kManifest;
    const Json json = loadJsonChecked(path);
    Manifest manifest;
    manifest.profile = stringAt(json, "profile", path);
    manifest.scene = stringAt(json, "scene", path);
    manifest.seed = static_cast<unsigned>(numberAt(json, "seed", path));
    manifest.radii = numbersAt(json, "radii", path);
    manifest.paperSweep = numbersAt(json, "paper_sweep", path);
    manifest.fractionalSweep = numbersAt(json, "fractional_sweep", path);
    manifest.eps = numberAt(json, "eps", path);
    if (manifest.radii.empty() || manifest.paperSweep.size() < 2 || manifest.fractionalSweep.size() < 2)
        throw InputError(path, 0, "needs radii and two sweeps of at least two n_C each");
    return manifest;
}

double RenderRun::variance(size_t p) const {
    double sum = 0;
    for (const std::vector<float>& batch : batchVariance) sum += batch[p];
    return sum / static_cast<double>(batchVariance.size());
}

RenderRun loadRender(const std::string& folder, bool withCheckpoints) {
    RenderRun run;
    run.folder = folder;
    const std::string exrPath = folder + "/" + run_schema::file::kRenderExr;
    const std::string jsonPath = folder + "/" + run_schema::file::kRenderJson;
    std::vector<std::string> channels = {
        run_schema::channel::kMean, run_schema::channel::kMeanStderr, run_schema::channel::kCameraPaths,
        run_schema::channel::kCameraPathsTarget, run_schema::channel::kObjectId};
    for (int b = 0; b < run_schema::kVarianceBatches; ++b)
        channels.push_back(run_schema::channel::varianceBatch(b));
    const ExrImage image = loadExrChecked(exrPath, channels);
    const Json json = loadJsonChecked(jsonPath);
    run.width = image.width;
    run.height = image.height;
    run.mean = image.channel(run_schema::channel::kMean, exrPath);
    run.meanStderr = image.channel(run_schema::channel::kMeanStderr, exrPath);
    run.cameraPaths = image.channel(run_schema::channel::kCameraPaths, exrPath);
    run.cameraPathsTarget = image.channel(run_schema::channel::kCameraPathsTarget, exrPath);
    run.objectId = image.channel(run_schema::channel::kObjectId, exrPath);
    for (int b = 0; b < run_schema::kVarianceBatches; ++b) {
        run.batchVariance.push_back(image.channel(run_schema::channel::varianceBatch(b), exrPath));
        for (float v : run.batchVariance.back())
            if (v < 0)
                throw InputError(exrPath, 0, "negative variance in " + run_schema::channel::varianceBatch(b));
    }
    if (!json.contains("objects") || !json.at("objects").isArray())
        throw InputError(jsonPath, 0, "missing 'objects'");
    for (const Json& name : json.at("objects").items()) run.objects.push_back(name.string());
    for (float id : run.objectId)
        if (id >= static_cast<float>(run.objects.size()))
            throw InputError(exrPath, 0, "object_id " + std::to_string(id) + " beyond 'objects'");
    if (json.contains("interrupted") && json.at("interrupted").boolean())
        throw InputError(jsonPath, 0, "the render was interrupted");
    if (!json.contains("parameters")) throw InputError(jsonPath, 0, "missing 'parameters'");
    const Json& parameters = json.at("parameters");
    run.name = json.contains("name") ? stringAt(json, "name", jsonPath) : "";
    run.lightPaths = numberAt(parameters, "light_paths", jsonPath);
    run.radiusFraction = numberAt(parameters, "radius_fraction", jsonPath);
    run.meanRaysTarget = numberAt(parameters, "mean_camera_rays_target", jsonPath);
    run.seed = numberAt(parameters, "seed", jsonPath);
    run.rounding = stringAt(parameters, "rounding", jsonPath);
    run.scene = stringAt(parameters, "scene", jsonPath);
    run.cameraMap = stringAt(json, run_schema::key::kCameraMap, jsonPath);
    if (!json.contains("iterations") || !json.at("iterations").isArray() ||
        json.at("iterations").size() < 2 * static_cast<size_t>(run_schema::kVarianceBatches))
        throw InputError(jsonPath, 0,
                         "needs at least " + std::to_string(2 * run_schema::kVarianceBatches) +
                             " recorded iterations (two per variance batch)");
    for (const Json& it : json.at("iterations").items()) {
        IterationTime time;
        time.iteration = static_cast<int>(numberAt(it, "iteration", jsonPath));
        time.cpuLight = numberAt(it, run_schema::key::kLightCpuSeconds, jsonPath);
        time.cpuCamera = numberAt(it, run_schema::key::kCameraCpuSeconds, jsonPath);
        time.cpuMerge = numberAt(it, run_schema::key::kMergeCpuSeconds, jsonPath);
        time.cpu = time.cpuLight + time.cpuCamera + time.cpuMerge;
        time.phase = numberAt(it, run_schema::key::kLightSeconds, jsonPath) +
                     numberAt(it, run_schema::key::kCameraSeconds, jsonPath) +
                     numberAt(it, run_schema::key::kMergeSeconds, jsonPath);
        time.wall = numberAt(it, run_schema::key::kWallSeconds, jsonPath);
        if (!(time.cpu > 0) || !(time.wall > 0)) throw InputError(jsonPath, 0, "iteration times must be > 0");
        run.iterations.push_back(time);
        using namespace run_schema::key;
        const char* counters[] = {kCameraPathCount, kCameraRays, kShadowRays, kQueries, kPhotonsTested};
        run.counters.resize(5, 0.0);
        for (size_t k = 0; k < 5; ++k) run.counters[k] += numberAt(it, counters[k], jsonPath);
    }
    for (double& counter : run.counters) counter /= static_cast<double>(run.iterations.size());
    if (withCheckpoints) {
        const std::string checkpointsPath = folder + "/" + run_schema::file::kCheckpointsExr;
        if (!json.contains("checkpoints") || !json.at("checkpoints").isArray())
            throw InputError(jsonPath, 0, "missing 'checkpoints'");
        std::vector<std::string> names;
        for (const Json& c : json.at("checkpoints").items())
            names.push_back(
                run_schema::channel::checkpointMean(static_cast<int>(numberAt(c, "iterations", jsonPath))));
        const ExrImage checkpoints = loadExrChecked(checkpointsPath, names);
        for (const Json& c : json.at("checkpoints").items()) {
            CheckpointData data;
            data.iterations = static_cast<int>(numberAt(c, "iterations", jsonPath));
            data.cpuSeconds = numberAt(c, "cpu_seconds", jsonPath);
            data.wallSeconds = numberAt(c, "wall_seconds", jsonPath);
            data.mean =
                checkpoints.channel(run_schema::channel::checkpointMean(data.iterations), checkpointsPath);
            run.checkpoints.push_back(std::move(data));
        }
    }
    return run;
}

Replicated maskedVariance(const RenderRun& run, const std::vector<char>& mask) {
    const int batches = static_cast<int>(run.batchVariance.size());
    std::vector<double> batchSums(batches, 0.0);
    double count = 0;
    for (size_t p = 0; p < mask.size(); ++p) {
        if (!mask[p]) continue;
        count += 1;
        for (int b = 0; b < batches; ++b) batchSums[b] += run.batchVariance[b][p];
    }
    Replicated result;
    if (count == 0) return result;
    double total = 0;
    for (double s : batchSums) total += s;
    result.value = total / (batches * count);
    for (int b = 0; b < batches; ++b)
        result.leaveOut.push_back((total - batchSums[b]) / ((batches - 1) * count));
    return result;
}

Replicated cpuPerIteration(const RenderRun& run) {
    return iterationMean(run, [](const IterationTime& it) { return it.cpu; });
}

Replicated phaseCpuPerIteration(const RenderRun& run, int phase) {
    return iterationMean(run, [phase](const IterationTime& it) {
        return phase == 0 ? it.cpuLight : phase == 1 ? it.cpuCamera : it.cpuMerge;
    });
}

const RenderRun& RadiusRun::render(const std::string& name) const {
    const auto found = renders.find(name);
    if (found == renders.end()) throw InputError(dir + "/" + kSetFile, 0, "no member '" + name + "'");
    return found->second;
}

RadiusRun loadRadius(const std::string& out, const Manifest& manifest, double radius) {
    RadiusRun data;
    data.radius = radius;
    data.dir = radiusFolder(out, radius);
    const std::string coeffsPath = data.dir + "/" + kEstimate + "/coeffs.exr";
    data.coeffs = loadExrChecked(
        coeffsPath, {"V", "B", "C", "V_stderr", "B_stderr", "C_stderr", run_schema::channel::kObjectId});
    data.checkCoeffs = loadExrChecked(data.dir + "/" + kEstimateCheck + "/coeffs.exr",
                                      {"V", "B", "C", "V_stderr", "B_stderr", "C_stderr"});
    const std::string timingPath = data.dir + "/" + kTiming + "/timing.json";
    const Json timing = loadJsonChecked(timingPath);
    data.chosenSums = timingSumsFromJson(timing, timingPath);
    data.lightPathsLow = numberAt(timing, "light_paths_low", timingPath);
    const SmoothingSettings smoothing = smoothingFromJson(timing, timingPath);
    data.A = smoothedCoefficient(data.coeffs, "V", smoothing, coeffsPath);
    data.B = smoothedCoefficient(data.coeffs, "B", smoothing, coeffsPath);
    const std::string timingExr = data.dir + "/" + kTiming + "/timing.exr";
    const ExrImage timingMaps =
        loadExrChecked(timingExr, {run_schema::channel::kCameraTime, run_schema::channel::kMergeTime});
    data.tC = toDouble(timingMaps.channel(run_schema::channel::kCameraTime, timingExr));
    data.tM = toDouble(timingMaps.channel(run_schema::channel::kMergeTime, timingExr));
    data.optimal = loadJsonChecked(data.dir + "/" + kOptimal + "/optimal.json");
    std::vector<double> sweep = manifest.paperSweep;
    sweep.insert(sweep.end(), manifest.fractionalSweep.begin(), manifest.fractionalSweep.end());
    for (double n : sweep)
        data.optimalAt[n] = loadJsonChecked(data.dir + "/" + optimiseFolder(n) + "/optimal.json");

    // Every member of the set, checked against the role the set gives it.
    const std::string setPath = data.dir + "/" + kSetFile;
    const Json set = loadJsonChecked(setPath);
    if (!set.contains("members") || !set.at("members").isArray() || !set.contains("roles"))
        throw InputError(setPath, 0, "needs 'members' and 'roles'");
    double sharedSeed = NAN;
    for (const Json& member : set.at("members").items()) {
        const std::string name = stringAt(member, "name", setPath);
        const std::string folder = data.dir + "/" + kRenders + "/" + name;
        const std::string jsonPath = folder + "/" + run_schema::file::kRenderJson;
        RenderRun run = loadRender(folder, true);
        if (run.width != data.coeffs.width || run.height != data.coeffs.height)
            throw InputError(folder + "/" + run_schema::file::kRenderExr, 0,
                             "size differs from the coefficients");
        requireClose(run.lightPaths, numberAt(member, "light_paths", setPath), 0, jsonPath, "N_L");
        requireClose(run.radiusFraction, radius, 1e-12, jsonPath, "the radius");
        if (run.rounding != stringAt(member, "rounding", setPath))
            throw InputError(jsonPath, 0, "does not match its role: rounding is " + run.rounding);
        if (run.cameraMap != stringAt(member, "camera_map", setPath))
            throw InputError(jsonPath, 0, "does not match its role: camera map is '" + run.cameraMap + "'");
        if (run.scene.size() < std::string(kSceneCopy).size() ||
            run.scene.compare(run.scene.size() - std::string(kSceneCopy).size(), std::string::npos,
                              kSceneCopy) != 0)
            throw InputError(jsonPath, 0, "does not match its role: scene is " + run.scene);
        if (std::isnan(sharedSeed)) sharedSeed = run.seed;
        requireClose(run.seed, sharedSeed, 0, jsonPath, "the seed (shared by the set)");
        const Json& role = set.at("roles").at(name);
        requireClose(run.meanRaysTarget, numberAt(role, "n_C", setPath), 1e-4, jsonPath, "the mean rays n_C");
        data.renders[name] = std::move(run);
    }
    data.objects = data.render(kOptimalMember).objects;

    // The optimum and the sweeps: N_L from their bdpm optimize, maps equal to (5) of the chosen coefficients.
    auto requireMap = [&](const std::string& name, double lightPaths, double meanRays) {
        const RenderRun& run = data.render(name);
        const std::string jsonPath = run.folder + "/" + run_schema::file::kRenderJson;
        requireClose(run.lightPaths, lightPaths, 0, jsonPath, "N_L");
        const CameraRayMap expected = cameraRayMap(data.A, data.B, run.lightPaths, meanRays);  // [Eq. (5)]
        for (size_t p = 0; p < expected.rays.size(); ++p)
            if (std::fabs(run.cameraPathsTarget[p] - expected.rays[p]) >
                1e-3 * std::max(1.0, expected.rays[p]))
                throw InputError(run.folder + "/" + run_schema::file::kRenderExr, 0,
                                 "N_C_target at pixel " + std::to_string(p) + " is " +
                                     std::to_string(run.cameraPathsTarget[p]) + ", not the map (5) of " +
                                     coeffsPath + " (" + std::to_string(expected.rays[p]) + ")");
    };
    requireMap(kOptimalMember, numberAt(data.optimal, "light_paths", "optimal.json"),
               numberAt(data.optimal, "n_C", "optimal.json"));
    for (double n : manifest.paperSweep)
        requireMap(paperMember(n), data.optimalAt.at(n).at("light_paths").number(), n);
    for (double n : manifest.fractionalSweep)
        requireMap(fractionalMember(n), data.optimalAt.at(n).at("light_paths").number(), n);
    const double smallest = manifest.fractionalSweep.front();
    requireMap(paperMember(smallest), data.optimalAt.at(smallest).at("light_paths").number(), smallest);
    for (double n : {manifest.paperSweep.front(), manifest.paperSweep.back()})
        for (bool triple : {false, true}) {
            const double nl = std::max(1.0, std::round(data.optimalAt.at(n).at("light_paths").number() *
                                                       (triple ? 3.0 : 1.0 / 3.0)));
            requireMap(lightPathVariant(n, triple), nl, n);
        }
    data.converged = loadRender(data.dir + "/" + kConverged, false);
    return data;
}

TimingSums ReplicatedSums::at(int replicate, double meanCameraRays) const {
    const FixedCostTimingSums& sums = replicate < 0 ? value : replicates[replicate];
    return sumsWithFixedCost(sums.sums, sums.fixedTime, meanCameraRays);
}

const TimingSums& ReplicatedSums::paper(int replicate) const {
    return (replicate < 0 ? value : replicates[replicate]).sums;
}

double ReplicatedSums::fixedTime(int replicate) const {
    return (replicate < 0 ? value : replicates[replicate]).fixedTime;
}

ReplicatedSums remeasuredSums(const RadiusRun& run) {
    // The five timing members; k = their mean rays over the clamped mean of the coefficient.
    auto clampedMean = [](const std::vector<double>& X) {
        double sum = 0;
        for (double x : X) sum += std::max(0.0, x);
        return sum / static_cast<double>(X.size());
    };
    const double Abar = clampedMean(run.A), Bbar = clampedMean(run.B);
    const std::vector<std::string> names = {timingMember('A', false), timingMember('A', true),
                                            kTimingFewRaysMember, timingMember('B', false),
                                            timingMember('B', true)};
    std::vector<const RenderRun*> members;
    std::vector<Replicated> phases;
    for (const std::string& name : names) {
        members.push_back(&run.render(name));
        for (int phase = 0; phase < 3; ++phase)
            phases.push_back(phaseCpuPerIteration(*members.back(), phase));
    }
    // One replicate of the five runs' mean phase times -> the sums, as `bdpm timing` recovers them.
    auto sumsOf = [&](int replicate) {
        std::vector<TimingRun> runs;
        for (size_t k = 0; k < members.size(); ++k) {
            auto pick = [&](const Replicated& r) { return replicate < 0 ? r.value : r.leaveOut[replicate]; };
            TimingRun timingRun;
            timingRun.lightTime = pick(phases[3 * k]);
            timingRun.cameraTime = pick(phases[3 * k + 1]);
            timingRun.mergeTime = pick(phases[3 * k + 2]);
            timingRun.rayScale = members[k]->meanRaysTarget / (k < 3 ? Abar : Bbar);
            timingRun.lightPathCount = members[k]->lightPaths;
            timingRun.iterationCount = 1;
            runs.push_back(timingRun);
        }
        return recoverTimingSumsWithFixedCost(runs[0], runs[1], runs[2], runs[3], runs[4], Abar, Bbar);
    };
    ReplicatedSums sums;
    sums.value = sumsOf(-1);
    for (size_t b = 0; b < phases.front().leaveOut.size(); ++b)
        sums.replicates.push_back(sumsOf(static_cast<int>(b)));
    return sums;
}

}  // namespace bdpm::verify
