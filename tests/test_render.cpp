// The renderer against closed forms, against the path tracer, and against itself on other thread counts.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>

#include "ref/io/run_schema.h"
#include "ref/render/render_outputs.h"
#include "tests/render_test_support.h"

using namespace bdpm;
using namespace bdpm::test;

namespace {

// Largest relative error of the tessellated sphere against the true one, for the radiance seen anywhere:
// on a facet at plane distance h from the centre, the direct irradiance times r^2 lies in [h/r, r^2/h^2],
// so it is off by at most 2 (1 - h/r) to first order; every bounce repeats such an error, and the bounces
// sum to 1/(1 - rho) of the direct term.
double tessellationAllowance(const Scene& scene, double radius, double albedo) {
    double minPlaneDistance = radius;
    for (const Triangle& triangle : scene.triangles) {
        const Vec3 normal = normalize(cross(triangle.p1 - triangle.p0, triangle.p2 - triangle.p0));
        minPlaneDistance =
            std::min(minPlaneDistance, std::fabs(dot(normal, triangle.p0 - scene.light.position)));
    }
    return 2.0 * (1.0 - minPlaneDistance / radius) / (1.0 - albedo);
}

struct SphereCase {
    Scene scene;
    double radius = 0, albedo = 0, exact = 0, allowance = 0;
};

SphereCase sphereCase() {
    SphereCase sphere;
    sphere.scene = loadScene("sphere_analytic.scene", 24, 24);
    sphere.radius = length(sphere.scene.triangles[0].p0 - sphere.scene.light.position);
    sphere.albedo = sphere.scene.objects[0].albedo;
    // L = rho Phi / (4 pi^2 r^2 (1 - rho)), all bounces.
    sphere.exact = sphere.albedo * sphere.scene.light.power /
                   (4.0 * kPi * kPi * sphere.radius * sphere.radius * (1.0 - sphere.albedo));
    sphere.allowance = tessellationAllowance(sphere.scene, sphere.radius, sphere.albedo);
    return sphere;
}

}  // namespace

TEST_CASE("Inside a closed sphere every BDD converges to the analytic radiance", "[render][analytic]") {
    const SphereCase sphere = sphereCase();
    REQUIRE(sphere.allowance < 2e-3);
    const SceneGeometry geometry(sphere.scene);
    // Both sources of direct light at x_1..x_BDD (paper_notes.md 1.4): first-generation photons and shadow
    // rays.
    for (const auto& [diffuseDepth, directLight] :
         std::vector<std::pair<int, DirectLight>>{{0, DirectLight::Photons},
                                                  {1, DirectLight::Photons},
                                                  {2, DirectLight::Photons},
                                                  {1, DirectLight::NextEvent},
                                                  {2, DirectLight::NextEvent}}) {
        DYNAMIC_SECTION("BDD = " << diffuseDepth
                                 << (directLight == DirectLight::NextEvent ? ", shadow rays" : "")) {
            // A large radius is unbiased here: the photon density is uniform over the sphere, and a ball of
            // radius R centred on a sphere cuts out exactly the area pi R^2 (Archimedes).
            RenderSettings settings = uniformSettings(sphere.scene, 8000, 1, 0.05, diffuseDepth, 7);
            settings.directLight = directLight;
            RunningStats imageMeans;
            const PixelAccumulators pixels = renderBdpm(geometry, settings, 100, 2, imageMeans);
            // Image mean: 4.5 standard errors (a two-sided 1e-5 false-alarm rate for a normal mean of 100
            // i.i.d. iterations) plus the tessellation bias bound.
            const double tolerance = 4.5 * imageMeans.standardError() + sphere.allowance * sphere.exact;
            INFO("image mean " << imageMeans.mean() << " exact " << sphere.exact << " tolerance "
                               << tolerance);
            CHECK(std::fabs(imageMeans.mean() - sphere.exact) < tolerance);
            // The comparison must be sharp enough to catch a missing bounce (a 25 % error at rho = 0.5).
            CHECK(imageMeans.standardError() < 0.005 * sphere.exact);
            // Every pixel: Bonferroni over 576 pixels at a 1e-3 family-wise rate needs z = 4.6; z = 5.5
            // also covers the spread of the standard error estimated from only 100 iterations.
            int worst = 0;
            double worstZ = 0;
            for (int p = 0; p < sphere.scene.pixelCount(); ++p) {
                const RunningStats& estimate = pixels.iterationEstimate[p];
                const double z = std::fabs(estimate.mean() - sphere.exact) /
                                 (estimate.standardError() + sphere.allowance * sphere.exact);
                if (z > worstZ) worstZ = z, worst = p;
            }
            INFO("worst pixel " << worst << " z = " << worstZ);
            CHECK(worstZ < 5.5);
        }
    }
}

TEST_CASE("Inside a closed sphere the path tracer converges to the analytic radiance", "[render][analytic]") {
    const SphereCase sphere = sphereCase();
    const SceneGeometry geometry(sphere.scene);
    ThreadPool pool(2);
    RunningStats imageMeans;
    const PathTracer tracer = renderReference(geometry, 256, 3, pool, imageMeans);
    // 4.5 standard errors of 256 i.i.d. one-sample-per-pixel image means, plus the tessellation bound.
    const double tolerance = 4.5 * imageMeans.standardError() + sphere.allowance * sphere.exact;
    INFO("image mean " << imageMeans.mean() << " exact " << sphere.exact << " tolerance " << tolerance);
    CHECK(std::fabs(imageMeans.mean() - sphere.exact) < tolerance);
    CHECK(imageMeans.standardError() < 0.002 * sphere.exact);
}

namespace {

// Mean over 4x4-pixel blocks of the relative squared bias of a BDPM image against the path tracer.
// E[(a - r)^2] is the squared bias plus both squared standard errors, so subtracting the measured ones leaves
// an unbiased estimate; blocks (of 16 pixels) keep the noise, and its heavy tail, well below the bias;
// relative to the reference so that the hot spot under the light does not outweigh the rest of the image.
struct BiasEstimate {
    double squaredBias = 0, standardError = 0;
};

constexpr int kBlock = 4;

BiasEstimate squaredBias(const Scene& scene, const PixelAccumulators& bdpm, const PathTracer& reference) {
    RunningStats perBlock;
    const int width = scene.camera.width;
    for (int by = 0; by + kBlock <= scene.camera.height; by += kBlock) {
        for (int bx = 0; bx + kBlock <= width; bx += kBlock) {
            double a = 0, r = 0, aVariance = 0, rVariance = 0;
            for (int y = by; y < by + kBlock; ++y) {
                for (int x = bx; x < bx + kBlock; ++x) {
                    const RunningStats& ap = bdpm.iterationEstimate[y * width + x];
                    const RunningStats& rp = reference.pixels()[y * width + x];
                    a += ap.mean();
                    r += rp.mean();
                    aVariance += ap.standardError() * ap.standardError();
                    rVariance += rp.standardError() * rp.standardError();
                }
            }
            if (!(r > 0)) continue;
            perBlock.add(((a - r) * (a - r) - aVariance - rVariance) / (r * r));
        }
    }
    return {perBlock.mean(), perBlock.standardError()};
}

}  // namespace

TEST_CASE("On the Cornell box BDPM converges to the path tracer as the radius shrinks", "[render][bias]") {
    const Scene scene = loadScene("cornell_paper.scene", 24, 24);
    const SceneGeometry geometry(scene);
    ThreadPool pool(2);
    RunningStats referenceMeans;
    const PathTracer reference = renderReference(geometry, 8192, 5, pool, referenceMeans);

    // BDD = 0 shows the photon-map bias at every bounce. Radii 0.2, 0.1, 0.05 of the scene size (large, so
    // that the bias stands out of the noise of a short test), with light paths growing as 1/R^2 to keep the
    // noise level.
    std::vector<BiasEstimate> biases;
    for (const auto& [radius, lightPaths] :
         std::vector<std::pair<double, uint32_t>>{{0.2, 500}, {0.1, 2000}, {0.05, 8000}}) {
        const RenderSettings settings = uniformSettings(scene, lightPaths, 4, radius, 0, 21);
        biases.push_back(squaredBias(scene, renderBdpm(geometry, settings, 96, 2), reference));
    }
    // The squared bias must fall at least in proportion to R (it is O(R^2) in the open and O(R) near edges
    // and corners), beyond 3 standard errors of its estimate; measured with these seeds: 0.014, 0.0023,
    // -0.0001
    // (+- 0.004, 0.001, 0.0007), so at the smallest radius it is lost in the noise: RMS bias under 4.5 %.
    for (size_t k = 1; k < biases.size(); ++k) {
        INFO("R / " << (1 << k) << ": " << biases[0].squaredBias << " -> " << biases[k].squaredBias << " +- "
                    << biases[k].standardError);
        CHECK(biases[k].squaredBias + 3 * biases[k].standardError < biases[0].squaredBias / (1 << k));
    }
    CHECK(biases.front().squaredBias > 3 * biases.front().standardError);
    CHECK(biases.back().squaredBias < 2e-3);
}

TEST_CASE("Same seed gives identical bits with 1 and 2 threads; other seeds agree in the mean",
          "[render][determinism]") {
    const Scene scene = loadScene("cornell_paper.scene", 24, 20);
    const SceneGeometry geometry(scene);
    const RenderSettings settings = uniformSettings(scene, 3000, 2, 0.02, 1, 11);
    const PixelAccumulators single = renderBdpm(geometry, settings, 3, 1);
    const PixelAccumulators dual = renderBdpm(geometry, settings, 3, 2);
    const size_t bytes = single.pathLuminanceSum.size() * sizeof(double);
    CHECK(std::memcmp(single.pathLuminanceSum.data(), dual.pathLuminanceSum.data(), bytes) == 0);
    CHECK(single.cameraPathCount == dual.cameraPathCount);
    for (size_t p = 0; p < single.iterationEstimate.size(); ++p) {
        REQUIRE(single.iterationEstimate[p].mean() == dual.iterationEstimate[p].mean());
        REQUIRE(single.iterationEstimate[p].sumSquaredDeviations() ==
                dual.iterationEstimate[p].sumSquaredDeviations());
    }

    // A different seed changes the image but not its expectation: compare image means of 40 iterations
    // each within 4.5 combined standard errors.
    RunningStats meansA, meansB;
    RenderSettings other = settings;
    renderBdpm(geometry, settings, 40, 2, meansA);
    other.seed = 12;
    const PixelAccumulators pixelsB = renderBdpm(geometry, other, 40, 2, meansB);
    CHECK(std::memcmp(single.pathLuminanceSum.data(), pixelsB.pathLuminanceSum.data(), bytes) != 0);
    const double combined = std::hypot(meansA.standardError(), meansB.standardError());
    INFO("seed 11: " << meansA.mean() << ", seed 12: " << meansB.mean() << ", combined SE " << combined);
    CHECK(std::fabs(meansA.mean() - meansB.mean()) < 4.5 * combined);
}

TEST_CASE("Every ray caster gives the same image bits", "[render][determinism]") {
    // The flat scan, the wide BVH and the binary BVH return identical hits, so the images are identical too.
    const Scene scene = loadScene("cornell_paper.scene", 24, 20);
    const RenderSettings settings = uniformSettings(scene, 3000, 2, 0.02, 1, 13);
    const SceneGeometry binary(scene, RayCasterKind::BinaryBvh);
    const PixelAccumulators reference = renderBdpm(binary, settings, 2, 1);
    const size_t bytes = reference.pathLuminanceSum.size() * sizeof(double);
    for (RayCasterKind kind : {RayCasterKind::Flat, RayCasterKind::WideBvh}) {
        const SceneGeometry geometry(scene, kind);
        const PixelAccumulators pixels = renderBdpm(geometry, settings, 2, 1);
        CHECK(std::memcmp(reference.pathLuminanceSum.data(), pixels.pathLuminanceSum.data(), bytes) == 0);
    }
}

TEST_CASE("Phase CPU times are measured and never exceed the phases' wall times", "[render][timing]") {
    // On one thread a phase's thread CPU time cannot exceed its wall time (both are read around the same
    // work); the slack covers the clocks' granularity, at most a few microseconds per read.
    const Scene scene = loadScene("cornell_paper.scene", 32, 32);
    const SceneGeometry geometry(scene);
    RenderSettings settings = uniformSettings(scene, 20000, 2, 0.02, 1, 14);
    settings.directLight = DirectLight::NextEvent;
    ThreadPool pool(1);
    BdpmRenderer renderer(geometry, settings, pool);
    for (int iteration = 0; iteration < 2; ++iteration) {
        const IterationRecord record = renderer.renderIteration(iteration);
        CHECK(record.lightCpuSeconds > 0);
        CHECK(record.cameraCpuSeconds > 0);
        CHECK(record.mergeCpuSeconds > 0);
        constexpr double kSlack = 1e-3;
        CHECK(record.lightCpuSeconds <= record.lightSeconds + kSlack);
        CHECK(record.cameraCpuSeconds <= record.cameraSeconds + kSlack);
        CHECK(record.mergeCpuSeconds <= record.mergeSeconds + kSlack);
        CHECK(record.lightSeconds + record.cameraSeconds + record.mergeSeconds <=
              record.wallSeconds + kSlack);
    }
}

TEST_CASE("A fractionally allocated render's batch variances average to its variance", "[render][variance]") {
    // 0.29 camera paths per pixel and iteration by fractional allocation: each batch's per-path variance is
    // over the render's mean paths, as `variance`, so the batches estimate the same D(p) and their mean over
    // pixels and batches matches the whole render's. Dividing by each batch's own paths would weigh a batch
    // with few of a pixel's paths by their inverse (1.055, se 0.009, here at 11.6 paths per pixel and batch,
    // more where the batches and the allocation line up). The tolerance: 4 standard errors of the mean of the
    // 32 batches' ratios (their spread measured here; fixed seed). Each pixel's batches over its own
    // variance, on the closed sphere, so that no pixel's noise outweighs the rest.
    const Scene scene = loadScene("sphere_analytic.scene", 16, 16);
    const SceneGeometry geometry(scene);
    RenderSettings settings = uniformSettings(scene, 200, 0.29, 0.05, 1, 7);
    settings.directLight = DirectLight::NextEvent;
    settings.rounding = RoundingRule::Fractional;
    const int iterations = 32 * 40;
    const PixelAccumulators pixels = renderBdpm(geometry, settings, iterations, 2);
    const ExrImage image =
        renderImage(scene, settings, pixels, iterations, std::vector<int>(scene.pixelCount(), 0));
    const std::vector<float>& variance = image.channels.at(run_schema::channel::kVariance);
    RunningStats batchRatio;
    for (int b = 0; b < run_schema::kVarianceBatches; ++b) {
        const std::vector<float>& batch = image.channels.at(run_schema::channel::varianceBatch(b));
        double sum = 0;
        for (size_t p = 0; p < batch.size(); ++p) {
            REQUIRE(variance[p] > 0);
            sum += batch[p] / variance[p];
        }
        batchRatio.add(sum / static_cast<double>(batch.size()));
    }
    INFO("mean batch / whole " << batchRatio.mean() << ", se " << batchRatio.standardError());
    CHECK(std::abs(batchRatio.mean() - 1) < 4 * batchRatio.standardError());
    CHECK(batchRatio.standardError() < 0.02);
}
