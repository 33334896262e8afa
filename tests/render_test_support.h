// Shared helpers of the renderer tests: scenes from scenes/, rendered at small resolutions.
#pragma once

#include <string>
#include <vector>

#include "ref/render/bdpm_renderer.h"
#include "ref/render/path_tracer.h"
#include "ref/scene/scene_parser.h"

namespace bdpm::test {

inline std::string scenePath(const std::string& name) {
    return std::string(BDPM_SOURCE_DIR) + "/scenes/" + name;
}

inline Scene loadScene(const std::string& name, int width, int height) {
    Scene scene = parseSceneFile(scenePath(name));
    scene.camera.width = width;
    scene.camera.height = height;
    return scene;
}

inline RenderSettings uniformSettings(const Scene& scene, uint32_t lightPaths, double cameraRays,
                                      double radiusFraction, int diffuseDepth, uint64_t seed) {
    RenderSettings settings;
    settings.lightPathCount = lightPaths;
    settings.radiusFraction = radiusFraction;
    settings.diffuseDepth = diffuseDepth;
    settings.seed = seed;
    settings.cameraRays.assign(scene.pixelCount(), cameraRays);
    return settings;
}

// Renders K iterations and returns the accumulators.
inline PixelAccumulators renderBdpm(const SceneGeometry& geometry, const RenderSettings& settings,
                                    int iterations, int threads) {
    ThreadPool pool(threads);
    BdpmRenderer renderer(geometry, settings, pool);
    for (int k = 0; k < iterations; ++k) renderer.renderIteration(k);
    return renderer.accumulators();
}

// Renders K iterations and also records the image mean X_k = mean_p I_k(p) of every iteration: the X_k
// are i.i.d. (each iteration has its own random numbers), so their spread gives the standard error of the
// image mean including the correlation between pixels that share photons.
inline PixelAccumulators renderBdpm(const SceneGeometry& geometry, const RenderSettings& settings,
                                    int iterations, int threads, RunningStats& imageMeanPerIteration) {
    ThreadPool pool(threads);
    BdpmRenderer renderer(geometry, settings, pool);
    std::vector<double> previous(geometry.scene().pixelCount(), 0.0);
    for (int k = 0; k < iterations; ++k) {
        renderer.renderIteration(k);
        const PixelAccumulators& pixels = renderer.accumulators();
        double sum = 0;
        for (size_t p = 0; p < previous.size(); ++p) {
            sum += (pixels.pathLuminanceSum[p] - previous[p]) / settings.cameraRays[p];
            previous[p] = pixels.pathLuminanceSum[p];
        }
        imageMeanPerIteration.add(sum / static_cast<double>(previous.size()));
    }
    return renderer.accumulators();
}

// Path-traced image means per pass of one sample per pixel, for the same reason.
inline PathTracer renderReference(const SceneGeometry& geometry, int samples, uint64_t seed, ThreadPool& pool,
                                  RunningStats& imageMeanPerSample) {
    PathTracer tracer(geometry, seed, pool);
    std::vector<double> previousSum(geometry.scene().pixelCount(), 0.0);
    for (int s = 0; s < samples; ++s) {
        tracer.renderPass(1);
        double sum = 0;
        for (size_t p = 0; p < previousSum.size(); ++p) {
            const double total = tracer.pixels()[p].mean() * static_cast<double>(tracer.pixels()[p].count());
            sum += total - previousSum[p];
            previousSum[p] = total;
        }
        imageMeanPerSample.add(sum / static_cast<double>(previousSum.size()));
    }
    return tracer;
}

}  // namespace bdpm::test
