// Hard numerical cases: a scene far from the origin and at extreme scales, merge radii from 1e-6 to 0.5 of
// the scene, the optimiser at extreme eps, coefficient ratios and degenerate maps, and running statistics
// over 10^8 values. Each tolerance is derived where it is stated.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <vector>

#include "ref/core/error.h"
#include "ref/core/rng.h"
#include "ref/optimiser/optimiser.h"
#include "ref/optimiser/paper_formulas.h"
#include "ref/optimiser/ray_rounding.h"
#include "ref/photon/photon_grid.h"
#include "ref/statistics/running_stats.h"
#include "tests/allocation_probe.h"
#include "tests/render_test_support.h"

namespace {

using namespace bdpm;

constexpr double kInfinity = std::numeric_limits<double>::infinity();
// Exact integer sums of 10^8 squares of 20-bit integers need more than 64 bits (a GCC and clang extension).
__extension__ typedef __int128 Int128;

double relativeError(double value, double expected) {
    return expected == 0 ? std::fabs(value) : std::fabs(value - expected) / std::fabs(expected);
}

// ---------------------------------------------------------------- invariance

struct Render {
    std::vector<double> mean;
    std::vector<double> standardError;  // of the K-iteration mean, per pixel
};

Render renderCornell(double scale, const Vec3& offset) {
    Scene scene = test::loadScene("cornell_paper.scene", 32, 32);
    transformScene(scene, scale, offset);
    // Irradiance Phi cos / (4 pi d^2) keeps its value when distances scale by s and Phi by s^2; the radius
    // is a fraction of the scene size, so the kernel 1/(pi R^2) scales as the photon density.
    scene.light.power *= scale * scale;
    const SceneGeometry geometry(scene);
    const RenderSettings settings = test::uniformSettings(scene, 2000, 2, 0.03, 1, 11);
    const PixelAccumulators pixels = test::renderBdpm(geometry, settings, 16, 2);
    Render render;
    render.mean = pixels.meanLuminance();
    for (const RunningStats& stats : pixels.iterationEstimate)
        render.standardError.push_back(stats.standardError());
    return render;
}

}  // namespace

TEST_CASE("hard cases: the Cornell box far from the origin and at scales 1e-4 and 1e4 gives the same image",
          "[hard]") {
    const Render reference = renderCornell(1.0, Vec3{0, 0, 0});
    struct Variant {
        const char* name;
        double scale;
        Vec3 offset;
    };
    for (const Variant& variant :
         {Variant{"translated by 1e6", 1.0, Vec3{1e6, -1e6, 1e6}},
          Variant{"scaled by 1e-4", 1e-4, Vec3{0, 0, 0}}, Variant{"scaled by 1e4", 1e4, Vec3{0, 0, 0}},
          // A box of 0.0555 units at 1e6: its coordinates keep only 2e-9 of its size.
          Variant{"scaled by 1e-4 and translated by 1e6", 1e-4, Vec3{1e6, -1e6, 1e6}}}) {
        INFO(variant.name);
        const Render render = renderCornell(variant.scale, variant.offset);
        // If the two renders were independent with the measured standard errors, the sum of the squared
        // differences over their combined variances would be chi-square with one degree per pixel: mean N,
        // standard deviation sqrt(2N). The same seed only makes it smaller; a scale-dependent bias (an
        // absolute epsilon, a lost merge) adds sum bias^2/se^2 and pushes it past N + 4 sqrt(2N).
        double chiSquare = 0, largestRatio = 0, meanA = 0, meanB = 0;
        int pixels = 0;
        for (size_t p = 0; p < render.mean.size(); ++p) {
            REQUIRE(std::isfinite(render.mean[p]));
            const double difference = render.mean[p] - reference.mean[p];
            const double variance = reference.standardError[p] * reference.standardError[p] +
                                    render.standardError[p] * render.standardError[p];
            meanA += reference.mean[p];
            meanB += render.mean[p];
            if (variance == 0) {
                // No noise (the pixel sees nothing that merges): both must be the same number.
                CHECK(difference == 0);
                continue;
            }
            chiSquare += difference * difference / variance;
            largestRatio = std::max(largestRatio, std::fabs(difference) / std::sqrt(variance));
            ++pixels;
        }
        std::printf(
            "hard cases: Cornell box %s: chi-square %.3g over %d pixels, largest |difference|/error %.3g, "
            "image mean relative difference %.3g\n",
            variant.name, chiSquare, pixels, largestRatio, relativeError(meanB, meanA));
        CHECK(pixels > 900);
        CHECK(chiSquare <= pixels + 4 * std::sqrt(2.0 * pixels));
    }
}

TEST_CASE("hard cases: merge radii from 1e-6 to 0.5 of the scene give defined images", "[hard]") {
    Scene scene = test::loadScene("cornell_paper.scene", 16, 16);
    const SceneGeometry geometry(scene);
    for (const double radius : {1e-6, 1e-4, 1e-2, 0.1, 0.5}) {
        INFO("radius " << radius << " of the scene size");
        const RenderSettings settings = test::uniformSettings(scene, 1000, 1, radius, 1, 5);
        ThreadPool pool(2);
        BdpmRenderer renderer(geometry, settings, pool);
        uint64_t found = 0, queries = 0;
        for (int k = 0; k < 2; ++k) {
            const IterationRecord record = renderer.renderIteration(k);
            found += record.photonsFound;
            queries += record.queries;
        }
        const std::vector<double> image = renderer.accumulators().meanLuminance();
        double mean = 0;
        for (const double value : image) {
            REQUIRE(std::isfinite(value));
            REQUIRE(value >= 0);
            mean += value / static_cast<double>(image.size());
        }
        std::printf("hard cases: radius %g: %llu photons found by %llu queries, image mean %.4g\n", radius,
                    static_cast<unsigned long long>(found), static_cast<unsigned long long>(queries), mean);
        CHECK(queries > 0);
        // Black where nothing merges: with no photon found the image is exactly 0, not NaN.
        if (found == 0) CHECK(mean == 0);
        // About 4000 photons on 1.8e6 square units: a disc of radius 1e-6 * 555 holds 2e-9 of them per query,
        // so nothing merges; from 1e-2 on (a disc of 97 square units, 0.2 photons) many queries find photons.
        if (radius == 1e-6) CHECK(found == 0);
        if (radius >= 1e-2) CHECK(mean > 0);
    }
}

TEST_CASE("hard cases: the photon grid's memory does not depend on the radius", "[hard][grid]") {
    // 20000 photons in a box of size 1: radii from 1e-6 to 0.5 change the cell size, not what is stored.
    // The grid holds the photons and a table of buckets sized by the photon count (a hash grid), so what
    // build() allocates is bounded by a constant times the photon count whatever the radius: here at most 4
    // photon copies' worth (the copy, the bucket table of < 8 entries per photon, the build's 20 bytes of
    // scratch per photon).
    std::vector<Photon> photons(20000);
    PathRng rng(3, 0, RngRole::Test, 0);
    for (Photon& photon : photons) {
        photon.position = Vec3{rng.uniform(), rng.uniform(), rng.uniform()};
        photon.incidentDirection = Vec3{0, -1, 0};
        photon.power = 1;
    }
    const uint64_t bound = 4 * photons.size() * sizeof(Photon);
    for (const double radius : {1e-6, 1e-4, 1e-2, 0.1, 0.5}) {
        INFO("radius " << radius);
        PhotonGrid grid;
        uint64_t allocated = 0;
        {
            const test::AllocationProbe probe(bound);
            grid.build(photons, radius);
            allocated = probe.requestedBytes();
        }
        if (test::AllocationProbe::available()) {
            std::printf("hard cases: photon grid at radius %g: %.1f bytes per photon built\n", radius,
                        static_cast<double>(allocated) / static_cast<double>(photons.size()));
            CHECK(allocated <= bound);
        }
        // A query at the radius finds what the brute force finds (the grid still works at the extremes).
        const Vec3 centre{0.5, 0.5, 0.5};
        size_t found = 0, expected = 0;
        grid.query(centre, Vec3{0, 1, 0}, radius, [&](const Photon&) { ++found; });
        for (const Photon& photon : photons)
            expected += lengthSquared(photon.position - centre) <= radius * radius;
        CHECK(found == expected);
    }
}

// ---------------------------------------------------------------- optimiser

namespace {

TimingSums cornellLikeSums() {
    TimingSums sums;
    sums.tL = 2.5e-7;
    sums.Abar = 61.9;
    sums.Bbar = 0.356;
    sums.hatAtC = 1.25e-2;
    sums.hatAtM = 3.5e-9;
    sums.hatBtC = 7.5e-5;
    sums.hatBtM = 1.0e-11;
    return sums;
}

// The rays of the formulas are quotients, products, square roots and sums of positive terms (no
// subtraction), each with a relative rounding of at most 2^-53; the longest chain, (S) after (7)-(8), has
// about 40 of them: 40 * 1.1e-16 = 4.4e-15, so 1e-13 leaves a margin of 20.
constexpr double kChainTolerance = 1e-13;

}  // namespace

TEST_CASE("hard cases: (7)-(8) and the optimum at eps from 1e-12 to 1e6", "[hard][optimiser]") {
    const TimingSums sums = cornellLikeSums();
    const std::vector<double> A = {61.9, 10.0, 200.0, 0.5}, B = {0.356, 0.1, 1.0, 0.0},
                              C = {0.12, 0.0, 1.0, 3.0};
    double previousRays = kInfinity;
    for (const double eps : {1e-12, 1e-9, 1e-6, 1e-3, 1.0, 1e3, 1e6}) {
        INFO("eps " << eps);
        const RaysForTolerance rays = raysForTolerance(sums, eps);
        REQUIRE(std::isfinite(rays.meanCameraRays));
        REQUIRE(rays.meanCameraRays > 0);
        REQUIRE(std::isfinite(rays.lightPaths));
        REQUIRE(rays.lightPaths > 0);
        // Tighter tolerance, more rays: n_C falls monotonically in eps.
        CHECK(rays.meanCameraRays < previousRays);
        previousRays = rays.meanCameraRays;
        // sigma_min(n_C) - sigma_inf = eps sigma_inf, in the cancellation-free form.
        CHECK(relativeError(sigmaMinExcess(sums, rays.meanCameraRays), eps * sigmaInf(sums)) <
              kChainTolerance);
        CHECK(relativeError(rays.lightPaths, optimalLightPaths(sums, rays.meanCameraRays)) < kChainTolerance);

        for (const bool keepLightTerm : {false, true}) {
            const OptimalRays optimum = optimise(A, B, C, sums, eps, 5, 50, keepLightTerm);
            CHECK(optimum.meanCameraRays >= 5);
            CHECK(optimum.meanCameraRays <= 50);
            CHECK(optimum.cameraRaysClamped == (rays.meanCameraRays < 5 || rays.meanCameraRays > 50));
            CHECK(optimum.lightPathCount >= 1);
            CHECK(std::isfinite(optimum.sigmaPredicted));
            CHECK(std::isfinite(optimum.iterationTimePredicted));
            const double mean =
                std::accumulate(optimum.cameraRayMap.begin(), optimum.cameraRayMap.end(), 0.0) /
                static_cast<double>(A.size());
            CHECK(relativeError(mean, optimum.meanCameraRays) < kChainTolerance);
        }
    }
}

TEST_CASE("hard cases: timing sums scaled by 1e-100..1e100 give the same rays", "[hard][optimiser]") {
    // n_C and N_L of (6)-(8) are dimensionless: scaling A and B (hence Abar, Bbar and every hat sum) by k
    // leaves them unchanged. Intermediate products reach k^1.5 = 1e150, far from overflow.
    const TimingSums sums = cornellLikeSums();
    const RaysForTolerance reference = raysForTolerance(sums, 0.05);
    for (const double k : {1e-100, 1e-50, 1e-10, 1e10, 1e50, 1e100}) {
        INFO("k " << k);
        TimingSums scaled = sums;
        scaled.Abar *= k;
        scaled.Bbar *= k;
        scaled.hatAtC *= k;
        scaled.hatAtM *= k;
        scaled.hatBtC *= k;
        scaled.hatBtM *= k;
        const RaysForTolerance rays = raysForTolerance(scaled, 0.05);
        CHECK(relativeError(rays.meanCameraRays, reference.meanCameraRays) < kChainTolerance);
        CHECK(relativeError(rays.lightPaths, reference.lightPaths) < kChainTolerance);
    }
}

TEST_CASE("hard cases: (5) over coefficients spanning 1e-12 to 1e12 between pixels", "[hard][optimiser]") {
    // 25 pixels with A from 1e-12 to 1e12 (and B a thousandth, C a tenth of A): the map's mean is n_C and
    // D(p) of (4) is the same in every pixel, each to a few roundings (the sum of the clamped values is
    // dominated by its largest terms, so the mean carries ~25 roundings of 2^-53: 3e-15; 1e-13 allows for the
    // ratios).
    std::vector<double> A, B, C;
    for (int p = 0; p < 25; ++p) {
        A.push_back(std::pow(10.0, -12.0 + p));
        B.push_back(1e-3 * A.back());
        C.push_back(0.1 * A.back());
    }
    const double lightPaths = 1e4, meanRays = 20;
    const CameraRayMap map = cameraRayMap(A, B, lightPaths, meanRays);
    const double mean = std::accumulate(map.rays.begin(), map.rays.end(), 0.0) / 25.0;
    CHECK(relativeError(mean, meanRays) < 1e-13);
    const double noise = (map.Abar / lightPaths + map.Bbar) / meanRays;
    for (size_t p = 0; p < A.size(); ++p) {
        INFO("pixel " << p);
        REQUIRE(map.rays[p] > 0);
        CHECK(relativeError(varianceNoLightTerm(A[p], B[p], lightPaths, map.rays[p]), noise) < 1e-13);
        // Every rounding rule takes the tiny counts: the paper's gives its floor of 1, the others 0 or 1.
        CHECK(paperRound(map.rays[p]) >= 1);
        CHECK(stochasticRound(map.rays[p], 1, 0, p) <= std::ceil(map.rays[p]));
    }
    // The exact variant: homogeneous D'(p) = D0 with the mean n_C, found by bisection to adjacent doubles.
    const ExactCameraRayMap exact = cameraRayMapWithLightTerm(A, B, C, lightPaths, meanRays);
    const double exactMean = std::accumulate(exact.rays.begin(), exact.rays.end(), 0.0) / 25.0;
    CHECK(relativeError(exactMean, meanRays) < 1e-12);
    for (size_t p = 0; p < A.size(); ++p) {
        INFO("pixel " << p);
        REQUIRE(exact.rays[p] > 0);
        CHECK(relativeError(variancePaper(A[p], B[p], C[p], lightPaths, exact.rays[p]), exact.noiseLevel) <
              1e-12);
    }
}

TEST_CASE("hard cases: empty, all-zero and negative coefficient maps give defined, named answers",
          "[hard][optimiser]") {
    const TimingSums sums = cornellLikeSums();
    SECTION("pixels with V = B = C = 0 get no rays and are counted; the others keep the mean") {
        const std::vector<double> A = {0, 4, 0, 1}, B = {0, 0.5, 0, 0.25}, C = {0, 0.1, 0, 0};
        for (const bool keepLightTerm : {false, true}) {
            const OptimalRays optimum = optimise(A, B, C, sums, 0.05, 5, 50, keepLightTerm);
            CHECK(optimum.emptyPixelCount == 2);
            CHECK(optimum.cameraRayMap[0] == 0);
            CHECK(optimum.cameraRayMap[2] == 0);
            CHECK(relativeError(optimum.cameraRayMap[1] + optimum.cameraRayMap[3],
                                4 * optimum.meanCameraRays) < kChainTolerance);
            // The paper's rounding gives empty pixels its floor of one ray.
            CHECK(paperRound(optimum.cameraRayMap[0]) == 1);
        }
    }
    SECTION("every pixel zero: no pixel can use rays; the map is zero and D0 infinite") {
        const std::vector<double> zero(16, 0.0);
        const CameraRayMap map = cameraRayMap(zero, zero, 1e4, 20);
        CHECK(map.emptyPixelCount == 16);
        CHECK(map.Abar == 0);
        CHECK(map.Bbar == 0);
        for (const double rays : map.rays) CHECK(rays == 0);
        const ExactCameraRayMap exact = cameraRayMapWithLightTerm(zero, zero, zero, 1e4, 20);
        CHECK(exact.noiseLevel == kInfinity);
        CHECK(exact.emptyPixelCount == 16);
        CHECK(exact.irreduciblePixelCount == 0);
        for (const bool keepLightTerm : {false, true}) {
            const OptimalRays optimum = optimise(zero, zero, zero, sums, 0.05, 5, 50, keepLightTerm);
            CHECK(optimum.emptyPixelCount == 16);
            CHECK(optimum.meanCameraRays == 5);  // (7)-(8) give 0 (sigma_min does not depend on n_C): clamped
            CHECK(optimum.lightPathCount >= 1);
            CHECK(std::isfinite(optimum.sigmaPredicted));
            CHECK(std::isfinite(optimum.iterationTimePredicted));
            for (const double rays : optimum.cameraRayMap) CHECK(rays == 0);
        }
    }
    SECTION("negative B or C are clamped to 0 and counted") {
        const std::vector<double> A = {4, 4, 4, 4}, B = {0.5, -0.5, 0.5, -1e-30}, C = {0.1, 0.1, -0.1, 0.1};
        const CameraRayMap map = cameraRayMap(A, B, 1e4, 20);
        CHECK(map.negativePixelCount == 2);
        CHECK(map.Bbar == Approx(0.25).epsilon(1e-15));
        // A clamped B is 0: the pixel gets the rays of A alone.
        CHECK(map.rays[1] == Approx(map.rays[3]).epsilon(1e-15));
        const ExactCameraRayMap exact = cameraRayMapWithLightTerm(A, B, C, 1e4, 20);
        CHECK(exact.negativePixelCount == 3);
        for (const double rays : exact.rays) CHECK(rays > 0);
        const OptimalRays optimum = optimise(A, B, C, sums, 0.05, 5, 50, true);
        CHECK(optimum.negativePixelCount == 3);
        for (const double rays : optimum.cameraRayMap) CHECK(std::isfinite(rays));
    }
    SECTION("a NaN or infinite coefficient, or N_L, n_C out of range, is an InputError naming it") {
        const double nan = std::numeric_limits<double>::quiet_NaN();
        const std::vector<double> good = {1, 2, 3};
        for (const double bad : {nan, kInfinity, -kInfinity}) {
            const std::vector<double> broken = {1, bad, 3};
            INFO("value " << bad);
            CHECK_THROWS_WITH(cameraRayMap(broken, good, 1e4, 20), Catch::Contains("pixel 1"));
            CHECK_THROWS_WITH(cameraRayMap(good, broken, 1e4, 20), Catch::Contains("B"));
            CHECK_THROWS_AS(cameraRayMapWithLightTerm(good, good, broken, 1e4, 20), InputError);
            CHECK_THROWS_AS(optimise(broken, good, good, sums, 0.05, 5, 50, false), InputError);
            CHECK_THROWS_AS(optimise(good, good, broken, sums, 0.05, 5, 50, true), InputError);
        }
        for (const double lightPaths : {0.0, -1.0, nan, kInfinity})
            CHECK_THROWS_WITH(cameraRayMap(good, good, lightPaths, 20), Catch::Contains("N_L"));
        for (const double meanRays : {-1.0, nan, kInfinity})
            CHECK_THROWS_WITH(cameraRayMap(good, good, 1e4, meanRays), Catch::Contains("n_C"));
        // n_C = 0 is a map of zeros, as before.
        for (const double rays : cameraRayMap(good, good, 1e4, 0).rays) CHECK(rays == 0);
    }
    SECTION("a pixel whose B is negative everywhere but A = 0: empty, not negative rays") {
        const std::vector<double> A = {0, 0, 2}, B = {-1, -2, 1}, C = {0, 0, 0};
        const CameraRayMap map = cameraRayMap(A, B, 1e4, 20);
        CHECK(map.emptyPixelCount == 2);
        CHECK(map.rays[0] == 0);
        CHECK(map.rays[1] == 0);
        CHECK(relativeError(map.rays[2], 60) < 1e-15);
    }
}

// ---------------------------------------------------------------- running statistics

TEST_CASE("hard cases: running statistics over 10^8 values keep the mean and M2 to 1e-9",
          "[hard][decomposition]") {
    // The per-iteration estimates of 10^8 iterations, fed to the accumulator directly (no rendering).
    // x_k = 2^20 + u_k 2^-20 with integer u_k uniform in [-2^19, 2^19): every x_k is an exact double (40
    // bits), so the exact mean and M2 follow from integer sums of u and u^2 (in 128 bits): mean = 2^20 + S1 /
    // (n 2^20), M2 = (n S2 - S1^2) / (n 2^40). The mean is 3.6e6 standard deviations (0.29) from zero, far
    // beyond what per-iteration pixel estimates reach: plain sums of x and x^2 would cancel every digit of M2
    // (x^2 ~ 1.1e12 against a variance of 0.083). Welford's update loses only the rounding of the running
    // mean (an ulp of 2^20 per step, a random walk) against the spread: measured 3e-11 for M2 here; it
    // reaches 3e-7 only at mean/sd = 1.5e10.
    const int64_t n = 100000000;
    Int128 sum = 0, sumSquares = 0;
    Int128 firstHalfSum = 0, firstHalfSquares = 0;
    RunningStats whole, firstHalf, secondHalf;
    for (int64_t k = 0; k < n; ++k) {
        const int64_t u = static_cast<int64_t>(mix64(static_cast<uint64_t>(k)) >> 44) - (int64_t{1} << 19);
        const double x = 0x1p20 + static_cast<double>(u) * 0x1p-20;
        sum += u;
        sumSquares += static_cast<Int128>(u) * u;
        whole.add(x);
        (k < n / 2 ? firstHalf : secondHalf).add(x);
        if (k == n / 2 - 1) {
            firstHalfSum = sum;
            firstHalfSquares = sumSquares;
        }
    }
    auto exactMean = [](Int128 s1, int64_t count) {
        return 0x1p20L + static_cast<long double>(s1) / (static_cast<long double>(count) * 0x1p20L);
    };
    auto exactM2 = [](Int128 s1, Int128 s2, int64_t count) {
        return static_cast<long double>(static_cast<Int128>(count) * s2 - s1 * s1) /
               (static_cast<long double>(count) * 0x1p40L);
    };
    const long double mean = exactMean(sum, n), m2 = exactM2(sum, sumSquares, n);
    const double meanError = static_cast<double>(std::fabs((whole.mean() - mean) / mean));
    const double m2Error = static_cast<double>(std::fabs((whole.sumSquaredDeviations() - m2) / m2));
    std::printf("hard cases: 10^8 values, Welford: mean relative error %.3g, M2 relative error %.3g\n",
                meanError, m2Error);
    CHECK(whole.count() == n);
    CHECK(meanError < 1e-9);
    CHECK(m2Error < 1e-9);

    // The same 10^8 as two accumulated halves merged (as `bdpm merge` adds estimates), and as two halves
    // built from their exact states: the merge adds no error of its own beyond a few roundings.
    RunningStats merged = firstHalf;
    merged.merge(secondHalf);
    CHECK(static_cast<double>(std::fabs((merged.sumSquaredDeviations() - m2) / m2)) < 1e-9);
    CHECK(static_cast<double>(std::fabs((merged.mean() - mean) / mean)) < 1e-9);
    RunningStats constructed =
        RunningStats::fromState(n / 2, static_cast<double>(exactMean(firstHalfSum, n / 2)),
                                static_cast<double>(exactM2(firstHalfSum, firstHalfSquares, n / 2)));
    constructed.merge(RunningStats::fromState(
        n - n / 2, static_cast<double>(exactMean(sum - firstHalfSum, n - n / 2)),
        static_cast<double>(exactM2(sum - firstHalfSum, sumSquares - firstHalfSquares, n - n / 2))));
    CHECK(constructed.count() == n);
    // Chan's merge: M2 = M2_a + M2_b + delta^2 n_a n_b / n, each term rounded a few times; delta is the
    // difference of two means near 2^20, exact to one ulp (2^-32), against a spread of 0.29: negligible.
    CHECK(static_cast<double>(std::fabs((constructed.sumSquaredDeviations() - m2) / m2)) < 1e-14);
    CHECK(static_cast<double>(std::fabs((constructed.mean() - mean) / mean)) < 1e-15);
}
