// The coefficients V, B, C estimated from one run predict the measured noise of runs with other (N_L, N_C).
#include <catch2/catch.hpp>
#include <cmath>
#include <map>

#include "ref/camera/first_hit_objects.h"
#include "ref/optimiser/paper_formulas.h"
#include "ref/statistics/decomposition_observer.h"
#include "tests/render_test_support.h"

using namespace bdpm;
using namespace bdpm::test;

namespace {

constexpr double kRadius = 0.03;
constexpr int kBatches = 6;

// Region averages of a per-pixel map.
std::map<int, double> regionMeans(const std::vector<int>& objects, const std::vector<double>& values) {
    std::map<int, double> sums;
    std::map<int, int> counts;
    for (size_t p = 0; p < values.size(); ++p) {
        if (objects[p] < 0) continue;
        sums[objects[p]] += values[p];
        ++counts[objects[p]];
    }
    for (auto& [object, sum] : sums) sum /= counts[object];
    return sums;
}

}  // namespace

TEST_CASE("The exact formula (D) predicts the measured one-iteration variance per region",
          "[render][prediction]") {
    const Scene scene = loadScene("cornell_paper.scene", 16, 16);
    const SceneGeometry geometry(scene);
    const std::vector<int> objects = firstHitObjects(geometry);
    ThreadPool pool(2);

    // One estimate of V, B, C (N_L = 2000, N_C = 4), in batches of different seeds so that the spread of the
    // batches' region averages of the prediction gives its standard error.
    std::vector<VarianceAccumulator> estimates;
    for (int batch = 0; batch < kBatches; ++batch) {
        estimates.emplace_back(scene.camera.width, scene.camera.height, 2000, 4);
        RenderSettings settings = uniformSettings(scene, 2000, 4, kRadius, 1, 1000 + batch);
        BdpmRenderer renderer(geometry, settings, pool);
        DecompositionObserver observer(estimates.back(), pool.threadCount(), 2000);
        for (int k = 0; k < 150; ++k) {
            renderer.renderIteration(k, &observer);
            estimates.back().finishIteration();
        }
    }

    // Four configurations spanning 10x in N_L and in N_C.
    for (const auto& [lightPaths, cameraPaths] :
         std::vector<std::pair<uint32_t, int>>{{300, 2}, {3000, 2}, {300, 20}, {3000, 20}}) {
        DYNAMIC_SECTION("N_L = " << lightPaths << ", N_C = " << cameraPaths) {
            std::map<int, RunningStats> predicted, predictedPaper, measured;
            for (int batch = 0; batch < kBatches; ++batch) {
                // The prediction (D) and (D') from batch b of the estimate.
                std::vector<double> exact(scene.pixelCount()), paper(scene.pixelCount());
                for (int p = 0; p < scene.pixelCount(); ++p) {
                    const PixelVarianceStats& pixel =
                        estimates[batch].pixel(p % scene.camera.width, p / scene.camera.width);
                    const double V = pixel.pairVariance.mean(), B = pixel.cameraTerm.mean(),
                                 C = pixel.lightTerm.mean();
                    exact[p] = varianceExact(V, B, C, lightPaths, cameraPaths);
                    paper[p] = variancePaper(V, B, C, lightPaths, cameraPaths);
                }
                // The measured across-iteration variance of batch b of the renders.
                const RenderSettings settings =
                    uniformSettings(scene, lightPaths, cameraPaths, kRadius, 1, 2000 + batch);
                // As many camera paths per pixel as the estimate had, at least: with fewer, the rare paths
                // that dominate the small box's variance are mostly missed and its sample variance falls
                // short.
                const PixelAccumulators pixels =
                    renderBdpm(geometry, settings, std::max(120, 1200 / cameraPaths), 2);
                std::vector<double> variance(scene.pixelCount());
                for (int p = 0; p < scene.pixelCount(); ++p)
                    variance[p] = pixels.iterationEstimate[p].variance();
                for (const auto& [object, value] : regionMeans(objects, exact)) predicted[object].add(value);
                for (const auto& [object, value] : regionMeans(objects, paper))
                    predictedPaper[object].add(value);
                for (const auto& [object, value] : regionMeans(objects, variance))
                    measured[object].add(value);
            }
            // 16 comparisons (4 configurations x 4 regions): Bonferroni at a 1 % family-wise rate needs z
            // = 3.4 for normal errors; the batch means of 6 batches are closer to t with 5 degrees of
            // freedom, for which the same rate needs 6.0 per-comparison standard errors.
            for (const auto& [object, prediction] : predicted) {
                const RunningStats& measurement = measured[object];
                const double combined = std::hypot(prediction.standardError(), measurement.standardError());
                INFO(scene.objects[object].name
                     << ": predicted (D) " << prediction.mean() << " +- " << prediction.standardError()
                     << ", (D') " << predictedPaper[object].mean() << ", measured " << measurement.mean()
                     << " +- " << measurement.standardError());
                CHECK(std::fabs(prediction.mean() - measurement.mean()) < 6.0 * combined);
                // The test is sharp enough to catch a factor of 2: the combined standard error is under half
                // the value (measured: 3-10 % on walls, floor and ceiling; up to 35 % on the small box, which
                // is lit only indirectly and whose noise is dominated by rare paths through the hot spot on
                // the ceiling).
                CHECK(combined < 0.5 * measurement.mean());
                // (D') drops (B + C)/(N_L N_C) and so never predicts less than (D) where B + C >= 0.
                CHECK(predictedPaper[object].mean() >= prediction.mean() * (1 - 1e-12));
            }
        }
    }
}
