#include "tests/verify_fixture.h"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <random>
#include <stdexcept>

#include "ref/io/coefficient_maps.h"
#include "ref/io/exr_io.h"
#include "ref/io/json.h"
#include "ref/io/run_schema.h"
#include "ref/io/timing_sums_json.h"
#include "ref/optimiser/objectives.h"
#include "ref/optimiser/optimiser.h"
#include "ref/optimiser/ray_rounding.h"
#include "verify/layout.h"

namespace bdpm::fixture {
namespace {

using namespace run_schema;

// Regions of the 32x32 image: the ceiling on top, the floor below, the walls and the small box between.
enum Region { kFloor = 0, kCeiling = 1, kWalls = 2, kSmallBox = 3 };
const char* const kRegionNames[] = {"floor", "ceiling", "walls", "smallbox"};

// What one camera path of a region does (its counted work) and what each unit of work costs.
struct RegionWork {
    double V, B, luminance;
    double rays, shadowRays, queries, testedPerLightPath;  // per camera path; tested per query and light path
};
const RegionWork kWork[] = {
    {200, 0.30, 0.08, 2.0, 1.0, 1.0, 3.4e-3},   // floor
    {400, 0.01, 0.05, 1.8, 0.7, 0.8, 1.5e-3},   // ceiling: V dominates, few rays from (5)
    {200, 0.40, 0.10, 2.0, 0.95, 1.0, 3.0e-3},  // walls
    {2, 0.001, 0.03, 1.9, 0.9, 0.95,
     2.5e-3},  // small box: little noise, rounded up to 1 ray even at n_C = 50
};
constexpr double kRayCost = 2.5e-7, kShadowCost = 1e-7, kQueryCost = 1.5e-7, kTestCost = 5e-8;

void makeDir(const std::string& path) { mkdir(path.c_str(), 0755); }

double paperMean(const std::vector<double>& x) {
    double sum = 0;
    for (double v : x) sum += paperRound(v);
    return sum / static_cast<double>(x.size());
}

// The member's truth: variance and time per iteration, from the rays it uses.
void evaluate(RadiusData& d, Member& m) {
    const size_t pixels = d.V.size();
    m.variance.assign(pixels, 0.0);
    double cameraPaths = 0, rays = 0, shadows = 0, queries = 0, tested = 0, camera = 0, merge = 0;
    for (size_t p = 0; p < pixels; ++p) {
        const double u = m.used[p];
        const RegionWork& w = kWork[static_cast<int>(d.objectId[p])];
        if (u > 0)
            m.variance[p] = d.V[p] / (m.lightPaths * u) + (1 - 1 / m.lightPaths) * d.B[p] / u +
                            std::max(0.0, 1 - 1 / u) * d.C[p] / m.lightPaths;  // [Eq. (D)]
        cameraPaths += u;
        rays += u * w.rays;
        shadows += u * w.shadowRays;
        queries += u * w.queries;
        tested += u * w.queries * w.testedPerLightPath * m.lightPaths;
        camera += u * d.tC[p];
        merge += u * (d.query[p] + m.lightPaths * d.tM[p]);  // [Eq. (2), with the per-query cost]
    }
    m.cpuLight = d.fixedLightTime + d.lightPathTime * m.lightPaths;
    m.cpuCamera = d.fixedCameraTime + camera;
    m.cpuMerge = merge;
    const double counters[5] = {cameraPaths, rays, shadows, queries, tested};
    std::copy(counters, counters + 5, m.counters);
}

Member makeMember(RadiusData& d, const std::string& name, double lightPaths,
                  const std::vector<double>& target, const std::string& rounding, const std::string& role,
                  double meanRays, int iterations) {
    Member m;
    m.name = name;
    m.rounding = rounding;
    m.role = role;
    m.lightPaths = std::round(lightPaths);
    m.meanRays = meanRays;
    m.target = target;
    m.used = target;
    if (rounding == "paper")
        for (double& u : m.used) u = paperRound(u);
    m.iterations = iterations;
    evaluate(d, m);
    return m;
}

RadiusData makeRadius(const RunOptions& options, double radius, double varianceScale) {
    RadiusData d;
    d.radius = radius;
    const int n = options.size;
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
            const Region region = y < n / 4         ? kCeiling
                                  : y >= 3 * n / 4  ? kFloor
                                  : x < 11 * n / 16 ? kWalls
                                                    : kSmallBox;
            const RegionWork& w = kWork[region];
            // Within each region the coefficients vary by a factor ~20, so that uniform rays are
            // inhomogeneous and the rms rays, which let the hardest pixels be noisier, lose on the worst
            // pixels (as in the Cornell box, where the coefficients span orders of magnitude).
            const double pattern = std::exp(1.5 * std::sin(0.7 * x) * std::cos(0.5 * y));
            d.objectId.push_back(static_cast<float>(region));
            d.V.push_back(varianceScale * w.V * pattern);
            d.B.push_back(w.B * pattern);
            // With lightTerm, C/N_L is about a tenth of (D) in a 4x4 patch of the walls at n_C = 5.
            const bool patch = region == kWalls && y >= n / 2 - 2 && y < n / 2 + 2 && x >= 4 && x < 8;
            d.C.push_back(options.lightTerm && patch ? 20.0 : 0.0);
            d.luminance.push_back(w.luminance);
            d.tC.push_back(kRayCost * w.rays + kShadowCost * w.shadowRays + kQueryCost * w.queries);
            d.query.push_back(0.0);  // bdpm timing moves the per-query cost into t_C(p)
            d.tM.push_back(kTestCost * w.queries * w.testedPerLightPath);
        }
    d.checkScale.assign(d.V.size(), 1.0);
    d.checkLightTermScale.assign(d.V.size(), 1.0);
    // The truth's time sums [Sec. 5]: A = V.
    d.sums.tL = d.lightPathTime;
    for (size_t p = 0; p < d.V.size(); ++p) {
        d.sums.Abar += d.V[p] / d.V.size();
        d.sums.Bbar += d.B[p] / d.V.size();
        d.sums.hatAtC += d.V[p] * d.tC[p];
        d.sums.hatAtM += d.V[p] * d.tM[p];
        d.sums.hatBtC += d.B[p] * d.tC[p];
        d.sums.hatBtM += d.B[p] * d.tM[p];
    }
    return d;
}

void addMembers(RadiusData& d, int size) {
    using namespace verify;
    const int pixels = size * size;
    const std::vector<double> none;
    auto optimum = [&](double ncMin, double ncMax) {
        return optimise(d.V, d.B, none, d.sums, 0.1, ncMin, ncMax, false);
    };
    auto add = [&](const std::string& name, double lightPaths, const std::vector<double>& target,
                   const std::string& rounding, const std::string& role, double meanRays,
                   int iterations = 256) {
        d.members.push_back(makeMember(d, name, lightPaths, target, rounding, role, meanRays, iterations));
    };
    const OptimalRays best = optimum(5, 50);
    add(kOptimalMember, double(best.lightPathCount), best.cameraRayMap, "paper", "the paper's optimum",
        best.meanCameraRays);
    for (double n : {5.0, 10.0, 20.0, 50.0}) {
        const OptimalRays at = optimum(n, n);
        add(paperMember(n), double(at.lightPathCount), at.cameraRayMap, "paper", "paper sweep", n);
    }
    for (double n : {0.5, 1.0, 2.0, 5.0, 50.0}) {
        const OptimalRays at = optimum(n, n);
        add(fractionalMember(n), double(at.lightPathCount), at.cameraRayMap, "fractional", "fractional sweep",
            n, 1024);
        if (n == 0.5)  // the smallest n_C with the paper's rounding too (claim 5b)
            add(paperMember(n), double(at.lightPathCount), at.cameraRayMap, "paper",
                "paper rounding at the smallest n_C", n, 1024);
    }
    for (double n : {5.0, 50.0})
        for (bool triple : {false, true}) {
            const double nl =
                std::max(1.0, std::round(double(optimum(n, n).lightPathCount) * (triple ? 3.0 : 1.0 / 3.0)));
            add(lightPathVariant(n, triple), nl, cameraRayMap(d.V, d.B, nl, n).rays, "paper",
                triple ? "3 N_L*" : "N_L*/3", n);
        }
    // Beyond the paper: the rays of the other objectives, each with both roundings, and the exact variant.
    add(fractionalOf(kOptimalMember), double(best.lightPathCount), best.cameraRayMap, "fractional",
        "the paper's optimum, fractional allocation", best.meanCameraRays);
    ObjectiveInputs inputs{d.V, d.B, d.C, d.luminance, d.sums, PixelTimes{d.tC, d.tM}};
    for (const char* name : kObjectives) {
        ObjectiveSettings settings;
        settings.objective = parseObjective(name);
        const OptimalRays chosen = optimiseForObjective(inputs, settings).rays;
        for (const bool fractional : {false, true})
            add(fractional ? fractionalOf(name) : name, double(chosen.lightPathCount), chosen.cameraRayMap,
                fractional ? "fractional" : "paper", std::string("the rays for ") + name,
                chosen.meanCameraRays);
    }
    const OptimalRays exact = optimise(d.V, d.B, d.C, d.sums, 0.1, 5, 50, true);
    add(kExactMember, double(exact.lightPathCount), exact.cameraRayMap, "paper", "the exact variant",
        exact.meanCameraRays);
    const double uniformRays = std::max(1.0, std::round(paperMean(best.cameraRayMap)));
    add(kUniformMember, double(best.lightPathCount), std::vector<double>(pixels, uniformRays), "paper",
        "uniform baseline", uniformRays);
    add(kDefaultMember, pixels, std::vector<double>(pixels, 1.0), "paper", "1 path per pixel", 1.0);
    for (char coefficient : {'A', 'B'}) {
        const std::vector<double>& X = coefficient == 'A' ? d.V : d.B;
        double mean = 0;
        for (double x : X) mean += x / pixels;
        std::vector<double> rays(pixels);
        for (int p = 0; p < pixels; ++p) rays[p] = 10 * X[p] / mean;
        add(timingMember(coefficient, false), 10000, rays, "stochastic", "timing run", 10);
        add(timingMember(coefficient, true), 1000, rays, "stochastic", "timing run, low N_L", 10);
        if (coefficient != 'A') continue;
        for (double& x : rays) x *= kFewRaysFraction;
        add(kTimingFewRaysMember, 10000, rays, "stochastic", "timing run, few rays", 10 * kFewRaysFraction);
    }
}

ExrImage image(int size) {
    ExrImage result;
    result.width = result.height = size;
    return result;
}

void put(ExrImage& target, const std::string& name, const std::vector<double>& values) {
    target.channels[name].assign(values.begin(), values.end());
}

Json objectsJson() {
    Json objects = Json::array();
    for (const char* name : kRegionNames) objects.push(name);
    return objects;
}

// A render folder: render.exr, render.json, checkpoints.exr.
void writeRender(const std::string& dir, const Member& m, const RadiusData& d, const RunOptions& options,
                 std::mt19937_64& random, double seed, bool converged = false) {
    makeDir(dir);
    std::normal_distribution<double> normal;
    const size_t pixels = m.variance.size();
    ExrImage exr = image(options.size);
    std::vector<double> stderrOfMean(pixels), iterations(pixels, m.iterations);
    for (size_t p = 0; p < pixels; ++p) stderrOfMean[p] = std::sqrt(m.variance[p] / m.iterations);
    for (int b = 0; b < kVarianceBatches; ++b) {
        std::vector<double> batch(pixels);
        // Log-normal noise of mean 1: a batch variance is never negative.
        for (size_t p = 0; p < pixels; ++p)
            batch[p] = m.variance[p] * std::exp(options.batchNoise * normal(random) -
                                                0.5 * options.batchNoise * options.batchNoise);
        put(exr, channel::varianceBatch(b), batch);
    }
    // Checkpoints after 1, 2, 4, ... iterations: the truth plus noise of the variance over the iterations.
    ExrImage checkpoints = image(options.size);
    Json checkpointList = Json::array();
    const double cpu = m.cpuLight + m.cpuCamera + m.cpuMerge;
    std::vector<double> mean(pixels);
    for (int n = 1;; n = std::min(2 * n, m.iterations)) {
        // The converged reference is taken as converged: its image is the truth.
        for (size_t p = 0; p < pixels; ++p)
            mean[p] = d.luminance[p] + (converged ? 0.0 : std::sqrt(m.variance[p] / n) * normal(random));
        put(checkpoints, channel::checkpointMean(n), mean);
        Json entry = Json::object();
        entry[key::kCheckpointIterations] = n;
        entry[key::kCheckpointCpuSeconds] = n * cpu;
        entry[key::kCheckpointPhaseSeconds] = n * cpu;
        entry[key::kCheckpointWallSeconds] = n * cpu / 2;
        checkpointList.push(entry);
        if (n == m.iterations) break;
    }
    put(exr, channel::kMean, mean);
    put(exr, channel::kVariance, m.variance);
    put(exr, channel::kMeanStderr, stderrOfMean);
    put(exr, channel::kCameraPaths, m.used);
    put(exr, channel::kCameraPathsTarget, m.target);
    put(exr, channel::kIterations, iterations);
    exr.channels[channel::kObjectId] = d.objectId;
    writeExr(dir + "/" + file::kRenderExr, exr);
    writeExr(dir + "/" + file::kCheckpointsExr, checkpoints);
    Json records = Json::array();
    for (int k = 0; k < m.iterations; ++k) {
        Json it = Json::object();
        auto noisy = [&](double t) {
            return t *
                   std::exp(options.timeNoise * normal(random) - 0.5 * options.timeNoise * options.timeNoise);
        };
        const double light = noisy(m.cpuLight), camera = noisy(m.cpuCamera), merge = noisy(m.cpuMerge);
        it[key::kIteration] = k;
        it[key::kLightCpuSeconds] = light, it[key::kLightSeconds] = light;
        it[key::kCameraCpuSeconds] = camera, it[key::kCameraSeconds] = camera;
        it[key::kMergeCpuSeconds] = merge, it[key::kMergeSeconds] = merge;
        it[key::kWallSeconds] = (light + camera + merge) / 2;
        const char* counters[] = {key::kCameraPathCount, key::kCameraRays, key::kShadowRays, key::kQueries,
                                  key::kPhotonsTested};
        for (int c = 0; c < 5; ++c) it[counters[c]] = m.counters[c];
        records.push(it);
    }
    Json json = Json::object();
    json[key::kCommand] = "render";
    json[key::kMemberName] = m.name;
    json[key::kParameters][key::kScene] = "OUT/" + std::string(verify::kSceneCopy);
    json[key::kParameters][key::kLightPaths] = m.lightPaths;
    json[key::kParameters][key::kRadiusFraction] = d.radius;
    json[key::kParameters][key::kSeed] = seed;
    json[key::kParameters][key::kRounding] = m.rounding;
    double targetSum = 0;
    for (double x : m.target) targetSum += x;
    json[key::kParameters][key::kMeanCameraRaysTarget] = targetSum / static_cast<double>(pixels);
    json[key::kCameraMap] = std::string(verify::kMaps) + "/" + m.name + ".exr";
    json[key::kIterationsDone] = m.iterations;
    json[key::kInterrupted] = false;
    json[key::kIterationRecords] = records;
    json[key::kCheckpoints] = checkpointList;
    json[key::kObjects] = objectsJson();
    writeFileAtomic(dir + "/" + file::kRenderJson, json.dump());
}

void writeCoefficients(const std::string& dir, const RadiusData& d, int size, bool check) {
    makeDir(dir);
    ExrImage exr = image(size);
    std::vector<double> V(d.V), B(d.B), C(d.C);
    if (check)
        for (size_t p = 0; p < V.size(); ++p) {
            V[p] *= d.checkScale[p];
            B[p] *= d.checkScale[p];
            C[p] *= d.checkLightTermScale[p];
        }
    auto percent = [](std::vector<double> values) {
        for (double& v : values) v *= 0.01;
        return values;
    };
    put(exr, channel::kV, V), put(exr, channel::kB, B), put(exr, channel::kC, C);
    put(exr, channel::standardError(channel::kV), percent(V));
    put(exr, channel::standardError(channel::kB), percent(B));
    put(exr, channel::standardError(channel::kC), percent(C));
    exr.channels[channel::kObjectId] = d.objectId;
    writeExr(dir + "/" + file::kCoeffsExr, exr);
}

void writeOptimal(const std::string& dir, const RadiusData& d, double ncMin, double ncMax) {
    makeDir(dir);
    const OptimalRays rays = optimise(d.V, d.B, {}, d.sums, 0.1, ncMin, ncMax, false);
    Json json = Json::object();
    json[key::kMeanCameraRays] = rays.meanCameraRays;
    json[key::kLightPaths] = static_cast<double>(rays.lightPathCount);
    json[key::kLightPathsReal] = rays.lightPathsReal;
    json[key::kMeanCameraRaysPaperRounding] = paperMean(rays.cameraRayMap);
    json[key::kSigmaPredicted] = rays.sigmaPredicted;
    json[key::kSigmaInf] = rays.sigmaInf;
    writeFileAtomic(dir + "/" + file::kOptimalJson, json.dump());
}

}  // namespace

Member& RadiusData::member(const std::string& name) {
    for (Member& m : members)
        if (m.name == name) return m;
    throw std::logic_error("fixture: no member " + name);
}

Run makeRun(const RunOptions& options) {
    Run run;
    run.options = options;
    run.radii.push_back(makeRadius(options, 0.0083, 1.0));
    // The smaller radius: fewer photons per query, more variance per merged pair.
    if (options.twoRadii) run.radii.push_back(makeRadius(options, 0.0015, 5.0));
    for (RadiusData& d : run.radii) addMembers(d, options.size);
    return run;
}

void writeRun(const Run& run, const std::string& out) {
    using namespace verify;
    std::system(("rm -rf '" + out + "'").c_str());
    makeDir(out);
    std::mt19937_64 random(run.options.seed);
    std::vector<double> radii;
    for (const RadiusData& d : run.radii) {
        radii.push_back(d.radius);
        const std::string dir = radiusFolder(out, d.radius);
        makeDir(dir);
        writeCoefficients(dir + "/" + kEstimate, d, run.options.size, false);
        writeCoefficients(dir + "/" + kEstimateCheck, d, run.options.size, true);
        makeDir(dir + "/" + kTiming);
        Json timing = Json::object();
        addTimingSums(timing, d.sums);
        addSmoothing(timing, SmoothingSettings());
        timing[key::kLightPathsLow] = 1000;
        writeFileAtomic(dir + "/" + kTiming + "/" + file::kTimingJson, timing.dump());
        ExrImage timingMaps = image(run.options.size);
        put(timingMaps, channel::kCameraTime, d.tC);
        put(timingMaps, channel::kMergeTime, d.tM);
        writeExr(dir + "/" + kTiming + "/" + file::kTimingExr, timingMaps);
        writeOptimal(dir + "/" + kOptimal, d, 5, 50);
        for (double n : {0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0})
            writeOptimal(dir + "/" + optimiseFolder(n), d, n, n);
        Json members = Json::array(), roles = Json::object();
        makeDir(dir + "/" + kRenders);
        for (const Member& m : d.members) {
            Json member = Json::object();
            member["name"] = m.name;
            member["light_paths"] = m.lightPaths;
            member["camera_map"] = std::string(kMaps) + "/" + m.name + ".exr";
            member["rounding"] = m.rounding;
            member["iterations"] = m.iterations;
            members.push(member);
            roles[m.name]["role"] = m.role;
            roles[m.name]["n_C"] = m.meanRays;
            writeRender(dir + "/" + kRenders + "/" + m.name, m, d, run.options, random, 7);
        }
        Json set = Json::object();
        set["members"] = members;
        set["roles"] = roles;
        writeFileAtomic(dir + "/" + kSetFile, set.dump());
        Member converged = d.members.front();
        converged.iterations = 512;
        writeRender(dir + "/" + kConverged, converged, d, run.options, random, 8, true);
    }
    Json manifest = Json::object();
    manifest["profile"] = "synthetic";
    manifest["scene"] = "synthetic";
    manifest["seed"] = static_cast<int>(run.options.seed);
    manifest["radii"] = Json(radii);
    manifest["paper_sweep"] = Json(std::vector<double>{5, 10, 20, 50});
    manifest["fractional_sweep"] = Json(std::vector<double>{0.5, 1, 2, 5, 50});
    manifest["eps"] = 0.1;
    writeFileAtomic(out + "/" + kManifest, manifest.dump());
}

void scaleVariance(Member& member, double factor) {
    for (double& v : member.variance) v *= factor;
}

void scaleTime(Member& member, double factor) {
    member.cpuLight *= factor;
    member.cpuCamera *= factor;
    member.cpuMerge *= factor;
}

}  // namespace bdpm::fixture
