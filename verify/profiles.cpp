// `bdpm-verify run`: the experiment of METHOD.md section 10 as a sequence of bdpm calls.
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>

#include "ref/core/error.h"
#include "ref/optimiser/paper_formulas.h"
#include "ref/optimiser/ray_rounding.h"
#include "verify/verify.h"

namespace bdpm {
namespace verify {
namespace {

std::string quote(const std::string& text) {
    std::string quoted = "'";
    for (char c : text) quoted += (c == '\'') ? std::string("'\\''") : std::string(1, c);
    return quoted + "'";
}

std::string number(double value) {
    std::ostringstream text;
    text.precision(10);
    text << value;
    return text.str();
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

struct Runner {
    std::string bdpm;
    std::string log;
    int call(const std::vector<std::string>& args) const {
        std::string command = quote(bdpm);
        for (const std::string& a : args) command += " " + quote(a);
        std::cout << "bdpm-verify: " << command << std::endl;
        const int status = std::system((command + " >> " + quote(log) + " 2>&1").c_str());
        if (status != 0) std::cerr << "bdpm-verify: bdpm failed (see " << log << ")" << std::endl;
        return status == 0 ? 0 : 1;
    }
};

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

// Iterations so that a render takes about the budget: tau from (2) with the direct per-pixel times.
int iterationsFor(const Profile& profile, double budget, const TimingSums& sums, const ExrImage& timing,
                  double lightPaths, const std::vector<double>& rays) {
    const std::vector<float>& tC = timing.channel("t_C", "timing.exr");
    const std::vector<float>& tM = timing.channel("t_M", "timing.exr");
    const PartialTimes tau = partialTimes(sums.tL, lightPaths, std::vector<double>(tC.begin(), tC.end()),
                                          std::vector<double>(tM.begin(), tM.end()), rays);
    const double wall = tau.total() / std::max(1, profile.threads);
    const double k = budget / std::max(wall, 1e-9);
    return static_cast<int>(std::clamp(k, double(profile.minIterations), double(profile.maxIterations)));
}

std::vector<double> paperRounded(const std::vector<float>& rays) {
    std::vector<double> rounded(rays.size());
    for (size_t i = 0; i < rays.size(); ++i) rounded[i] = paperRound(rays[i]);
    return rounded;
}

}  // namespace

int runExperiment(const Profile& profile, const std::string& scene, const std::string& out,
                  const std::string& bdpmPath, unsigned seed) {
    makeFolder(out);
    Runner bdpm{bdpmPath, out + "/bdpm.log"};
    const std::string scenePath = out + "/scene.scene";
    writeScene(scene, scenePath, profile.width, profile.height);
    const std::string threads = std::to_string(profile.threads);
    unsigned nextSeed = seed * 1000u;
    auto seedArg = [&]() { return std::to_string(++nextSeed); };

    Json manifest = Json::object();
    manifest["profile"] = profile.name;
    manifest["scene"] = scene;
    manifest["seed"] = static_cast<int>(seed);
    manifest["radii"] = Json(profile.radii);
    manifest["sweep"] = Json(profile.sweep);
    manifest["direct"] = profile.direct;
    manifest["smooth"] = profile.smoothRadius;
    manifest["smooth_tolerance"] = profile.smoothTolerance;
    const double pixels = double(profile.width) * profile.height;

    for (double radius : profile.radii) {
        const std::string dir = radiusFolder(out, radius);
        makeFolder(dir);
        const std::string r = number(radius);
        const std::vector<std::string> common = {"--radius",     r,           "--bdd", "1", "--direct",
                                                 profile.direct, "--threads", threads};
        auto with = [&](std::vector<std::string> args) {
            args.insert(args.end(), common.begin(), common.end());
            return args;
        };
        if (bdpm.call(with({"estimate", scenePath, "--out", dir + "/estimate", "--iterations",
                            std::to_string(profile.estimateIterations), "--light-paths",
                            std::to_string(profile.estimateLightPaths), "--camera-paths",
                            std::to_string(profile.estimateCameraPaths), "--seed", seedArg()})))
            return 1;
        // An independent estimate for the predictions: the map is built from the first one, and its noise
        // would otherwise select pixels whose coefficients were underestimated (a winner's-curse bias).
        if (bdpm.call(with({"estimate", scenePath, "--out", dir + "/estimate_check", "--iterations",
                            std::to_string(profile.estimateIterations), "--light-paths",
                            std::to_string(profile.estimateLightPaths), "--camera-paths",
                            std::to_string(profile.estimateCameraPaths), "--seed", seedArg()})))
            return 1;
        auto timing = [&](const std::string& folder) {
            return bdpm.call(
                with({"timing", scenePath, "--coeffs", dir + "/estimate/coeffs.exr", "--out",
                      dir + "/" + folder, "--iterations", std::to_string(profile.timingIterations),
                      "--light-paths", "10000", "--smooth", std::to_string(profile.smoothRadius),
                      "--smooth-tolerance", number(profile.smoothTolerance), "--seed", seedArg()}));
        };
        if (timing("timing")) return 1;
        const std::string coeffs = dir + "/estimate/coeffs.exr", timingJson = dir + "/timing/timing.json";
        if (bdpm.call({"optimize", "--coeffs", coeffs, "--timing", timingJson, "--eps", "0.1", "--nc-min",
                       "5", "--nc-max", "50", "--out", dir + "/optimal"}))
            return 1;
        const TimingSums sums = readSums(timingJson);
        const ExrImage timingExr = loadExrChecked(dir + "/timing/timing.exr", {"t_C", "t_M"});
        const ExrImage coeffImage = loadExrChecked(coeffs, {"V", "B"});
        const Json optimal = loadJsonChecked(dir + "/optimal/optimal.json");
        const double lightPaths = optimal.at("light_paths").number();
        const double meanRays = optimal.at("n_C").number();
        const ExrImage optimalMap = loadExrChecked(dir + "/optimal/optimal.exr", {"N_C_real"});
        const std::vector<double> optimalRays = paperRounded(optimalMap.channel("N_C_real", "optimal.exr"));

        // The renders compared with each other, for their timing replicates (timeReplicateName).
        struct Compared {
            std::string name;
            double lightPaths;
            std::vector<std::string> rays;
            int iterations;
        };
        std::vector<Compared> compared;
        auto renderCall = [&](const std::string& folder, int k, double nl,
                              const std::vector<std::string>& rays) {
            std::vector<std::string> args = {
                "render",       scenePath,         "--out",         dir + "/" + folder,
                "--iterations", std::to_string(k), "--light-paths", number(std::round(nl)),
                "--seed",       seedArg()};
            args.insert(args.end(), rays.begin(), rays.end());
            return bdpm.call(with(args));
        };
        auto render = [&](const std::string& name, double nl, const std::vector<std::string>& rays,
                          const std::vector<double>& raysForTime, double budget) {
            const int k = iterationsFor(profile, budget, sums, timingExr, nl, raysForTime);
            if (name != "render_converged") compared.push_back({name, nl, rays, k});
            return renderCall(name, k, nl, rays);
        };
        // The optimal rays, then the sweep of n_C, each with its own N_L*(n_C) and map (5).
        if (render("render_optimal", lightPaths, {"--camera-map", dir + "/optimal/optimal.exr"}, optimalRays,
                   profile.renderBudgetSeconds))
            return 1;
        for (double n : profile.sweep) {
            const std::string opt = dir + "/opt_" + sweepName(n);
            if (bdpm.call({"optimize", "--coeffs", coeffs, "--timing", timingJson, "--eps", "0.1", "--nc-min",
                           number(n), "--nc-max", number(n), "--out", opt}))
                return 1;
            const double nl = loadJsonChecked(opt + "/optimal.json").at("light_paths").number();
            const ExrImage map = loadExrChecked(opt + "/optimal.exr", {"N_C_real"});
            if (render("render_" + sweepName(n), nl, {"--camera-map", opt + "/optimal.exr"},
                       paperRounded(map.channel("N_C_real", "optimal.exr")), profile.renderBudgetSeconds))
                return 1;
        }
        // N_L at a third and three times N_L*, each with the map (5) for that N_L and the same n_C.
        const ChosenCoefficients chosen = chosenCoefficients(coeffImage, coeffs, timingJson);
        for (const auto& variant : {std::make_pair(std::string("nl_third"), 1.0 / 3.0),
                                    std::make_pair(std::string("nl_triple"), 3.0)}) {
            const double nl = std::max(1.0, std::round(lightPaths * variant.second));
            const CameraRayMap map = cameraRayMap(chosen.A, chosen.B, nl, meanRays);
            ExrImage mapImage;
            mapImage.width = coeffImage.width;
            mapImage.height = coeffImage.height;
            mapImage.channels["N_C_real"] = std::vector<float>(map.rays.begin(), map.rays.end());
            makeFolder(dir + "/map_" + variant.first);
            const std::string mapPath = dir + "/map_" + variant.first + "/camera_map.exr";
            writeExr(mapPath, mapImage);
            std::vector<float> asFloat(map.rays.begin(), map.rays.end());
            if (render("render_" + variant.first, nl, {"--camera-map", mapPath}, paperRounded(asFloat),
                       profile.renderBudgetSeconds))
                return 1;
        }
        // The uniform baseline with the same mean rays and N_L; the common default 1 path/pixel, N_L =
        // pixels.
        const double meanUsed = optimal.at("mean_N_C_paper_rounding").number();
        const double uniform = std::max(1.0, std::round(meanUsed));
        if (render("render_uniform", lightPaths, {"--camera-paths", number(uniform)},
                   std::vector<double>(optimalRays.size(), uniform), profile.renderBudgetSeconds))
            return 1;
        if (render("render_default", pixels, {"--camera-paths", "1"},
                   std::vector<double>(optimalRays.size(), 1.0), profile.renderBudgetSeconds))
            return 1;
        if (render("render_converged", lightPaths, {"--camera-map", dir + "/optimal/optimal.exr"},
                   optimalRays, profile.convergedBudgetSeconds))
            return 1;
        // The timing replicates, in the reverse order, a quarter of the iterations each, then the time sums'.
        for (auto c = compared.rbegin(); c != compared.rend(); ++c)
            if (renderCall(timeReplicateName(c->name), std::max(8, c->iterations / 4), c->lightPaths,
                           c->rays))
                return 1;
        if (timing(timeReplicateName("timing"))) return 1;
    }
    if (bdpm.call({"reference", scenePath, "--out", out + "/reference", "--samples",
                   std::to_string(profile.referenceSamples), "--seed", std::to_string(seed), "--threads",
                   threads}))
        return 1;
    writeFileAtomic(out + "/profile.json", manifest.dump() + "\n");
    std::cout << "bdpm-verify: run complete in " << out << std::endl;
    return 0;
}

}  // namespace verify
}  // namespace bdpm
