// Whole BDPM iterations at the speed settings (paper_notes.md section 8) (Cornell box 256x256, N_L = 65536,
// one camera path per pixel, direct light by shadow rays, R = 0.0026): rays/s, iterations/s, the phase split,
// the 1 -> 2 thread speed-up, the first iteration against a steady one (in this process and in a fresh
// `bdpm render`), the pipeline with each ray caster (and on a 102-triangle scene with the wide BVH against
// the packets its arrays of rays take), each for the one-path renderer (--pipeline paths) and the wavefront,
// interleaved; and, given a baseline `bdpm` (BDPM_BASELINE=/path/to/old/bdpm), the ratio of iterations/s to
// it measured in interleaved runs of the binaries.
#include <time.h>

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>

#include "bench/bench.h"
#include "ref/io/json.h"
#include "ref/render/bdpm_renderer.h"
#include "ref/scene/scene_parser.h"

namespace bdpm::bench {
namespace {

constexpr uint32_t kLightPaths = 65536;
constexpr double kRadiusFraction = 0.0026;
constexpr int kSteadyIterations = 8;  // measured after the first
constexpr int kBaselineIterations = 12;

RenderSettings pipelineSettings(const Scene& scene, uint64_t seed, RenderPipeline pipeline) {
    RenderSettings settings;
    settings.pipeline = pipeline;
    settings.lightPathCount = kLightPaths;
    settings.radiusFraction = kRadiusFraction;
    settings.diffuseDepth = 1;
    settings.directLight = DirectLight::NextEvent;
    settings.seed = seed;
    settings.cameraRays.assign(scene.pixelCount(), 1.0);
    return settings;
}

double processCpuSeconds() {
    timespec now;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &now);
    return static_cast<double>(now.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec);
}

struct RunResult {
    double firstWall = 0;    // the first iteration of a fresh renderer
    double steadyWall = 0;   // median wall time of the steady iterations
    double steadyCpu = 0;    // median process CPU time of the steady iterations
    IterationRecord steady;  // one steady iteration's record (counters, phase times)
};

RunResult measureRun(const SceneGeometry& geometry, int threads, uint64_t seed, RenderPipeline pipeline) {
    ThreadPool pool(threads);
    BdpmRenderer renderer(geometry, pipelineSettings(geometry.scene(), seed, pipeline), pool);
    RunResult result;
    result.firstWall = renderer.renderIteration(0).wallSeconds;
    std::vector<double> walls, cpus;
    for (int k = 1; k <= kSteadyIterations; ++k) {
        const double cpuStart = processCpuSeconds();
        result.steady = renderer.renderIteration(k);
        cpus.push_back(processCpuSeconds() - cpuStart);
        walls.push_back(result.steady.wallSeconds);
    }
    result.steadyWall = median(walls);
    result.steadyCpu = median(cpus);
    return result;
}

// One run's figures; on 1 thread on CPU 0 (the pool's only thread is the caller, here a pinned one).
RunResult renderRun(const SceneGeometry& geometry, int threads, uint64_t seed, RenderPipeline pipeline) {
    if (threads != 1) return measureRun(geometry, threads, seed, pipeline);
    RunResult result;
    runOnCpu0([&] { result = measureRun(geometry, threads, seed, pipeline); });
    return result;
}

// One `bdpm render` run of the given binary, a fresh process: its first iteration's wall time and the
// median of the steady ones (iteration 0 left out).
struct BinaryRun {
    double firstWall = 0, steadyWall = 0;
};

// 1-thread runs go to one CPU with taskset where it exists: a VM's two vCPUs can differ by a third
// (paper_notes.md section 8), and the binaries compared must meet the same one.
std::string pinPrefix(int threads) {
    static const bool haveTaskset = std::system("command -v taskset > /dev/null 2>&1") == 0;
    return threads == 1 && haveTaskset ? "taskset -c 0 " : "";
}

BinaryRun binaryRun(const std::string& binary, const std::string& sourceDir, int threads,
                    const std::string& extraOptions = "") {
    const std::string out = "/tmp/bdpm_bench_pipeline";
    const std::string command =
        pinPrefix(threads) + "'" + binary + "' render '" + sourceDir + "/scenes/cornell_paper.scene' --out " +
        out + " --iterations " + std::to_string(kBaselineIterations) + " --light-paths " +
        std::to_string(kLightPaths) + " --camera-paths 1 --direct shadow --radius 0.0026 --threads " +
        std::to_string(threads) + extraOptions + " > /dev/null 2>&1";
    const int status = std::system(command.c_str());
    if (status != 0) throw std::runtime_error("pipeline benchmark: failed: " + command);
    const Json summary = readJsonFile(out + "/render.json");
    const Json& iterations = summary.at("iterations");
    std::vector<double> walls;
    for (size_t k = 1; k < iterations.size(); ++k) walls.push_back(iterations.at(k).at("wall").number());
    return {iterations.at(0).at("wall").number(), median(walls)};
}

// The steady-state figures of one pipeline over the runs.
struct PipelineFigures {
    std::vector<double> wall1, wall2, cpu1, speedup, firstRatio, rays1, shareL, shareC, shareM, tested, found;

    void add(const RunResult& single, const RunResult& dual) {
        wall1.push_back(single.steadyWall);
        wall2.push_back(dual.steadyWall);
        cpu1.push_back(single.steadyCpu);
        speedup.push_back(single.steadyWall / dual.steadyWall);
        firstRatio.push_back(single.firstWall / single.steadyWall);
        const IterationRecord& s = single.steady;
        rays1.push_back((s.lightRays + s.cameraRays + s.shadowRays) / single.steadyWall);
        const double phases = s.lightSeconds + s.cameraSeconds + s.mergeSeconds;
        shareL.push_back(s.lightSeconds / phases);
        shareC.push_back(s.cameraSeconds / phases);
        shareM.push_back(s.mergeSeconds / phases);
        tested.push_back(static_cast<double>(s.photonsTested) / s.queries);
        found.push_back(static_cast<double>(s.photonsFound) / s.queries);
    }

    void print(const char* name) const {
        std::printf("-- %s\n", name);
        std::printf(
            "1 thread:  %.4f s per iteration, %.1f iterations/s (CPU %.4f s per iteration), %.2f Mrays/s "
            "(light + camera + shadow)\n",
            median(wall1), 1 / median(wall1), median(cpu1), median(rays1) * 1e-6);
        std::printf("2 threads: %.4f s per iteration, %.1f iterations/s\n", median(wall2), 1 / median(wall2));
        std::printf("phase split T_L / T_C / T_M (1 thread): %.1f%% / %.1f%% / %.1f%%\n",
                    100 * median(shareL), 100 * median(shareC), 100 * median(shareM));
        std::printf("photons tested per query %.2f, found per query %.2f\n", median(tested), median(found));
        std::printf(
            "1 -> 2 thread speed-up: %.2f; first iteration / steady one (1 thread, a fresh renderer on a new "
            "thread of a process that has rendered before; a fresh process below): %.2f\n",
            median(speedup), median(firstRatio));
        std::printf("target: 2 threads >= 1.9x one: %s\n", median(speedup) >= 1.9 ? "PASS" : "FAIL");
    }
};

constexpr RenderPipeline kPipelines[] = {RenderPipeline::Paths, RenderPipeline::Wavefront};
constexpr const char* kPipelineNames[] = {"one path at a time (--pipeline paths, the default)",
                                          "wavefront (--pipeline wavefront)"};

}  // namespace

void benchRender(const BenchContext& context) {
    Scene scene = parseSceneFile(context.sourceDir + "/scenes/cornell_paper.scene");
    scene.camera.width = scene.camera.height = 256;
    const SceneGeometry geometry(scene);
    std::printf(
        "\n== BDPM pipeline: Cornell box 256x256, BDD = 1, --direct shadow, R = %.4f, N_L = %u, N_C = 1; "
        "first iteration + %d steady per run, medians of %d runs, the two pipelines interleaved ==\n",
        kRadiusFraction, kLightPaths, kSteadyIterations, context.runs);
    PipelineFigures figures[2];
    std::vector<double> wavefrontOverPaths1, wavefrontOverPaths2;
    for (int run = 0; run < context.runs; ++run) {
        // One run on 1 thread then on 2 of each pipeline: the speed-ups are measured within one run.
        RunResult single[2], dual[2];
        for (int k = 0; k < 2; ++k) {
            single[k] = renderRun(geometry, 1, 100 + run, kPipelines[k]);
            dual[k] = renderRun(geometry, 2, 100 + run, kPipelines[k]);
            figures[k].add(single[k], dual[k]);
        }
        wavefrontOverPaths1.push_back(single[0].steadyWall / single[1].steadyWall);
        wavefrontOverPaths2.push_back(dual[0].steadyWall / dual[1].steadyWall);
    }
    for (int k = 0; k < 2; ++k) figures[k].print(kPipelineNames[k]);
    std::printf(
        "wavefront / one-path iterations per second: x%.2f on 1 thread, x%.2f on 2 (medians of "
        "per-run ratios)\n",
        median(wavefrontOverPaths1), median(wavefrontOverPaths2));

    // The same pipelines with each ray caster, interleaved: the crossover as the pipeline sees it.
    std::printf("pipeline CPU time per iteration (1 thread) with each ray caster, interleaved:\n");
    const RayCasterKind kinds[] = {RayCasterKind::Flat, RayCasterKind::WideBvh, RayCasterKind::BinaryBvh};
    const char* names[] = {"flat SIMD scan", "8-wide BVH", "binary BVH"};
    std::vector<std::vector<double>> kindCpu(6);
    std::vector<std::unique_ptr<SceneGeometry>> geometries;
    for (RayCasterKind kind : kinds) geometries.emplace_back(new SceneGeometry(scene, kind));
    for (int run = 0; run < context.runs; ++run)
        for (int k = 0; k < 3; ++k)
            for (int p = 0; p < 2; ++p)
                kindCpu[2 * k + p].push_back(
                    renderRun(*geometries[k], 1, 300 + run, kPipelines[p]).steadyCpu);
    for (int k = 0; k < 3; ++k)
        std::printf("  %-16s paths %.4f s, wavefront %.4f s\n", names[k], median(kindCpu[2 * k]),
                    median(kindCpu[2 * k + 1]));
    // A scene between the crossovers: the wavefront with the automatic casters (its arrays of rays through
    // the flat packets) against the wide BVH for every ray.
    Scene ballScene = parseSceneFile(context.sourceDir + "/scenes/cornell_ball.scene");
    ballScene.camera.width = ballScene.camera.height = 256;
    const SceneGeometry ballAutomatic(ballScene), ballWide(ballScene, RayCasterKind::WideBvh);
    std::vector<double> automaticCpu, wideCpu, wideOverAutomatic;
    for (int run = 0; run < context.runs; ++run) {
        automaticCpu.push_back(renderRun(ballAutomatic, 1, 400 + run, RenderPipeline::Wavefront).steadyCpu);
        wideCpu.push_back(renderRun(ballWide, 1, 400 + run, RenderPipeline::Wavefront).steadyCpu);
        wideOverAutomatic.push_back(wideCpu.back() / automaticCpu.back());
    }
    std::printf(
        "  scenes/cornell_ball.scene (%zu triangles), wavefront: arrays through the flat packets %.4f s, "
        "all through the 8-wide BVH %.4f s, x%.2f\n",
        ballScene.triangles.size(), median(automaticCpu), median(wideCpu), median(wideOverAutomatic));

    // The first iteration of a fresh process, as a user's `bdpm render` pays it: every buffer (and the
    // allocator's heap) is new, which a renderer made in this process no longer shows.
    const std::string current = context.binaryDir + "/bdpm";
    std::printf("first iteration / steady one, `bdpm render` in a fresh process (medians of %d runs):\n",
                context.runs);
    for (int k = 0; k < 2; ++k)
        for (int threads : {1, 2}) {
            std::vector<double> ratios;
            for (int run = 0; run < context.runs; ++run) {
                const BinaryRun r = binaryRun(current, context.sourceDir, threads,
                                              k == 0 ? " --pipeline paths" : " --pipeline wavefront");
                ratios.push_back(r.firstWall / r.steadyWall);
            }
            std::printf("  %-9s %d thread(s): %.2f; target <= 1.5: %s\n", k == 0 ? "paths" : "wavefront",
                        threads, median(ratios), median(ratios) <= 1.5 ? "PASS" : "FAIL");
        }

    // Against a baseline binary, interleaved runs of the three.
    const char* baseline = std::getenv("BDPM_BASELINE");
    if (!baseline) {
        std::printf("(set BDPM_BASELINE=/path/to/old/bdpm to measure iterations/s against it)\n");
        return;
    }
    for (int threads : {1, 2}) {
        std::vector<double> baseWalls, ourWalls[2], ratios[2];
        for (int run = 0; run < context.runs; ++run) {
            const double base = binaryRun(baseline, context.sourceDir, threads).steadyWall;
            baseWalls.push_back(base);
            for (int k = 0; k < 2; ++k) {
                const std::string option = k == 0 ? " --pipeline paths" : " --pipeline wavefront";
                const double ours = binaryRun(current, context.sourceDir, threads, option).steadyWall;
                ourWalls[k].push_back(ours);
                ratios[k].push_back(base / ours);
            }
        }
        for (int k = 0; k < 2; ++k) {
            std::printf(
                "bdpm render%s vs %s, %d thread(s): %.1f vs %.1f iterations/s, x%.2f (median of "
                "per-run ratios)\n",
                k == 0 ? " --pipeline paths" : " --pipeline wavefront", baseline, threads,
                1 / median(ourWalls[k]), 1 / median(baseWalls), median(ratios[k]));
            std::printf("target: >= 2.5x the baseline's iterations/s on %d thread(s): %s\n", threads,
                        median(ratios[k]) >= 2.5 ? "PASS" : "FAIL");
        }
    }
}

}  // namespace bdpm::bench
