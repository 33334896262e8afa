// The cost of the variance decomposition over a plain render of the same configuration.
#include <cstdio>

#include "bench/bench.h"
#include "ref/scene/scene_parser.h"
#include "ref/statistics/decomposition_observer.h"

namespace bdpm::bench {

void benchDecomposition(const BenchContext& context) {
    constexpr uint32_t kLightPaths = 10000;
    constexpr int kCameraRays = 8;
    constexpr int kIterationsPerRun = 2;
    Scene scene = parseSceneFile(context.sourceDir + "/scenes/cornell_paper.scene");
    scene.camera.width = scene.camera.height = 128;
    const SceneGeometry geometry(scene);
    RenderSettings settings;
    settings.lightPathCount = kLightPaths;
    settings.radiusFraction = 0.0083;
    settings.diffuseDepth = 1;
    settings.cameraRays.assign(scene.pixelCount(), kCameraRays);
    std::printf(
        "\n== Variance decomposition: Cornell box 128x128, BDD = 1, R = 0.0083, N_L = %u, N_C = %d, "
        "%d iterations per run, 2 threads, median of %d runs ==\n",
        kLightPaths, kCameraRays, kIterationsPerRun, context.runs);
    ThreadPool pool(2);
    std::vector<double> plainSeconds, decompositionSeconds, ratios;
    size_t peakPairs = 0;
    for (int run = 0; run < context.runs; ++run) {
        // Plain and decomposed iterations of the same seed, back to back: their ratio is one run's measure.
        settings.seed = 200 + static_cast<uint64_t>(run);
        BdpmRenderer plain(geometry, settings, pool);
        BdpmRenderer decomposed(geometry, settings, pool);
        VarianceAccumulator accumulator(scene.camera.width, scene.camera.height, kLightPaths, kCameraRays);
        DecompositionObserver observer(accumulator, pool.threadCount(), kLightPaths);
        double plainTime = 0, decompositionTime = 0;
        for (int k = 0; k < kIterationsPerRun; ++k) {
            plainTime += plain.renderIteration(k).wallSeconds;
            decompositionTime += decomposed.renderIteration(k, &observer).wallSeconds;
            accumulator.finishIteration();
        }
        plainSeconds.push_back(plainTime / kIterationsPerRun);
        decompositionSeconds.push_back(decompositionTime / kIterationsPerRun);
        ratios.push_back(decompositionTime / plainTime);
        peakPairs = std::max(peakPairs, observer.peakContributionCount());
    }
    const double ratio = median(ratios);
    std::printf("iteration: plain %.4f s, with decomposition %.4f s, ratio %.3f\n", median(plainSeconds),
                median(decompositionSeconds), ratio);
    std::printf(
        "memory: accumulator %.1f MiB (%zu bytes per pixel), collector peak %zu pairs for one pixel "
        "(%.1f KiB per thread)\n",
        scene.pixelCount() * sizeof(PixelVarianceStats) / 1048576.0, sizeof(PixelVarianceStats), peakPairs,
        peakPairs * 16 / 1024.0);
    std::printf("target: decomposition under 1.5x the plain render: %s\n", ratio < 1.5 ? "PASS" : "FAIL");
}

}  // namespace bdpm::bench
