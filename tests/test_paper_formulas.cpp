// The paper's formulas (paper_notes.md section 2) against brute force and closed forms.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <vector>

#include "ref/core/error.h"
#include "ref/core/rng.h"
#include "ref/optimiser/noise_prediction.h"
#include "ref/optimiser/paper_formulas.h"

using namespace bdpm;

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

double relativeError(double value, double reference) { return std::abs(value / reference - 1.0); }

// Uniform in [lo, hi) from a fixed-seed stream.
double uniformIn(PathRng& rng, double lo, double hi) { return lo + (hi - lo) * rng.uniform(); }

// A tiny discrete joint distribution: F(l, c) over 3 light-path states x 3 camera-path states.
struct DiscreteModel {
    double lightProbability[3] = {0.2, 0.5, 0.3};
    double cameraProbability[3] = {0.6, 0.1, 0.3};
    double F[3][3] = {{0.0, 2.0, 1.0}, {3.5, 0.0, 0.25}, {1.0, 4.0, 0.0}};

    double mean() const {
        double sum = 0.0;
        for (int l = 0; l < 3; ++l)
            for (int c = 0; c < 3; ++c) sum += lightProbability[l] * cameraProbability[c] * F[l][c];
        return sum;
    }
    // V = <<F^2>> - <<F>>^2
    double V() const {
        double sum = 0.0;
        for (int l = 0; l < 3; ++l)
            for (int c = 0; c < 3; ++c) sum += lightProbability[l] * cameraProbability[c] * F[l][c] * F[l][c];
        return sum - mean() * mean();
    }
    // B = < <F>_L^2 >_C - <<F>>^2
    double B() const {
        double sum = 0.0;
        for (int c = 0; c < 3; ++c) {
            double overLight = 0.0;
            for (int l = 0; l < 3; ++l) overLight += lightProbability[l] * F[l][c];
            sum += cameraProbability[c] * overLight * overLight;
        }
        return sum - mean() * mean();
    }
    // C = < <F>_C^2 >_L - <<F>>^2
    double C() const {
        double sum = 0.0;
        for (int l = 0; l < 3; ++l) {
            double overCamera = 0.0;
            for (int c = 0; c < 3; ++c) overCamera += cameraProbability[c] * F[l][c];
            sum += lightProbability[l] * overCamera * overCamera;
        }
        return sum - mean() * mean();
    }
    // The exact variance of (1/(N_L N_C)) sum_ij F(l_i, c_j) by enumerating every draw of the N_L + N_C
    // states.
    double enumeratedVariance(int lightCount, int cameraCount) const {
        const int pathCount = lightCount + cameraCount;
        int drawCount = 1;
        for (int k = 0; k < pathCount; ++k) drawCount *= 3;
        double sum = 0.0;
        double sumSquares = 0.0;
        for (int draw = 0; draw < drawCount; ++draw) {
            int state[8];
            int code = draw;
            double probability = 1.0;
            for (int k = 0; k < pathCount; ++k) {
                state[k] = code % 3;
                code /= 3;
                probability *= k < lightCount ? lightProbability[state[k]] : cameraProbability[state[k]];
            }
            double estimate = 0.0;
            for (int i = 0; i < lightCount; ++i)
                for (int j = 0; j < cameraCount; ++j) estimate += F[state[i]][state[lightCount + j]];
            estimate /= lightCount * cameraCount;
            sum += probability * estimate;
            sumSquares += probability * estimate * estimate;
        }
        return sumSquares - sum * sum;
    }
};

// Random positive per-pixel coefficients and times; sums built directly from their definitions.
struct PixelModel {
    std::vector<double> A, B, C, tC, tM;
    double tL = 0.0;

    PixelModel(int pixelCount, uint64_t seed) {
        PathRng rng(seed, 0, RngRole::Test, 0);
        tL = uniformIn(rng, 1e-6, 5e-6);
        for (int p = 0; p < pixelCount; ++p) {
            A.push_back(uniformIn(rng, 0.1, 10.0));
            B.push_back(uniformIn(rng, 0.01, 2.0));
            C.push_back(0.0);
            tC.push_back(uniformIn(rng, 1e-6, 3e-6));
            tM.push_back(uniformIn(rng, 1e-9, 5e-9));
        }
    }
    TimingSums sums() const {
        TimingSums s;
        s.tL = tL;
        for (std::size_t p = 0; p < A.size(); ++p) {
            s.Abar += A[p];
            s.Bbar += B[p];
            s.hatAtC += A[p] * tC[p];
            s.hatAtM += A[p] * tM[p];
            s.hatBtC += B[p] * tC[p];
            s.hatBtM += B[p] * tM[p];
        }
        s.Abar /= static_cast<double>(A.size());
        s.Bbar /= static_cast<double>(A.size());
        return s;
    }
};

TimingSums exampleSums() {
    TimingSums s;
    s.tL = 2e-6;
    s.Abar = 40.0;
    s.Bbar = 0.5;
    s.hatAtC = 3.0;
    s.hatAtM = 0.02;
    s.hatBtC = 0.4;
    s.hatBtM = 1e-6;
    return s;
}

// The literal textbook root of (7) and the literal (8): kept here only to show where they break.
RaysForTolerance textbookRays(const TimingSums& s, double eps) {
    const double a = s.tL * s.Abar;
    const double b = s.tL * s.Bbar;
    const double h = s.hatAtC;
    const double m = s.hatBtM;
    const double K = eps * sigmaInf(s) + 2.0 * std::sqrt(h * m);
    const double quadratic = a * h / b;
    const double constant = K + a * m / b;
    const double u = (-2.0 * h + std::sqrt(4.0 * h * h + 4.0 * quadratic * constant)) / (2.0 * quadratic);
    RaysForTolerance rays;
    rays.lightPaths = 1.0 / u;
    rays.meanCameraRays = b / (h / (rays.lightPaths * rays.lightPaths) - m);
    return rays;
}

}  // namespace

TEST_CASE("formulas: (D) equals the enumerated variance of the double mean", "[formulas]") {
    const DiscreteModel model;
    const double V = model.V();
    const double B = model.B();
    const double C = model.C();
    REQUIRE(B > 0.0);
    REQUIRE(C > 0.0);
    for (int lightCount = 1; lightCount <= 3; ++lightCount) {
        for (int cameraCount = 1; cameraCount <= 3; ++cameraCount) {
            const double enumerated = model.enumeratedVariance(lightCount, cameraCount);
            // Both sides are sums of at most 729 exact-ish terms of order 1: 1e-12 leaves rounding room only.
            CHECK(relativeError(varianceExact(V, B, C, lightCount, cameraCount), enumerated) < 1e-12);
            // (D') with A = V - B - C is the same identity rewritten.
            CHECK(relativeError(variancePaper(crossTermExact(V, B, C), B, C, lightCount, cameraCount),
                                enumerated) < 1e-12);
        }
    }
    // (D') with A = V drops exactly (B + C)/(N_L N_C): visible at N_L = N_C = 2.
    const double dropped = variancePaper(V, B, C, 2, 2) - varianceExact(V, B, C, 2, 2);
    CHECK(dropped == Approx((B + C) / 4.0).epsilon(1e-12));
}

TEST_CASE("formulas: (4) is (D') without the light term and (1) is D tau", "[formulas]") {
    CHECK(varianceNoLightTerm(3.0, 0.5, 100.0, 8.0) == Approx(variancePaper(3.0, 0.5, 0.0, 100.0, 8.0)));
    CHECK(figureOfMerit(0.25, 8.0) == 2.0);
}

TEST_CASE("formulas: with N_C(p) from (5), D(p) of (4) is the same in every pixel", "[formulas]") {
    PixelModel model(300, 11);
    model.A[7] = 0.0;  // a pixel that sees only camera-path noise
    model.B[9] = 0.0;
    const double lightPaths = 777.0;
    const double meanRays = 12.5;
    const CameraRayMap map = cameraRayMap(model.A, model.B, lightPaths, meanRays);
    const double expected = (map.Abar / lightPaths + map.Bbar) / meanRays;
    double mean = 0.0;
    for (std::size_t p = 0; p < model.A.size(); ++p) {
        mean += map.rays[p];
        // A handful of roundings per pixel: 1e-13.
        CHECK(relativeError(varianceNoLightTerm(model.A[p], model.B[p], lightPaths, map.rays[p]), expected) <
              1e-13);
    }
    CHECK(relativeError(mean / static_cast<double>(model.A.size()), meanRays) < 1e-13);
}

TEST_CASE("formulas: (S) and (9) equal the pixel-by-pixel (2)-(5)", "[formulas]") {
    for (uint64_t seed = 1; seed <= 5; ++seed) {
        PixelModel model(200, seed);
        const TimingSums sums = model.sums();
        PathRng rng(seed, 1, RngRole::Test, 0);
        const double lightPaths = uniformIn(rng, 10.0, 1e5);
        const double meanRays = uniformIn(rng, 0.5, 100.0);
        const CameraRayMap map = cameraRayMap(model.A, model.B, lightPaths, meanRays);
        const double tau = partialTimes(model.tL, lightPaths, model.tC, model.tM, map.rays).total();
        const std::vector<double> sigma =
            sigmaMap(model.A, model.B, model.C, lightPaths, map.rays, model.tL, model.tC, model.tM);
        const double predicted = sigmaOfRays(sums, lightPaths, meanRays);
        // Sums of 200 positive terms in two different orders: 1e-12 relative.
        CHECK(relativeError(iterationTime(sums, lightPaths, meanRays), tau) < 1e-12);
        for (std::size_t p = 0; p < sigma.size(); ++p) {
            CHECK(relativeError(sigma[p], predicted) < 1e-12);
            const double variance = varianceNoLightTerm(model.A[p], model.B[p], lightPaths, map.rays[p]);
            CHECK(relativeError(figureOfMerit(variance, tau), predicted) < 1e-12);
        }
    }
}

TEST_CASE("formulas: N_L* of (6) is the minimum of (S) found by a scan", "[formulas]") {
    const TimingSums sums = exampleSums();
    for (double meanRays : {0.3, 5.0, 50.0, 1e4}) {
        const double optimum = optimalLightPaths(sums, meanRays);
        // Log-spaced scan over two decades either side: step ratio exp(ln(1e4)/200000) - 1 = 4.6e-5.
        const int steps = 200000;
        double bestLightPaths = 0.0;
        double bestSigma = kInfinity;
        for (int k = 0; k <= steps; ++k) {
            const double lightPaths = optimum * 1e-2 * std::pow(1e4, static_cast<double>(k) / steps);
            const double sigma = sigmaOfRays(sums, lightPaths, meanRays);
            if (sigma < bestSigma) {
                bestSigma = sigma;
                bestLightPaths = lightPaths;
            }
        }
        // The argmin lies within one scan step (plus the flat-bottom rounding, far smaller).
        CHECK(relativeError(bestLightPaths, optimum) < 1e-4);
        CHECK(sigmaOfRays(sums, optimum, meanRays) <= bestSigma * (1.0 + 1e-14));
        // sigma_min is (S) at N_L*: a few roundings.
        CHECK(relativeError(sigmaMin(sums, meanRays), sigmaOfRays(sums, optimum, meanRays)) < 1e-13);
    }
}

TEST_CASE("formulas: sigma_min falls monotonically in n_C towards sigma_inf", "[formulas]") {
    const TimingSums sums = exampleSums();
    double previousExcess = kInfinity;
    double previousSigma = kInfinity;
    for (int k = 0; k <= 400; ++k) {
        const double meanRays = 1e-3 * std::pow(10.0, k * 12.0 / 400.0);
        const double sigma = sigmaMin(sums, meanRays);
        const double excess = sigmaMinExcess(sums, meanRays);
        CHECK(excess < previousExcess);
        CHECK(sigma <= previousSigma);
        CHECK(sigma >= sigmaInf(sums));
        // The excess is sigma_min - sigma_inf without cancellation; the plain difference agrees where it is
        // large enough to trust (difference of two numbers of size sigma_inf: 1e-16 sigma_inf absolute).
        CHECK(std::abs(excess - (sigma - sigmaInf(sums))) < 1e-14 * sigmaInf(sums) + 1e-12 * excess);
        previousExcess = excess;
        previousSigma = sigma;
    }
    CHECK(sigmaMin(sums, kInfinity) == sigmaInf(sums));
    CHECK(optimalLightPaths(sums, kInfinity) == Approx(lightPathsInf(sums)).epsilon(1e-15));
    CHECK(lightPathsInf(sums) == Approx(std::sqrt(sums.hatAtC / sums.hatBtM)).epsilon(1e-15));
}

TEST_CASE("formulas: (7)-(8) reach (1 + eps) sigma_inf; the textbook root does not", "[formulas]") {
    double worstTextbookError = 0.0;
    double bestTextbookError = kInfinity;
    int cases = 0;
    for (double ratio : {1e-6, 1e-3, 1.0, 1e3, 1e6, 1e9, 1e12}) {
        for (double eps : {1e-8, 1e-6, 1e-4, 1e-2, 0.1, 1.0, 10.0}) {
            for (int variant = 0; variant < 3; ++variant) {
                TimingSums sums = exampleSums();
                sums.Bbar = variant == 0 ? 0.5 : (variant == 1 ? 1e-3 : 20.0);
                sums.hatBtM = variant == 2 ? 1e-2 : sums.hatBtM;
                sums.Abar = ratio * sums.Bbar;
                const RaysForTolerance rays = raysForTolerance(sums, eps);
                const double limit = sigmaInf(sums);
                REQUIRE(rays.meanCameraRays > 0.0);
                REQUIRE(std::isfinite(rays.meanCameraRays));
                // Both sides carry a few roundings: 1e-9 is loose; the excess check below is the sharp one.
                CHECK(relativeError(sigmaMin(sums, rays.meanCameraRays), (1.0 + eps) * limit) < 1e-9);
                // sigma_min - sigma_inf = eps sigma_inf, computed without cancellation: 1e-9 relative to eps.
                CHECK(relativeError(sigmaMinExcess(sums, rays.meanCameraRays), eps * limit) < 1e-9);
                // N_L is (6) at that n_C.
                CHECK(relativeError(rays.lightPaths, optimalLightPaths(sums, rays.meanCameraRays)) < 1e-12);
                const RaysForTolerance textbook = textbookRays(sums, eps);
                const double textbookError =
                    std::isfinite(textbook.meanCameraRays) && textbook.meanCameraRays > 0.0
                        ? relativeError(sigmaMinExcess(sums, textbook.meanCameraRays), eps * limit)
                        : kInfinity;
                worstTextbookError = std::max(worstTextbookError, textbookError);
                bestTextbookError = std::min(bestTextbookError, textbookError);
                ++cases;
            }
        }
    }
    CHECK(cases == 147);
    // The literal root is the same formula (agrees where nothing cancels) but loses its digits elsewhere.
    CHECK(bestTextbookError < 1e-6);
    CHECK(worstTextbookError > 1e-3);
}

TEST_CASE("formulas: degenerate inputs of (6)-(9)", "[formulas]") {
    SECTION("eps = 0: only the limit") {
        const RaysForTolerance rays = raysForTolerance(exampleSums(), 0.0);
        CHECK(rays.meanCameraRays == kInfinity);
        CHECK(rays.lightPaths == lightPathsInf(exampleSums()));
    }
    SECTION("hat(B t_M) = 0: N_L,inf infinite, finite N_L for eps > 0") {
        TimingSums sums = exampleSums();
        sums.hatBtM = 0.0;
        CHECK(lightPathsInf(sums) == kInfinity);
        CHECK(sigmaInf(sums) == sums.hatBtC + sums.hatAtM);
        const RaysForTolerance rays = raysForTolerance(sums, 0.05);
        CHECK(std::isfinite(rays.lightPaths));
        CHECK(relativeError(sigmaMinExcess(sums, rays.meanCameraRays), 0.05 * sigmaInf(sums)) < 1e-12);
        CHECK(relativeError(rays.lightPaths, optimalLightPaths(sums, rays.meanCameraRays)) < 1e-12);
    }
    SECTION("Bbar = 0: the excess is t_L Abar/n_C alone, N_L* = N_L,inf") {
        TimingSums sums = exampleSums();
        sums.Bbar = 0.0;
        const RaysForTolerance rays = raysForTolerance(sums, 0.01);
        CHECK(rays.meanCameraRays == Approx(sums.tL * sums.Abar / (0.01 * sigmaInf(sums))).epsilon(1e-14));
        CHECK(rays.lightPaths == lightPathsInf(sums));
        CHECK(optimalLightPaths(sums, 5.0) == lightPathsInf(sums));
    }
    SECTION("Bbar = 0 and hat(B t_M) = 0: N_L* infinite") {
        TimingSums sums = exampleSums();
        sums.Bbar = 0.0;
        sums.hatBtM = 0.0;
        sums.hatBtC = 0.0;
        CHECK(optimalLightPaths(sums, 5.0) == kInfinity);
        const RaysForTolerance rays = raysForTolerance(sums, 0.01);
        CHECK(rays.lightPaths == kInfinity);
        CHECK(rays.meanCameraRays == Approx(sums.tL * sums.Abar / (0.01 * sums.hatAtM)).epsilon(1e-14));
    }
    SECTION("hat(A t_C) = 0: N_L* = 0") {
        TimingSums sums = exampleSums();
        sums.hatAtC = 0.0;
        CHECK(optimalLightPaths(sums, 5.0) == 0.0);
        CHECK(lightPathsInf(sums) == 0.0);
        const RaysForTolerance rays = raysForTolerance(sums, 0.1);
        CHECK(rays.lightPaths == 0.0);
        CHECK(relativeError(sigmaMinExcess(sums, rays.meanCameraRays), 0.1 * sigmaInf(sums)) < 1e-12);
    }
    SECTION("t_L = 0: sigma_min does not depend on n_C, any n_C (0) will do") {
        TimingSums sums = exampleSums();
        sums.tL = 0.0;
        CHECK(sigmaMin(sums, 1.0) == sigmaMin(sums, 1e6));
        const RaysForTolerance rays = raysForTolerance(sums, 0.1);
        CHECK(rays.meanCameraRays == 0.0);
        CHECK(rays.lightPaths == lightPathsInf(sums));
    }
    SECTION("sigma_inf = 0 with eps > 0: only the limit") {
        TimingSums sums = exampleSums();
        sums.hatBtC = sums.hatAtM = sums.hatBtM = 0.0;
        CHECK(raysForTolerance(sums, 0.1).meanCameraRays == kInfinity);
    }
    SECTION("Abar = Bbar = 0: (9) is t_L N_L, (5) is 0") {
        TimingSums sums = exampleSums();
        sums.Abar = sums.Bbar = 0.0;
        CHECK(iterationTime(sums, 100.0, 5.0) == sums.tL * 100.0);
        CHECK(cameraRaysPerPixel(1.0, 1.0, 100.0, 5.0, 0.0, 0.0) == 0.0);
    }
    SECTION("invalid eps or sums throw") {
        CHECK_THROWS_AS(raysForTolerance(exampleSums(), -1e-3), InputError);
        CHECK_THROWS_AS(raysForTolerance(exampleSums(), std::nan("")), InputError);
        CHECK_THROWS_AS(raysForTolerance(exampleSums(), kInfinity), InputError);
        TimingSums sums = exampleSums();
        sums.hatBtC = -1.0;
        CHECK_THROWS_AS(raysForTolerance(sums, 0.1), InputError);
    }
    SECTION("(3) with no camera paths: +inf unless the pixel sees nothing") {
        CHECK(sigmaPixel(1.0, 0.0, 0.0, 10.0, 0.0, 1.0) == kInfinity);
        CHECK(sigmaPixel(0.0, 0.0, 0.5, 10.0, 0.0, 2.0) == Approx(0.1));
    }
}

TEST_CASE("formulas: (5) clamps negative estimates and gives empty pixels no rays", "[formulas]") {
    const std::vector<double> A = {2.0, -0.5, 0.0, 4.0, 1.0};
    const std::vector<double> B = {0.5, 1.0, 0.0, -0.1, 0.0};
    const CameraRayMap map = cameraRayMap(A, B, 10.0, 6.0);
    CHECK(map.negativePixelCount == 2);
    CHECK(map.emptyPixelCount == 1);
    CHECK(map.rays[2] == 0.0);
    CHECK(map.Abar == Approx(7.0 / 5.0));
    CHECK(map.Bbar == Approx(1.5 / 5.0));
    double mean = 0.0;
    for (double rays : map.rays) mean += rays / 5.0;
    CHECK(mean == Approx(6.0).epsilon(1e-14));
    CHECK(map.rays[1] == Approx(6.0 * 1.0 / (0.14 + 0.3)).epsilon(1e-14));

    const CameraRayMap nothing = cameraRayMap({0.0, -1.0}, {0.0, 0.0}, 10.0, 6.0);
    CHECK(nothing.rays == std::vector<double>{0.0, 0.0});
    CHECK(nothing.emptyPixelCount == 2);
    CHECK_THROWS_AS(cameraRayMap({1.0}, {1.0, 2.0}, 10.0, 6.0), InputError);
}

TEST_CASE("formulas: the exact variant of (5) keeping C", "[formulas]") {
    PixelModel model(400, 21);
    const double lightPaths = 300.0;
    const double meanRays = 9.0;
    SECTION("C = 0 reproduces (5)") {
        const ExactCameraRayMap exact =
            cameraRayMapWithLightTerm(model.A, model.B, model.C, lightPaths, meanRays);
        const CameraRayMap paper = cameraRayMap(model.A, model.B, lightPaths, meanRays);
        // The bisection ends at adjacent doubles: a few ulps.
        for (std::size_t p = 0; p < model.A.size(); ++p)
            CHECK(relativeError(exact.rays[p], paper.rays[p]) < 1e-13);
        CHECK(relativeError(exact.noiseLevel, (paper.Abar / lightPaths + paper.Bbar) / meanRays) < 1e-13);
    }
    SECTION("C > 0: homogeneous D', mean n_C, D0 between the bounds") {
        PathRng rng(21, 3, RngRole::Test, 0);
        double lightTermMax = 0.0;
        double reducibleMean = 0.0;
        for (std::size_t p = 0; p < model.A.size(); ++p) {
            model.C[p] = uniformIn(rng, 0.0, 2000.0);
            lightTermMax = std::max(lightTermMax, model.C[p] / lightPaths);
            reducibleMean += (model.A[p] / lightPaths + model.B[p]) / static_cast<double>(model.A.size());
        }
        const ExactCameraRayMap exact =
            cameraRayMapWithLightTerm(model.A, model.B, model.C, lightPaths, meanRays);
        double mean = 0.0;
        for (std::size_t p = 0; p < model.A.size(); ++p) {
            mean += exact.rays[p] / static_cast<double>(model.A.size());
            // D'(p) = (A/N_L + B)/N_C + C/N_L: a few roundings, 1e-12.
            CHECK(relativeError(variancePaper(model.A[p], model.B[p], model.C[p], lightPaths, exact.rays[p]),
                                exact.noiseLevel) < 1e-12);
        }
        CHECK(relativeError(mean, meanRays) < 1e-12);
        CHECK(exact.noiseLevel >= reducibleMean / meanRays);
        CHECK(exact.noiseLevel <= reducibleMean / meanRays + lightTermMax);
    }
    SECTION("a pixel with a tiny reducible term and a huge C: the root is still found") {
        model.A[5] = 1e-12;
        model.B[5] = 1e-12;
        model.C[5] = 1e6;
        const ExactCameraRayMap exact =
            cameraRayMapWithLightTerm(model.A, model.B, model.C, lightPaths, meanRays);
        double mean = 0.0;
        for (double rays : exact.rays) mean += rays / static_cast<double>(exact.rays.size());
        CHECK(relativeError(mean, meanRays) < 1e-12);
        // D0 - max C/N_L is below one ulp of D0 here: the map is computed from that difference, not from D0.
        CHECK(exact.noiseLevel >= 1e6 / lightPaths);
        // That pixel takes almost all the rays: the formula is exact but the map is useless there.
        CHECK(exact.rays[5] > 0.9 * meanRays * static_cast<double>(exact.rays.size()));
    }
    SECTION("empty pixels, irreducible pixels and negative estimates") {
        model.A[0] = model.B[0] = 0.0;
        model.C[0] = 5.0;
        model.A[1] = model.B[1] = 0.0;
        model.C[2] = -1.0;
        const ExactCameraRayMap exact =
            cameraRayMapWithLightTerm(model.A, model.B, model.C, lightPaths, meanRays);
        CHECK(exact.rays[0] == 0.0);
        CHECK(exact.rays[1] == 0.0);
        CHECK(exact.emptyPixelCount == 2);
        CHECK(exact.irreduciblePixelCount == 1);
        CHECK(exact.negativePixelCount == 1);
        const ExactCameraRayMap nothing =
            cameraRayMapWithLightTerm({0.0}, {0.0}, {1.0}, lightPaths, meanRays);
        CHECK(nothing.noiseLevel == kInfinity);
        CHECK(nothing.rays[0] == 0.0);
        CHECK_THROWS_AS(cameraRayMapWithLightTerm(model.A, model.B, model.C, lightPaths, 0.0), InputError);
    }
}

TEST_CASE("formulas: predictVariance applies (D), (D') and (4) pixel by pixel", "[formulas]") {
    const std::vector<double> V = {4, 10, 7}, B = {1, 2, 0.5}, C = {0.5, 3, 0}, rays = {2, 0, 5};
    const PredictedVariance predicted = predictVariance(V, B, C, 100, rays);
    for (const size_t p : {size_t(0), size_t(2)}) {
        CHECK(predicted.exact[p] == varianceExact(V[p], B[p], C[p], 100, rays[p]));
        CHECK(predicted.paper[p] == variancePaper(V[p], B[p], C[p], 100, rays[p]));
        CHECK(predicted.noLightTerm[p] == varianceNoLightTerm(V[p], B[p], 100, rays[p]));
        // (D') with A = V - B - C is (D) exactly (rounding only).
        CHECK(predicted.paperWithExactCross[p] == Approx(predicted.exact[p]).epsilon(1e-15));
    }
    // No camera path, no estimate.
    CHECK(std::isnan(predicted.exact[1]));
    CHECK(std::isnan(predicted.noLightTerm[1]));
    CHECK_THROWS_AS(predictVariance(V, B, {1.0}, 100, rays), InputError);
    CHECK_THROWS_AS(predictVariance(V, B, C, 0.5, rays), InputError);
}
