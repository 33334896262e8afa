// The wavefronts (light paths and camera paths cast one bounce of many paths at a time, in packets) against
// the one-path-at-a-time algorithm written out here: the same photons, merge vertices and direct light, bit
// for bit, in the same order; and the per-pixel camera times derived from counted rays.
#include <catch2/catch.hpp>
#include <cstring>
#include <vector>

#include "ref/camera/camera_wavefront.h"
#include "ref/core/sampling.h"
#include "ref/light/direct_light.h"
#include "ref/light/light_paths.h"
#include "tests/render_test_support.h"

using namespace bdpm;
using namespace bdpm::test;

namespace {

template <class T>
bool sameBits(const T& a, const T& b) {
    return std::memcmp(&a, &b, sizeof(T)) == 0;
}

bool samePhoton(const Photon& a, const Photon& b) {
    return sameBits(a.position, b.position) && sameBits(a.incidentDirection, b.incidentDirection) &&
           a.power == b.power && a.lightPathIndex == b.lightPathIndex && a.generation == b.generation;
}

bool sameMerge(const MergeVertex& a, const MergeVertex& b) {
    return sameBits(a.position, b.position) && sameBits(a.frontNormal, b.frontNormal) &&
           sameBits(a.scale, b.scale) && a.vertex == b.vertex;
}

// One light path at a time, every ray cast alone: the algorithm of paper_notes.md section 1, "Light paths".
std::vector<Photon> lightPathsOneByOne(const SceneGeometry& geometry, uint64_t seed, uint32_t first,
                                       uint32_t count) {
    std::vector<Photon> photons;
    const PointLight& light = geometry.scene().light;
    for (uint32_t pathIndex = first; pathIndex < first + count; ++pathIndex) {
        PathRng rng(seed, 0, RngRole::LightPath, pathIndex);
        const double u0 = rng.uniform(), u1 = rng.uniform();
        Ray ray{light.position, sampleUniformSphere(u0, u1)};
        for (int generation = 1; generation <= kMaxLightPathDepth; ++generation) {
            SurfacePoint surface;
            if (!geometry.intersect(ray, surface)) break;
            photons.push_back(
                {surface.position, ray.direction, light.power, pathIndex, static_cast<uint16_t>(generation)});
            const double survive = rng.uniform();
            const double v0 = rng.uniform(), v1 = rng.uniform();
            if (survive >= surface.albedo) break;
            ray = spawnRay(surface.position, surface.frontNormal,
                           sampleCosineHemisphere(surface.frontNormal, v0, v1), surface.triangle);
        }
    }
    return photons;
}

// One camera path at a time, every ray cast alone (paper_notes.md section 1, "Camera paths").
struct OnePath {
    std::vector<MergeVertex> merges;
    double direct = 0;
};
OnePath cameraPathAlone(const SceneGeometry& geometry, const MergeSettings& settings,
                        const PinholeModel& camera, uint64_t seed, int pixel, int path) {
    OnePath result;
    const int width = geometry.scene().camera.width;
    PathRng rng(seed, 0, RngRole::CameraPath,
                (static_cast<uint64_t>(pixel) << 32) | static_cast<uint64_t>(path));
    const double jitterX = rng.uniform(), jitterY = rng.uniform();
    Ray ray = camera.generateRay((pixel % width) + jitterX, (pixel / width) + jitterY);
    const double kernel = 1.0 / (kPi * settings.radius * settings.radius);
    double throughput = 1.0;
    uint64_t shadowRays = 0;
    for (int vertex = 1; vertex <= settings.diffuseDepth + 1; ++vertex) {
        SurfacePoint surface;
        if (!geometry.intersect(ray, surface)) break;
        const bool lastVertex = vertex == settings.diffuseDepth + 1;
        if (settings.directLight == DirectLight::NextEvent && !lastVertex)
            result.direct += throughput * directRadiance(geometry, surface, shadowRays);
        else
            result.merges.push_back({surface.position, surface.frontNormal,
                                     throughput * surface.albedo * kInvPi * kernel, vertex});
        if (lastVertex) break;
        const double u0 = rng.uniform(), u1 = rng.uniform();
        throughput *= surface.albedo;
        ray = spawnRay(surface.position, surface.frontNormal,
                       sampleCosineHemisphere(surface.frontNormal, u0, u1), surface.triangle);
    }
    return result;
}

}  // namespace

TEST_CASE("light wavefront: the photons of tracing the paths one by one, bit for bit, in path order",
          "[light][wavefront]") {
    // The Cornell box: paths end by roulette (or escape) at different bounces, so the wavefront holds the
    // photons in another order than path order from the second generation on; the binary BVH casts the
    // packets one ray at a time, the flat scan (Automatic) as packets.
    const Scene scene = loadScene("cornell_paper.scene", 8, 8);
    for (RayCasterKind kind : {RayCasterKind::Automatic, RayCasterKind::BinaryBvh}) {
        const SceneGeometry geometry(scene, kind);
        LightTraceCounters counters;
        std::vector<Photon> photons = {Photon{}};  // the wavefront appends after what is there
        traceLightPaths(geometry, 21, 0, 500, 1500, photons, counters);
        const std::vector<Photon> expected = lightPathsOneByOne(geometry, 21, 500, 1500);
        REQUIRE(photons.size() == expected.size() + 1);
        CHECK(counters.photons == expected.size());
        for (size_t k = 0; k < expected.size(); ++k) REQUIRE(samePhoton(photons[k + 1], expected[k]));
    }
}

TEST_CASE("camera wavefront: each path's merges and direct light are those of the path traced alone",
          "[camera][wavefront]") {
    const Scene scene = loadScene("cornell_paper.scene", 16, 16);
    const SceneGeometry geometry(scene);
    const PinholeModel camera(scene.camera);
    for (DirectLight direct : {DirectLight::NextEvent, DirectLight::Photons})
        for (int bdd : {1, 3}) {
            MergeSettings settings;
            settings.diffuseDepth = bdd;
            settings.directLight = direct;
            settings.radius = 0.01 * scene.sceneSize();
            // Pixels 40..44: one with more paths than a wavefront group (kWavefrontPaths), so the groups'
            // seam falls inside a pixel, one with none.
            CameraWavefront wavefront;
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

TEST_CASE("camera time per pixel: maps from one camera map predict the camera time of another",
          "[render][timing]") {
    // t_C(p) per camera path, measured with N_C = 1 on the left half and 8 on the right, predicts
    // sum_p N'(p) t_C(p) for N' = 3 on the left and 1 on the right (half the rays, on the other walls).
    // Both are thread CPU times of one thread, run back to back, so a busy neighbour changes little. The
    // band of 25 % is a sanity bound for a shared machine: measured here, 1-12 % over the measured time
    // (paper_notes.md section 8). A t_C that ignored the rays a pixel casts (equal per pixel) would predict
    // 0.44 of the measured time and one that fell on a job's first pixel 256 times more.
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
    ThreadPool pool(1);
    BdpmRenderer timed(geometry, measured, pool), predicted(geometry, other, pool);
    double measuredTime = 0;
    for (int iteration = 0; iteration < 6; ++iteration) {
        timed.renderIteration(iteration);
        measuredTime += predicted.renderIteration(iteration).cameraCpuSeconds;
    }
    const PixelAccumulators& maps = timed.accumulators();
    const PixelAccumulators& paths = predicted.accumulators();
    double prediction = 0;
    for (int p = 0; p < scene.pixelCount(); ++p)
        prediction += maps.cameraSeconds[p] / static_cast<double>(maps.cameraPathCount[p]) *
                      static_cast<double>(paths.cameraPathCount[p]);
    INFO("predicted " << prediction << " s, measured " << measuredTime << " s");
    CHECK(prediction / measuredTime == Approx(1).epsilon(0.25));
}
