// Light paths (ref/light/): the photons each path leaves, Russian roulette by the albedo, and the power.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "ref/light/light_paths.h"
#include "tests/render_test_support.h"

using namespace bdpm;
using namespace bdpm::test;

namespace {

// The closed sphere of scenes/sphere_analytic.scene with its albedo set: every light ray hits a surface, so
// a path ends only by Russian roulette.
Scene closedSphere(double albedo) {
    Scene scene = loadScene("sphere_analytic.scene", 8, 8);
    scene.objects[0].albedo = albedo;
    return scene;
}

std::vector<Photon> tracePaths(const SceneGeometry& geometry, uint64_t seed, uint32_t first, uint32_t count,
                               LightTraceCounters& counters) {
    std::vector<Photon> photons;
    traceLightPaths(geometry, seed, 0, first, count, photons, counters);
    return photons;
}

}  // namespace

TEST_CASE("light paths: one photon per hit, generations 1, 2, ... in path order, the power unchanged",
          "[light]") {
    const Scene scene = closedSphere(0.5);
    const SceneGeometry geometry(scene);
    LightTraceCounters counters;
    const std::vector<Photon> photons = tracePaths(geometry, 7, 100, 2000, counters);
    // A closed scene: every ray traced hits, and leaves exactly one photon.
    CHECK(counters.photons == photons.size());
    CHECK(counters.rays == photons.size());
    uint32_t expectedPath = 100;
    uint16_t expectedGeneration = 1;
    for (const Photon& photon : photons) {
        // A new path starts at generation 1; within a path the generation counts the hits.
        if (photon.generation == 1 && expectedGeneration != 1) {
            ++expectedPath;
            expectedGeneration = 1;
        }
        REQUIRE(photon.lightPathIndex == expectedPath);
        REQUIRE(photon.generation == expectedGeneration);
        ++expectedGeneration;
        // Roulette with survival rho and weight rho/rho: the power stays Phi, not divided by N_L.
        REQUIRE(photon.power == scene.light.power);
        REQUIRE(std::fabs(length(photon.incidentDirection) - 1) < 1e-12);
        // On the unit sphere (vertices on it, facets at most 0.03 % inside).
        REQUIRE(length(photon.position - scene.light.position) == Approx(1).margin(1e-3));
    }
    // Every path left at least its first photon (closed scene) and the last index is the last path.
    CHECK(expectedPath == 100 + 2000 - 1);

    // Paths are pure functions of (seed, iteration, path index): traced in two chunks they are the same.
    LightTraceCounters firstHalf, secondHalf;
    std::vector<Photon> split = tracePaths(geometry, 7, 100, 700, firstHalf);
    const std::vector<Photon> rest = tracePaths(geometry, 7, 800, 1300, secondHalf);
    split.insert(split.end(), rest.begin(), rest.end());
    REQUIRE(split.size() == photons.size());
    for (size_t k = 0; k < split.size(); ++k) {
        REQUIRE(split[k].position.x == photons[k].position.x);
        REQUIRE(split[k].generation == photons[k].generation);
    }
    CHECK(firstHalf.rays + secondHalf.rays == counters.rays);
}

TEST_CASE("light paths: Russian roulette gives 1/(1 - rho) hits per path in a closed scene", "[light]") {
    for (const double albedo : {0.3, 0.5, 0.8}) {
        DYNAMIC_SECTION("rho = " << albedo) {
            const Scene scene = closedSphere(albedo);
            const SceneGeometry geometry(scene);
            const uint32_t paths = 40000;
            LightTraceCounters counters;
            const std::vector<Photon> photons = tracePaths(geometry, 3, 0, paths, counters);
            // Hits per path are geometric: P(n) = rho^(n-1) (1 - rho), mean 1/(1 - rho), variance
            // rho/(1 - rho)^2. 4.5 standard errors of the mean: a false alarm of 7e-6 per check (fixed seed).
            const double mean = static_cast<double>(photons.size()) / paths;
            const double standardError = std::sqrt(albedo / ((1 - albedo) * (1 - albedo)) / paths);
            CHECK(std::fabs(mean - 1 / (1 - albedo)) < 4.5 * standardError);
            // P(n >= g) = rho^(g-1): the fraction of paths reaching generation 2 and 3, binomial errors.
            for (const int generation : {2, 3}) {
                double reached = 0;
                for (const Photon& photon : photons) reached += photon.generation == generation ? 1 : 0;
                const double expected = std::pow(albedo, generation - 1);
                const double error = std::sqrt(expected * (1 - expected) / paths);
                INFO("generation " << generation);
                CHECK(std::fabs(reached / paths - expected) < 4.5 * error);
            }
            // Emission is isotropic: the first photons' incident directions average to 0; each component
            // has variance 1/3.
            Vec3 sum{0, 0, 0};
            for (const Photon& photon : photons)
                if (photon.generation == 1) sum = sum + photon.incidentDirection;
            const double componentError = std::sqrt(1.0 / 3.0 / paths);
            CHECK(std::fabs(sum.x / paths) < 4.5 * componentError);
            CHECK(std::fabs(sum.y / paths) < 4.5 * componentError);
            CHECK(std::fabs(sum.z / paths) < 4.5 * componentError);
        }
    }
}
