// Whole BDPM iterations on the paper's Cornell box: throughput, phase split, thread scaling.
#include <cstdio>

#include "bench/bench.h"
#include "ref/render/bdpm_renderer.h"
#include "ref/scene/scene_parser.h"

namespace bdpm::bench {
namespace {

constexpr uint32_t kLightPaths = 10000;
constexpr double kCameraRays = 4;
constexpr int kIterationsPerRun =
    3;  // measured, after one warm-up iteration (first allocations, cold caches)

struct RunTotals {
    double wallSeconds = 0;
    IterationRecord sum;
};

RunTotals renderRun(const SceneGeometry& geometry, int threads, int run) {
    RenderSettings settings;
    settings.lightPathCount = kLightPaths;
    settings.radiusFraction = 0.0083;
    settings.diffuseDepth = 1;
    settings.seed = 100 + static_cast<uint64_t>(run);
    settings.cameraRays.assign(geometry.scene().pixelCount(), kCameraRays);
    ThreadPool pool(threads);
    BdpmRenderer renderer(geometry, settings, pool);
    RunTotals totals;
    renderer.renderIteration(kIterationsPerRun);
    for (int k = 0; k < kIterationsPerRun; ++k) {
        const IterationRecord record = renderer.renderIteration(k);
        totals.wallSeconds += record.wallSeconds;
        totals.sum.lightSeconds += record.lightSeconds;
        totals.sum.cameraSeconds += record.cameraSeconds;
        totals.sum.mergeSeconds += record.mergeSeconds;
        totals.sum.lightRays += record.lightRays;
        totals.sum.cameraPaths += record.cameraPaths;
        totals.sum.cameraRays += record.cameraRays;
        totals.sum.queries += record.queries;
        totals.sum.photonsTested += record.photonsTested;
        totals.sum.photonsFound += record.photonsFound;
    }
    return totals;
}

}  // namespace

void benchRender(const BenchContext& context) {
    Scene scene = parseSceneFile(context.sourceDir + "/scenes/cornell_paper.scene");
    scene.camera.width = scene.camera.height = 256;
    const SceneGeometry geometry(scene);
    std::printf(
        "\n== BDPM iteration: Cornell box 256x256, BDD = 1, R = 0.0083, N_L = %u, N_C = %.0f, "
        "%d iterations per run after a warm-up, median of %d runs ==\n",
        kLightPaths, kCameraRays, kIterationsPerRun, context.runs);
    std::vector<double> wall1, wall2, lightRate, cameraRate, rayRate, queryRate, testedPerQuery,
        foundPerQuery, shareL, shareC, shareM, speedup;
    for (int run = 0; run < context.runs; ++run) {
        // One run on 1 thread then on 2: the ratio is measured within one run.
        const RunTotals single = renderRun(geometry, 1, run);
        const RunTotals dual = renderRun(geometry, 2, run);
        wall1.push_back(single.wallSeconds);
        wall2.push_back(dual.wallSeconds);
        speedup.push_back(single.wallSeconds / dual.wallSeconds);
        const IterationRecord& s = dual.sum;
        const double phaseTotal = s.lightSeconds + s.cameraSeconds + s.mergeSeconds;
        lightRate.push_back(kLightPaths * kIterationsPerRun / dual.wallSeconds);
        cameraRate.push_back(s.cameraPaths / dual.wallSeconds);
        rayRate.push_back((s.lightRays + s.cameraRays) / dual.wallSeconds);
        queryRate.push_back(s.queries / dual.wallSeconds);
        testedPerQuery.push_back(static_cast<double>(s.photonsTested) / s.queries);
        foundPerQuery.push_back(static_cast<double>(s.photonsFound) / s.queries);
        shareL.push_back(s.lightSeconds / phaseTotal);
        shareC.push_back(s.cameraSeconds / phaseTotal);
        shareM.push_back(s.mergeSeconds / phaseTotal);
    }
    std::printf("iteration wall time: %.4f s (1 thread), %.4f s (2 threads)\n",
                median(wall1) / kIterationsPerRun, median(wall2) / kIterationsPerRun);
    std::printf(
        "2 threads: light paths/s %.3g, camera paths/s %.3g, rays/s %.3g (light + camera, not counting "
        "shadow rays: BDPM has none), merge queries/s %.3g\n",
        median(lightRate), median(cameraRate), median(rayRate), median(queryRate));
    std::printf("photons tested per query %.2f, found (merged) per query %.2f\n", median(testedPerQuery),
                median(foundPerQuery));
    std::printf("phase split T_L / T_C / T_M: %.1f%% / %.1f%% / %.1f%%\n", 100 * median(shareL),
                100 * median(shareC), 100 * median(shareM));
    const double medianSpeedup = median(speedup);
    std::printf("1 -> 2 thread speedup of a whole iteration: %.2f (median of per-run ratios)\n",
                medianSpeedup);
    std::printf("target: speedup >= 1.8: %s\n", medianSpeedup >= 1.8 ? "PASS" : "FAIL");
}

}  // namespace bdpm::bench
