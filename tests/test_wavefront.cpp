// The wavefronts (light paths and camera paths cast one bounce of many paths at a time, in packets) against
// the reference that traces one path at a time (traceLightPaths, traceCameraVertices, --pipeline paths): the
// same photons, merge vertices, direct light and images, bit for bit, in the same order; and the per-pixel
// camera times derived from counted rays.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "ref/camera/camera_wavefront.h"
#include "ref/core/sampling.h"
#include "ref/light/direct_light.h"
#include "ref/light/light_paths.h"
#include "ref/render/render_json.h"
#include "tests/bit_compare.h"
#include "tests/render_test_support.h"

using namespace bdpm;
using namespace bdpm::test;

namespace {

bool samePhoton(const Photon& a, const Photon& b) {
    return sameBits(a.position, b.position) && sameBits(a.incidentDirection, b.incidentDirection) &&
           a.power == b.power && a.lightPathIndex == b.lightPathIndex && a.generation == b.generation;
}

bool sameMerge(const MergeVertex& a, const MergeVertex& b) {
    return sameBits(a.position, b.position) && sameBits(a.frontNormal, b.frontNormal) &&
           sameBits(a.scale, b.scale) && a.vertex == b.vertex;
}

// One camera path traced alone by the reference (traceCameraVertices), its primary ray as the renderer
// makes it.
struct OnePath {
    std::vector<MergeVertex> merges;
    double direct = 0;
};
OnePath cameraPathAlone(const SceneGeometry& geometry, const MergeSettings& settings,
                        const PinholeModel& camera, uint64_t seed, int pixel, int path) {
    OnePath result;
    CameraPathStart start =
        startCameraPath(camera, geometry.scene().camera.width, seed, 0, pixel, static_cast<uint32_t>(path));
    CameraTraceCounters counters;
    result.direct = traceCameraVertices(geometry, settings, start.ray, start.rng, counters, result.merges);
    return result;
}

bool sameStats(const WeightedRunningStats& a, const WeightedRunningStats& b) {
    return a.count() == b.count() && sameBits(a.weightSum(), b.weightSum()) && sameBits(a.mean(), b.mean()) &&
           sameBits(a.sumWeightedSquaredDeviations(), b.sumWeightedSquaredDeviations());
}

}  // namespace

TEST_CASE("light wavefront: the photons of tracing the paths one by one, bit for bit, in path order",
          "[light][wavefront]") {
    // The Cornell box: paths end by roulette (or escape) at different bounces, so the wavefront holds the
    // photons in another order than path order from the second generation on; the binary BVH casts the
    // packets one ray at a time, the flat scan (Automatic) as packets. With the ball (102 triangles) the
    // one-by-one paths cast through the flat scan's single-ray prefilter and the wavefront through its
    // packets.
    const Scene cornell = loadScene("cornell_paper.scene", 8, 8),
                ball = loadScene("cornell_ball.scene", 8, 8);
    const std::pair<const Scene*, RayCasterKind> cases[] = {{&cornell, RayCasterKind::Automatic},
                                                            {&cornell, RayCasterKind::BinaryBvh},
                                                            {&ball, RayCasterKind::Automatic}};
    for (const auto& [scene, kind] : cases) {
        const SceneGeometry geometry(*scene, kind);
        LightTraceCounters counters;
        std::vector<Photon> photons = {Photon{}};  // the wavefront appends after what is there
        traceLightPathsAsWavefront(geometry, 21, 0, 500, 1500, photons, counters);
        std::vector<Photon> expected;
        LightTraceCounters expectedCounters;
        traceLightPaths(geometry, 21, 0, 500, 1500, expected, expectedCounters);
        REQUIRE(photons.size() == expected.size() + 1);
        CHECK(counters.photons == expected.size());
        CHECK(counters.rays == expectedCounters.rays);
        for (size_t k = 0; k < expected.size(); ++k) REQUIRE(samePhoton(photons[k + 1], expected[k]));
    }
}

TEST_CASE("camera wavefront: each path's merges and direct light are those of the path traced alone",
          "[camera][wavefront]") {
    // On the Cornell box every ray goes through the flat scan; with the ball (102 triangles) the paths alone
    // cast their shadow rays through the binary BVH, the wavefront through the flat packets.
    const std::string sceneFile =
        GENERATE(std::string("cornell_paper.scene"), std::string("cornell_ball.scene"));
    const Scene scene = loadScene(sceneFile, 16, 16);
    const SceneGeometry geometry(scene);
    if (sceneFile == "cornell_ball.scene" && simd::kVectorLanes >= 8) {
        REQUIRE(geometry.rayCaster().anyHitKind() == RayCasterKind::BinaryBvh);
        REQUIRE(geometry.rayCaster().arrayKind() == RayCasterKind::Flat);
    }
    const PinholeModel camera(scene.camera);
    for (DirectLight direct : {DirectLight::NextEvent, DirectLight::Photons})
        for (int bdd : {1, 3}) {
            MergeSettings settings;
            settings.diffuseDepth = bdd;
            settings.directLight = direct;
            settings.radius = 0.01 * scene.sceneSize();
            // Pixels 40..44: one with more paths than a wavefront group (kWavefrontPaths), so the groups'
            // seam falls inside a pixel, one with none.
            CameraJob wavefront;
            wavefront.pixelPathCount = {3, static_cast<int>(kWavefrontPaths) + 5, 0, 1, 7};
            CameraTraceCounters counters;
            traceCameraJob(geometry, settings, camera, 5, 0, 40, false, wavefront, counters);
            uint32_t path = 0, merge = 0;
            uint64_t rays = 0;
            for (int k = 0; k < 5; ++k) {
                rays += wavefront.pixelRays[k];
                for (int j = 0; j < wavefront.pixelPathCount[k]; ++j, ++path) {
                    const OnePath alone = cameraPathAlone(geometry, settings, camera, 5, 40 + k, j);
                    REQUIRE(sameBits(wavefront.pathDirect[path], alone.direct));
                    REQUIRE(wavefront.pathMergeEnd[path] - merge == alone.merges.size());
                    for (const MergeVertex& vertex : alone.merges)
                        REQUIRE(sameMerge(wavefront.merges[merge++], vertex));
                }
            }
            CHECK(path == wavefront.pathMergeEnd.size());
            // The counted rays per pixel add up to the counters', and every path casts at least its primary.
            CHECK(rays == counters.rays);
            CHECK(wavefront.pixelRays[1] >= static_cast<uint32_t>(wavefront.pixelPathCount[1]));
            CHECK(wavefront.pixelRays[2] == 0);
            uint64_t shadowRays = 0;
            for (uint32_t count : wavefront.pixelShadowRays) shadowRays += count;
            CHECK(shadowRays == counters.shadowRays);
            CHECK((direct == DirectLight::Photons) == (shadowRays == 0));
        }
}

TEST_CASE("camera time per pixel: the job's measured time shared out by counted rays", "[render][timing]") {
    // The left half of the image traces 1 camera path per pixel, the right half 6: in the closed box every
    // path casts BDD + 1 closest-hit rays and about the same shadow rays, so a right pixel's t_C is about 6
    // times a left pixel's of the same job. The share of each job adds up to the job's camera-phase thread
    // CPU time less what lies outside traceCameraJob (rounding N_C), so the pixels' sum lies within the
    // iterations' measured T_C.
    const Scene scene = loadScene("cornell_paper.scene", 32, 16);
    const SceneGeometry geometry(scene);
    RenderSettings settings = uniformSettings(scene, 4000, 1, 0.02, 1, 17);
    settings.directLight = DirectLight::NextEvent;
    settings.timePixels = true;
    settings.pipeline = RenderPipeline::Wavefront;
    for (int p = 0; p < scene.pixelCount(); ++p) settings.cameraRays[p] = (p % 32) < 16 ? 1.0 : 6.0;
    ThreadPool pool(1);
    BdpmRenderer renderer(geometry, settings, pool);
    double cameraCpu = 0;
    for (int iteration = 0; iteration < 3; ++iteration)
        cameraCpu += renderer.renderIteration(iteration).cameraCpuSeconds;
    const std::vector<double>& tC = renderer.accumulators().cameraSeconds;
    double sum = 0, left = 0, right = 0;
    for (int p = 0; p < scene.pixelCount(); ++p) {
        REQUIRE(tC[p] > 0);
        sum += tC[p];
        ((p % 32) < 16 ? left : right) += tC[p];
    }
    CHECK(sum <= cameraCpu * (1 + 1e-9));
    CHECK(sum >= 0.5 * cameraCpu);
    // Shadow rays depend on the vertex (the light behind the surface casts none): 6 within 15 %.
    CHECK(right / left == Approx(6).epsilon(0.15));
}

namespace {

constexpr int kTimedIterations = 24;

// The camera time of `other`'s rays that the t_C(p) maps of `measured` predict, over the time they take:
// sum_p N'(p) t_C(p) / measured T_C, both renderers run iteration by iteration on one thread.
double predictedOverMeasuredCameraTime(const SceneGeometry& geometry, const RenderSettings& measured,
                                       const RenderSettings& other) {
    ThreadPool pool(1);
    BdpmRenderer timed(geometry, measured, pool), predicted(geometry, other, pool);
    double measuredTime = 0;
    for (int iteration = 0; iteration < kTimedIterations; ++iteration) {
        timed.renderIteration(iteration);
        measuredTime += predicted.renderIteration(iteration).cameraCpuSeconds;
    }
    const PixelAccumulators& maps = timed.accumulators();
    const PixelAccumulators& paths = predicted.accumulators();
    double prediction = 0;
    for (size_t p = 0; p < maps.cameraSeconds.size(); ++p)
        prediction += maps.cameraSeconds[p] / static_cast<double>(maps.cameraPathCount[p]) *
                      static_cast<double>(paths.cameraPathCount[p]);
    return prediction / measuredTime;
}

}  // namespace

TEST_CASE("camera time per pixel: maps from one camera map predict the camera time of another",
          "[render][timing]") {
    // t_C(p) per camera path, measured with N_C = 1 on the left half and 8 on the right, predicts
    // sum_p N'(p) t_C(p) for N' = 3 on the left and 1 on the right (half the rays, on the other walls): the
    // wavefront's maps from counted rays, and the one-path renderer's maps clocked pixel by pixel. Thread
    // CPU times of one thread, run back to back, so a busy neighbour changes little. Measured here
    // (paper_notes section 8): counted maps 0.95-1.13 of the measured time, clocked ones 1.10-1.75 (a clock
    // pair per pixel costs more than its calibrated reading cost when the pixel's path takes a microsecond).
    // So the counted maps must predict within 25 % (a sanity bound for a shared machine; a t_C that ignored
    // the rays a pixel casts would predict 0.44 of the measured time, and one that fell on a job's first
    // pixel kPixelsPerTimedJob = 512 times more) and at least as well as the clocked maps, with 10 % to
    // spare for the noise of the iterations. With 6 iterations the counted maps read 1.27 once in 30 runs
    // beside a 2-thread load (stop 26); with 24, 0.91-1.04 alone and 0.94-1.09 beside the load over 30 runs
    // each.
    const Scene scene = loadScene("cornell_paper.scene", 64, 32);
    const SceneGeometry geometry(scene);
    RenderSettings measured = uniformSettings(scene, 4000, 1, 0.02, 1, 18);
    measured.directLight = DirectLight::NextEvent;
    measured.timePixels = true;
    RenderSettings other = measured;
    other.timePixels = false;
    for (int p = 0; p < scene.pixelCount(); ++p) {
        const bool left = (p % 64) < 32;
        measured.cameraRays[p] = left ? 1.0 : 8.0;
        other.cameraRays[p] = left ? 3.0 : 1.0;
    }
    const double clocked = predictedOverMeasuredCameraTime(geometry, measured, other);
    measured.pipeline = other.pipeline = RenderPipeline::Wavefront;
    const double counted = predictedOverMeasuredCameraTime(geometry, measured, other);
    INFO("predicted / measured camera time: counted maps " << counted << ", clocked maps " << clocked);
    CHECK(counted == Approx(1).epsilon(0.25));
    CHECK(std::abs(std::log(counted)) <= std::abs(std::log(clocked)) + std::log(1.1));
}

TEST_CASE("pipelines: the wavefront renders the one-path renderer's accumulators bit for bit",
          "[render][wavefront]") {
    // Every per-pixel sum, count, running statistic and variance batch after 5 iterations, both direct-light
    // modes, BDD 1 and 2, a camera map with 0, 1 and many paths per pixel, on 1 and 2 threads: the pipelines
    // differ only in when rays are cast, never in what a path draws or records.
    const Scene scene = loadScene("cornell_paper.scene", 24, 20);
    const SceneGeometry geometry(scene);
    for (DirectLight direct : {DirectLight::NextEvent, DirectLight::Photons})
        for (int bdd : {1, 2}) {
            RenderSettings settings = uniformSettings(scene, 3000, 1, 0.02, bdd, 29);
            settings.directLight = direct;
            settings.rounding = RoundingRule::Fractional;
            for (int p = 0; p < scene.pixelCount(); ++p) settings.cameraRays[p] = 0.05 * (p % 61);
            const PixelAccumulators reference = renderBdpm(geometry, settings, 5, 1);
            settings.pipeline = RenderPipeline::Wavefront;
            for (int threads : {1, 2}) {
                const PixelAccumulators wavefront = renderBdpm(geometry, settings, 5, threads);
                for (int p = 0; p < scene.pixelCount(); ++p) {
                    REQUIRE(sameBits(wavefront.pathLuminanceSum[p], reference.pathLuminanceSum[p]));
                    REQUIRE(wavefront.cameraPathCount[p] == reference.cameraPathCount[p]);
                    REQUIRE(sameStats(wavefront.pathEstimate[p], reference.pathEstimate[p]));
                    REQUIRE(wavefront.iterationEstimate[p].count() == reference.iterationEstimate[p].count());
                    REQUIRE(sameBits(wavefront.iterationEstimate[p].sumSquaredDeviations(),
                                     reference.iterationEstimate[p].sumSquaredDeviations()));
                }
                for (size_t k = 0; k < reference.batchEstimate.size(); ++k)
                    REQUIRE(sameStats(wavefront.batchEstimate[k], reference.batchEstimate[k]));
            }
        }
}
