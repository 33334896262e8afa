#include "verify/experiment.h"

#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>

#include "ref/core/error.h"
#include "ref/io/coefficient_maps.h"
#include "ref/io/exr_io.h"
#include "ref/io/json.h"
#include "ref/io/run_schema.h"
#include "ref/io/timing_sums_json.h"
#include "ref/optimiser/paper_formulas.h"
#include "ref/optimiser/ray_rounding.h"
#include "verify/layout.h"

namespace bdpm::verify {
namespace {

std::string quote(const std::string& text) {
    std::string quoted = "'";
    for (char c : text) quoted += (c == '\'') ? std::string("'\\''") : std::string(1, c);
    return quoted + "'";
}

void makeFolder(const std::string& path) {
    std::string partial;
    std::stringstream parts(path);
    std::string part;
    if (!path.empty() && path[0] == '/') partial = "/";
    while (std::getline(parts, part, '/')) {
        if (part.empty()) continue;
        partial += part + "/";
        mkdir(partial.c_str(), 0755);
    }
}

// Calls bdpm, one numbered step at a time, with the elapsed time and an estimate of what is left: the
// planned seconds of the steps to come, scaled by how the steps done compared with their plan (so a busy
// machine, slower for every step alike, gets a longer estimate).
class Runner {
public:
    Runner(std::string bdpm, std::string log, std::vector<double> plannedSeconds)
        : bdpm_(std::move(bdpm)),
          log_(std::move(log)),
          planned_(std::move(plannedSeconds)),
          start_(Clock::now()) {}

    // Replaces the plan of the next step, once what it will cost is known.
    void planNext(double seconds) {
        if (step_ < planned_.size()) planned_[step_] = seconds;
    }

    int call(const std::string& what, const std::vector<std::string>& args) {
        const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
        std::string eta = "";
        double plannedDone = 0, plannedLeft = 0;
        for (size_t k = 0; k < planned_.size(); ++k) (k < step_ ? plannedDone : plannedLeft) += planned_[k];
        if (step_ > 0 && plannedDone > 0) {
            char text[64];
            std::snprintf(text, sizeof text, ", ~%.0f s left", plannedLeft * elapsed / plannedDone);
            eta = text;
        }
        ++step_;
        std::printf("bdpm-verify: step %zu of %zu, %.0f s elapsed%s: %s\n", step_, planned_.size(), elapsed,
                    eta.c_str(), what.c_str());
        std::fflush(stdout);
        std::string command = quote(bdpm_);
        for (const std::string& a : args) command += " " + quote(a);
        std::ofstream(log_, std::ios::app) << "$ " << command << "\n";
        const int status = std::system((command + " >> " + quote(log_) + " 2>&1").c_str());
        if (status != 0)
            std::fprintf(stderr, "bdpm-verify: %s failed (see %s)\n", what.c_str(), log_.c_str());
        return status == 0 ? 0 : 1;
    }

private:
    using Clock = std::chrono::steady_clock;
    std::string bdpm_, log_;
    std::vector<double> planned_;
    size_t step_ = 0;
    Clock::time_point start_;
};

// Rough CPU seconds of the work of a step, for the plan of the time left only (measured on this 2-core
// machine type; the Runner rescales them by what the first steps took).
constexpr double kCpuSecondsPerCameraPath = 0.8e-6, kCpuSecondsPerLightPath = 1e-6,
                 kCpuSecondsPerReferencePath = 1.5e-6, kSecondsPerOptimize = 0.2;
// The render set's members before the optimum is known: about this many times memberCpuSeconds each.
constexpr double kMemberBudgetShare = 1.6;

// The scene with the profile's resolution (the renderer's input; every other line unchanged).
void writeScene(const std::string& source, const std::string& target, int width, int height) {
    std::ifstream in(source);
    if (!in) throw InputError(source, 0, "cannot read the scene");
    std::ostringstream text;
    std::string line;
    bool replaced = false;
    while (std::getline(in, line)) {
        if (line.rfind("resolution", 0) == 0) {
            text << "resolution " << width << " " << height << "\n";
            replaced = true;
        } else {
            text << line << "\n";
        }
    }
    if (!replaced) throw InputError(source, 0, "no resolution line");
    writeFileAtomic(target, text.str());
}

void writeMap(const std::string& path, int width, int height, const std::vector<double>& rays) {
    ExrImage image;
    image.width = width;
    image.height = height;
    image.channels[run_schema::channel::kCameraRaysReal].assign(rays.begin(), rays.end());
    writeExr(path, image);
}

std::vector<double> toDouble(const std::vector<float>& values) { return {values.begin(), values.end()}; }

// The camera paths per iteration a rounding rule gives on average: what the render costs.
std::vector<double> expectedRays(const std::vector<double>& real, const std::string& rounding) {
    std::vector<double> rays(real);
    if (rounding == "paper")
        for (double& x : rays) x = paperRound(x);
    return rays;
}

}  // namespace

int runExperiment(const Profile& profile, const std::string& scene, const std::string& out,
                  const std::string& bdpmPath, unsigned seed) {
    makeFolder(out);
    // Every n_C that gets its own bdpm optimize: the union of the two sweeps.
    std::vector<double> sweep = profile.paperSweep;
    for (double n : profile.fractionalSweep)
        if (std::find(sweep.begin(), sweep.end(), n) == sweep.end()) sweep.push_back(n);
    // The plan of the steps in wall seconds: per radius two estimates, timing, the optimum, rms, relative and
    // exact, one optimize per n_C, the render set (its members' budgets once known), the converged render;
    // then the path-traced reference.
    const int pixels = profile.width * profile.height;
    const double estimateSeconds = profile.estimateIterations *
                                   (double(pixels) * profile.estimateCameraPaths * kCpuSecondsPerCameraPath +
                                    profile.estimateLightPaths * kCpuSecondsPerLightPath) /
                                   profile.threads;
    const double timingSeconds = 2.0 * profile.timingIterations *
                                 (pixels * profile.timingMeanRays * kCpuSecondsPerCameraPath +
                                  profile.timingLightPaths * kCpuSecondsPerLightPath) /
                                 profile.threads;
    const size_t memberGuess = 12 + 2 * sweep.size();
    std::vector<double> plan;
    for (size_t r = 0; r < profile.radii.size(); ++r) {
        plan.insert(plan.end(), {estimateSeconds, estimateSeconds, timingSeconds});
        plan.insert(plan.end(), 4 + sweep.size(), kSecondsPerOptimize);
        plan.push_back(memberGuess * kMemberBudgetShare * profile.memberCpuSeconds / profile.threads);
        plan.push_back(profile.convergedCpuSeconds / profile.threads);
    }
    plan.push_back(double(profile.referenceSamples) * pixels * kCpuSecondsPerReferencePath / profile.threads);
    Runner bdpm(bdpmPath, out + "/bdpm.log", plan);
    const std::string scenePath = out + "/" + kSceneCopy;
    writeScene(scene, scenePath, profile.width, profile.height);
    const std::string threads = std::to_string(profile.threads);
    unsigned nextSeed = seed * 1000u;
    auto seedArg = [&]() { return std::to_string(++nextSeed); };

    Json manifest = Json::object();
    manifest["profile"] = profile.name;
    manifest["scene"] = scene;
    manifest["seed"] = static_cast<int>(seed);
    manifest["radii"] = Json(profile.radii);
    manifest["paper_sweep"] = Json(profile.paperSweep);
    manifest["fractional_sweep"] = Json(profile.fractionalSweep);
    manifest["direct"] = profile.direct;
    manifest["pipeline"] = profile.pipeline;
    manifest["eps"] = profile.eps;

    for (double radius : profile.radii) {
        const std::string dir = radiusFolder(out, radius);
        const std::string at = " (R = " + number(radius) + ")";
        makeFolder(dir + "/" + kMaps);
        const std::vector<std::string> common = {"--radius",   number(radius),  "--bdd",     "1",
                                                 "--direct",   profile.direct,  "--threads", threads,
                                                 "--pipeline", profile.pipeline};
        auto with = [&](std::vector<std::string> args) {
            args.insert(args.end(), common.begin(), common.end());
            return args;
        };
        // Two independent estimates: the map is built from the first; the second predicts the noise, free of
        // the first's winner's curse (pixels whose coefficients came out low get few rays).
        for (const char* folder : {kEstimate, kEstimateCheck})
            if (bdpm.call(std::string("coefficients V, B, C into ") + folder + at,
                          with({"estimate", scenePath, "--out", dir + "/" + folder, "--iterations",
                                std::to_string(profile.estimateIterations), "--light-paths",
                                std::to_string(profile.estimateLightPaths), "--camera-paths",
                                std::to_string(profile.estimateCameraPaths), "--seed", seedArg()})))
                return 1;
        const std::string coeffs = dir + "/" + kEstimate + "/coeffs.exr";
        const std::string timingJson = dir + "/" + kTiming + "/timing.json";
        if (bdpm.call("time sums of the paper's section 5" + at,
                      with({"timing", scenePath, "--coeffs", coeffs, "--out", dir + "/" + kTiming,
                            "--iterations", std::to_string(profile.timingIterations), "--light-paths",
                            std::to_string(profile.timingLightPaths), "--mean-rays",
                            number(profile.timingMeanRays), "--smooth", std::to_string(profile.smoothRadius),
                            "--smooth-tolerance", number(profile.smoothTolerance), "--seed", seedArg()})))
            return 1;
        auto optimise = [&](const std::string& folder, double ncMin, double ncMax,
                            const std::vector<std::string>& extra = {}) {
            std::vector<std::string> args = {
                "optimize",          "--coeffs", coeffs,        "--timing", timingJson,    "--eps",
                number(profile.eps), "--nc-min", number(ncMin), "--nc-max", number(ncMax), "--out",
                dir + "/" + folder};
            args.insert(args.end(), extra.begin(), extra.end());
            return bdpm.call("optimal rays into " + folder + at, args);
        };
        if (optimise(kOptimal, profile.ncMin, profile.ncMax)) return 1;
        // Beyond the paper: the rays for the other errors, and the exact variant that keeps C.
        for (const char* objective : kObjectives)
            if (optimise(objectiveFolder(objective), profile.ncMin, profile.ncMax,
                         {"--objective", objective}))
                return 1;
        if (optimise(objectiveFolder(kExactMember), profile.ncMin, profile.ncMax, {"--exact"})) return 1;
        for (double n : sweep)
            if (optimise(optimiseFolder(n), n, n)) return 1;

        // What the renders will cost: (2) with the per-pixel times of timing.exr.
        const TimingSums sums = timingSumsFromJson(readJsonFile(timingJson), timingJson);
        const ExrImage timingMaps = readExr(dir + "/" + kTiming + "/timing.exr");
        const std::vector<double> tC =
            toDouble(timingMaps.channel(run_schema::channel::kCameraTime, "timing.exr"));
        const std::vector<double> tM =
            toDouble(timingMaps.channel(run_schema::channel::kMergeTime, "timing.exr"));
        auto iterationsFor = [&](double lightPaths, const std::vector<double>& rays, double cpuSeconds) {
            const double tau = std::max(1e-9, partialTimes(sums.tL, lightPaths, tC, tM, rays).total());
            const double batches = std::ceil(cpuSeconds / tau / run_schema::kVarianceBatches);
            return static_cast<int>(std::clamp(batches * run_schema::kVarianceBatches,
                                               double(profile.minIterations), double(profile.maxIterations)));
        };

        // The members of the render set, all with one seed: common random numbers make the differences
        // between them precise, and the batches of one index are independent of the others'.
        Json members = Json::array(), roles = Json::object();
        double setCpuSeconds = 0;  // the members' budgets: the plan of the render set's step
        // Members whose claims need the most precision (the optimum: claims 1, 2c, 7; n_C = 5 and its N_L
        // variants: claims 4a, 8; both roundings at the smallest n_C: claim 5b) get twice the CPU time of the
        // others.
        const std::vector<std::string> precise = {kOptimalMember,
                                                  paperMember(profile.paperSweep.front()),
                                                  paperMember(profile.fractionalSweep.front()),
                                                  fractionalMember(profile.fractionalSweep.front()),
                                                  lightPathVariant(profile.paperSweep.front(), false),
                                                  lightPathVariant(profile.paperSweep.front(), true)};
        auto addMember = [&](const std::string& name, double lightPaths, const std::string& mapPath,
                             const std::string& rounding, const std::string& role, double meanRays) {
            // The timing runs measure the sums and the fixed cost that every time claim uses: twice too, and
            // the run with few rays, whose intercept is the fixed cost, four times.
            const bool timingRun = name.rfind("timing_", 0) == 0;
            const double budget =
                profile.memberCpuSeconds *
                (name == kTimingFewRaysMember || name == kOptimalMember                          ? 4.0
                 : timingRun || std::find(precise.begin(), precise.end(), name) != precise.end() ? 2.0
                                                                                                 : 1.0);
            const ExrImage map = readExr(mapPath);
            const std::vector<double> real =
                toDouble(map.channel(run_schema::channel::kCameraRaysReal, mapPath));
            Json member = Json::object();
            member["name"] = name;
            member["light_paths"] = std::round(lightPaths);
            member["camera_map"] = mapPath;
            member["rounding"] = rounding;
            member["iterations"] =
                iterationsFor(std::round(lightPaths), expectedRays(real, rounding), budget);
            setCpuSeconds += budget;
            members.push(member);
            roles[name]["role"] = role;
            roles[name]["n_C"] = meanRays;
        };
        auto optimalOf = [&](double n) {
            return readJsonFile(dir + "/" + optimiseFolder(n) + "/optimal.json");
        };
        const Json optimal = readJsonFile(dir + "/" + kOptimal + "/optimal.json");
        addMember(kOptimalMember, optimal.at("light_paths").number(), dir + "/" + kOptimal + "/optimal.exr",
                  "paper", "the paper's optimum", optimal.at("n_C").number());
        for (double n : profile.paperSweep)
            addMember(paperMember(n), optimalOf(n).at("light_paths").number(),
                      dir + "/" + optimiseFolder(n) + "/optimal.exr", "paper", "paper sweep", n);
        for (double n : profile.fractionalSweep)
            addMember(fractionalMember(n), optimalOf(n).at("light_paths").number(),
                      dir + "/" + optimiseFolder(n) + "/optimal.exr", "fractional", "fractional sweep", n);
        // The smallest n_C's map with the paper's rounding too (claim 5b: what rounding costs in time).
        const double smallest = profile.fractionalSweep.front();
        addMember(paperMember(smallest), optimalOf(smallest).at("light_paths").number(),
                  dir + "/" + optimiseFolder(smallest) + "/optimal.exr", "paper",
                  "paper rounding at the smallest n_C", smallest);
        // N_L*/3 and 3 N_L* at the ends of the paper's sweep, each with the map (5) for that N_L.
        const ExrImage coeffImage = readExr(coeffs);
        const SmoothingSettings smoothing = smoothingFromJson(readJsonFile(timingJson), timingJson);
        const std::vector<double> A = smoothedCoefficient(coeffImage, "V", smoothing, coeffs);
        const std::vector<double> B = smoothedCoefficient(coeffImage, "B", smoothing, coeffs);
        for (double n : {profile.paperSweep.front(), profile.paperSweep.back()})
            for (bool triple : {false, true}) {
                const double nl = std::max(
                    1.0, std::round(optimalOf(n).at("light_paths").number() * (triple ? 3.0 : 1.0 / 3.0)));
                const std::string name = lightPathVariant(n, triple);
                const std::string path = dir + "/" + kMaps + "/" + name + ".exr";
                writeMap(path, profile.width, profile.height, cameraRayMap(A, B, nl, n).rays);
                addMember(name, nl, path, "paper", triple ? "3 N_L*" : "N_L*/3", n);
            }
        // The uniform baseline with the optimum's N_L and mean rays; the common default of one path per
        // pixel.
        const double uniformRays = std::max(1.0, std::round(optimal.at("mean_N_C_paper_rounding").number()));
        // Beyond the paper: each choice of rays with the paper's rounding and with fractional allocation.
        const std::string optimalMap = dir + "/" + kOptimal + "/optimal.exr";
        addMember(fractionalOf(kOptimalMember), optimal.at("light_paths").number(), optimalMap, "fractional",
                  "the paper's optimum, fractional allocation", optimal.at("n_C").number());
        for (const std::string& objective : {std::string(kObjectives[0]), std::string(kObjectives[1])}) {
            const Json chosen = readJsonFile(dir + "/" + objectiveFolder(objective) + "/optimal.json");
            const std::string map = dir + "/" + objectiveFolder(objective) + "/optimal.exr";
            for (const bool fractional : {false, true})
                addMember(fractional ? fractionalOf(objective) : objective, chosen.at("light_paths").number(),
                          map, fractional ? "fractional" : "paper",
                          "the rays chosen for the " + objective + " error", chosen.at("n_C").number());
        }
        const Json exact = readJsonFile(dir + "/" + objectiveFolder(kExactMember) + "/optimal.json");
        addMember(kExactMember, exact.at("light_paths").number(),
                  dir + "/" + objectiveFolder(kExactMember) + "/optimal.exr", "paper",
                  "the exact variant of (5), with C", exact.at("n_C").number());
        const std::string uniformPath = dir + "/" + kMaps + "/uniform.exr";
        writeMap(uniformPath, profile.width, profile.height, std::vector<double>(pixels, uniformRays));
        addMember(kUniformMember, optimal.at("light_paths").number(), uniformPath, "paper",
                  "uniform baseline", uniformRays);
        const std::string defaultPath = dir + "/" + kMaps + "/default.exr";
        writeMap(defaultPath, profile.width, profile.height, std::vector<double>(pixels, 1.0));
        addMember(kDefaultMember, pixels, defaultPath, "paper", "1 path per pixel, N_L = pixels", 1.0);
        // The section-5 timing runs again, interleaved with the renders, so (9) meets the renders' clock.
        const Json timing = readJsonFile(timingJson);
        const double lowLightPaths = timing.at("light_paths_low").number();
        for (char coefficient : {'A', 'B'}) {
            const std::vector<double>& X = coefficient == 'A' ? A : B;
            double mean = 0;
            for (double x : X) mean += std::max(0.0, x) / pixels;
            std::vector<double> rays(pixels);
            for (int p = 0; p < pixels; ++p) rays[p] = profile.timingMeanRays * std::max(0.0, X[p]) / mean;
            const std::string path = dir + "/" + kMaps + "/" + timingMember(coefficient, false) + ".exr";
            writeMap(path, profile.width, profile.height, rays);
            addMember(timingMember(coefficient, false), profile.timingLightPaths, path, "stochastic",
                      std::string("timing run, N_C = k ") + coefficient, profile.timingMeanRays);
            addMember(timingMember(coefficient, true), lowLightPaths, path, "stochastic",
                      std::string("timing run at low N_L, N_C = k ") + coefficient, profile.timingMeanRays);
            if (coefficient != 'A') continue;
            // A quarter of the A-run's rays: the intercept in k is the fixed cost of an iteration.
            for (double& x : rays) x *= kFewRaysFraction;
            const std::string fewPath = dir + "/" + kMaps + "/" + kTimingFewRaysMember + ".exr";
            writeMap(fewPath, profile.width, profile.height, rays);
            addMember(kTimingFewRaysMember, profile.timingLightPaths, fewPath, "stochastic",
                      "timing run with a quarter of the rays, N_C = k A / 4",
                      profile.timingMeanRays * kFewRaysFraction);
        }
        Json set = Json::object();
        set["members"] = members;
        set["roles"] = roles;
        const std::string setPath = dir + "/" + kSetFile;
        writeFileAtomic(setPath, set.dump() + "\n");
        bdpm.planNext(setCpuSeconds / profile.threads);
        if (bdpm.call("render set of " + std::to_string(members.size()) + " interleaved renders" + at,
                      with({"render-set", scenePath, "--set", setPath, "--out", dir + "/" + kRenders,
                            "--seed", seedArg()})))
            return 1;
        // The noise reference: a long render of the optimal rays with its own seed.
        const std::vector<double> optimalRays =
            expectedRays(toDouble(readExr(dir + "/" + kOptimal + "/optimal.exr")
                                      .channel(run_schema::channel::kCameraRaysReal, "optimal.exr")),
                         "paper");
        if (bdpm.call("converged render of the optimal rays" + at,
                      with({"render", scenePath, "--out", dir + "/" + kConverged, "--camera-map",
                            dir + "/" + kOptimal + "/optimal.exr", "--light-paths",
                            number(optimal.at("light_paths").number()), "--iterations",
                            std::to_string(iterationsFor(optimal.at("light_paths").number(), optimalRays,
                                                         profile.convergedCpuSeconds)),
                            "--seed", seedArg()})))
            return 1;
    }
    if (bdpm.call("path-traced reference", {"reference", scenePath, "--out", out + "/" + kReference,
                                            "--samples", std::to_string(profile.referenceSamples), "--seed",
                                            std::to_string(seed), "--threads", threads}))
        return 1;
    writeFileAtomic(out + "/" + kManifest, manifest.dump() + "\n");
    std::printf("bdpm-verify: run complete in %s\n", out.c_str());
    return 0;
}

}  // namespace bdpm::verify
