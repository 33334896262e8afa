// Tests of the per-pixel V, B, C estimators (paper_notes.md sections 2.2 and 3), their accumulation, merge
// and files.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "ref/core/error.h"
#include "ref/core/rng.h"
#include "ref/statistics/running_stats.h"
#include "ref/statistics/variance_decomposition.h"

namespace bdpm {
namespace {

constexpr double kEpsilon = 0x1.0p-52;

// [Eq. (D)] the exact variance of the double mean of one iteration (local copy; see paper_formulas.h).
double exactNoise(double v, double b, double c, double lightCount, double cameraCount) {
    return v / (lightCount * cameraCount) + (1 - 1 / lightCount) * b / cameraCount +
           (1 - 1 / cameraCount) * c / lightCount;
}

// [Eq. (D')] the paper's form with the 1/N terms dropped.
double approximateNoise(double a, double b, double c, double lightCount, double cameraCount) {
    return a / (lightCount * cameraCount) + b / cameraCount + c / lightCount;
}

struct TrueTerms {
    double mean = 0;
    double v = 0;
    double b = 0;
    double c = 0;
};

// F(l_i, c_j) = mean + g_i + h_j + e_ij + X_ij with independent parts: g ~ N(0, lightSigma^2) (light term),
// h ~ U(-w, w) (camera term), e ~ N(0, pairSigma^2) per pair, and the photon-like sparse term
// X_ij = scale * (Z_i Y_i) * (W_j U_j) * H_ij with Z ~ Bernoulli(pL), W ~ Bernoulli(pC), H ~ Bernoulli(q) per
// pair and Y, U ~ Pareto(x_min = 1, alpha): nonzero with probability pL pC q, power-law tail.
struct SyntheticPixel {
    double mean = 0;
    double lightSigma = 0;
    double cameraHalfWidth = 0;
    double pairSigma = 0;
    double photonScale = 0;
    double lightHitProbability = 0.3;
    double cameraHitProbability = 0.5;
    double pairHitProbability = 0.2;
    // alpha = 9 keeps E[F^8] finite, so the sample variance of V-hat (which needs E[F^8]) converges at the
    // usual rate and the standard errors used in the z tests can be trusted.
    double paretoAlpha = 9;

    bool dense() const { return mean != 0 || lightSigma != 0 || cameraHalfWidth != 0 || pairSigma != 0; }

    // Closed forms: B = Var h + Var_c E_l[X|c], C = Var g + Var_l E_c[X|l], V = Var g + Var h + Var e + Var
    // X.
    TrueTerms trueTerms() const {
        const double alpha = paretoAlpha;
        const double paretoMean = alpha / (alpha - 1);
        const double paretoSquare = alpha / (alpha - 2);
        const double lightMean = lightHitProbability * paretoMean;      // E[Z Y]
        const double lightSquare = lightHitProbability * paretoSquare;  // E[(Z Y)^2]
        const double cameraMean = cameraHitProbability * paretoMean;
        const double cameraSquare = cameraHitProbability * paretoSquare;
        const double q = pairHitProbability;
        const double s2 = photonScale * photonScale;
        const double photonMean = photonScale * q * lightMean * cameraMean;
        TrueTerms terms;
        terms.mean = mean + photonMean;
        const double lightVariance = lightSigma * lightSigma;
        const double cameraVariance = cameraHalfWidth * cameraHalfWidth / 3;
        terms.c =
            lightVariance + s2 * q * q * cameraMean * cameraMean * (lightSquare - lightMean * lightMean);
        terms.b =
            cameraVariance + s2 * q * q * lightMean * lightMean * (cameraSquare - cameraMean * cameraMean);
        terms.v = lightVariance + cameraVariance + pairSigma * pairSigma +
                  (s2 * q * lightSquare * cameraSquare - photonMean * photonMean);
        return terms;
    }
};

SyntheticPixel mixedModel() {
    SyntheticPixel model;
    model.mean = 3;
    model.lightSigma = std::sqrt(0.5);
    model.cameraHalfWidth = std::sqrt(6.0);
    model.pairSigma = 1;
    model.photonScale = 4;
    return model;
}

SyntheticPixel photonModel() {
    SyntheticPixel model;
    model.photonScale = 4;
    return model;
}

class Sampler {
public:
    Sampler(uint64_t seed, uint64_t iteration, uint64_t stream)
        : rng_(seed, iteration, RngRole::Test, stream) {}
    double uniform() { return rng_.uniform(); }
    double normal() {
        // Box-Muller; 1 - u keeps the logarithm finite.
        const double radius = std::sqrt(-2 * std::log(1 - rng_.uniform()));
        return radius * std::cos(2 * kPiLocal * rng_.uniform());
    }
    double pareto(double alpha) { return std::pow(1 - rng_.uniform(), -1 / alpha); }

private:
    static constexpr double kPiLocal = 3.14159265358979323846;
    PathRng rng_;
};

// Draws one iteration's matrix F_ij and feeds it to the collector camera path by camera path. The dense part
// of a cell and its photon part arrive as separate contributions, so the same i repeats within a camera path.
// If dense is non-null it receives the matrix too (row-major by light path).
void feedSyntheticIteration(const SyntheticPixel& model, int lightCount, int cameraCount, uint64_t seed,
                            uint64_t iteration, PixelPairCollector& collector,
                            std::vector<double>* dense = nullptr) {
    Sampler sampler(seed, iteration, 0);
    std::vector<double> light(lightCount), lightPower(lightCount);
    for (int i = 0; i < lightCount; ++i) {
        light[i] = model.lightSigma * sampler.normal();
        lightPower[i] =
            sampler.uniform() < model.lightHitProbability ? sampler.pareto(model.paretoAlpha) : 0.0;
    }
    if (dense) dense->assign(static_cast<size_t>(lightCount) * cameraCount, 0.0);
    collector.beginPixel();
    for (int j = 0; j < cameraCount; ++j) {
        const double camera = model.cameraHalfWidth * (2 * sampler.uniform() - 1);
        const double cameraPower =
            sampler.uniform() < model.cameraHitProbability ? sampler.pareto(model.paretoAlpha) : 0.0;
        for (int i = 0; i < lightCount && model.dense(); ++i) {
            const double value = model.mean + light[i] + camera + model.pairSigma * sampler.normal();
            collector.addContribution(static_cast<uint32_t>(i), value);
            if (dense) (*dense)[static_cast<size_t>(i) * cameraCount + j] += value;
        }
        for (int i = 0; i < lightCount && cameraPower > 0; ++i) {
            if (lightPower[i] == 0 || sampler.uniform() >= model.pairHitProbability) continue;
            const double value = model.photonScale * lightPower[i] * cameraPower;
            collector.addContribution(static_cast<uint32_t>(i), value);
            if (dense) (*dense)[static_cast<size_t>(i) * cameraCount + j] += value;
        }
        collector.endCameraPath();
    }
}

struct SyntheticRun {
    RunningStats v, b, c, a, luminance, pluginV;
    std::vector<double> luminances;
};

SyntheticRun runSynthetic(const SyntheticPixel& model, int lightCount, int cameraCount, int iterations,
                          uint64_t seed) {
    SyntheticRun run;
    PixelPairCollector collector;
    collector.reserve(static_cast<size_t>(2 * lightCount * cameraCount), static_cast<size_t>(cameraCount));
    for (int k = 0; k < iterations; ++k) {
        feedSyntheticIteration(model, lightCount, cameraCount, seed, static_cast<uint64_t>(k), collector);
        const PixelIterationSums sums = collector.finishPixel(lightCount, cameraCount);
        const VarianceTerms terms = estimateVarianceTerms(sums);
        run.v.add(terms.pairVariance);
        run.b.add(terms.cameraTerm);
        run.c.add(terms.lightTerm);
        run.a.add(terms.exactA);
        run.luminance.add(terms.meanLuminance);
        run.luminances.push_back(terms.meanLuminance);
        // The plug-in variance Q/n - (T/n)^2 (divides by n, not n - 1): biased by -D.
        const double n = static_cast<double>(lightCount) * cameraCount;
        run.pluginV.add((sums.sumSquares - sums.sum * sums.sum / n) / n);
    }
    return run;
}

double zScore(const RunningStats& stats, double truth) {
    return std::fabs(stats.mean() - truth) / stats.standardError();
}

// The dense reference of the four shifted sums, in long double over every cell of the matrix.
struct DenseSums {
    long double sum = 0, sumSquares = 0, cameraPathSquares = 0, lightPathSquares = 0;
};

DenseSums denseSums(const std::vector<double>& matrix, int lightCount, int cameraCount, double shift) {
    DenseSums sums;
    std::vector<long double> columns(static_cast<size_t>(cameraCount), 0.0L);
    for (int i = 0; i < lightCount; ++i) {
        long double row = 0;
        for (int j = 0; j < cameraCount; ++j) {
            const long double g =
                static_cast<long double>(matrix[static_cast<size_t>(i) * cameraCount + j]) - shift;
            sums.sum += g;
            sums.sumSquares += g * g;
            row += g;
            columns[static_cast<size_t>(j)] += g;
        }
        sums.lightPathSquares += row * row;
    }
    for (long double column : columns) sums.cameraPathSquares += column * column;
    return sums;
}

// [paper_notes.md 3.2] the literal estimators from unshifted sums, as written there (the reference for the
// rearrangement).
struct LiteralTerms {
    long double v, b, c;
};

LiteralTerms literalTerms(long double t, long double q, long double s2, long double r2,
                          long double lightCount, long double cameraCount) {
    const long double meanSquare = q / (lightCount * cameraCount);
    const long double cameraSquare = (s2 - q) / (cameraCount * lightCount * (lightCount - 1));
    const long double lightSquare = (r2 - q) / (lightCount * cameraCount * (cameraCount - 1));
    const long double squaredMean =
        (t * t - s2 - r2 + q) / (lightCount * (lightCount - 1) * cameraCount * (cameraCount - 1));
    return {meanSquare - squaredMean, cameraSquare - squaredMean, lightSquare - squaredMean};
}

std::string scratchPath(const std::string& name) {
#ifdef BDPM_BINARY_DIR
    const std::string folder = BDPM_BINARY_DIR;
#else
    const std::string folder = std::filesystem::temp_directory_path().string();
#endif
    return folder + "/decomposition_test_" + name;
}

std::string readBytes(const std::string& path) {
    std::ifstream file(path, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
}

void writeBytes(const std::string& path, const std::string& bytes) {
    std::ofstream file(path, std::ios::binary | std::ios::trunc);
    file.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// Random small matrices: every camera path draws 0..9 contributions with light path indices from a few
// values, so the same i repeats within a camera path and across camera paths; some cells stay empty.
void feedRandomPixel(PathRng& rng, int lightCount, int cameraCount, PixelPairCollector& collector,
                     std::vector<double>& dense, std::vector<char>& touched) {
    dense.assign(static_cast<size_t>(lightCount) * cameraCount, 0.0);
    touched.assign(dense.size(), 0);
    collector.beginPixel();
    for (int j = 0; j < cameraCount; ++j) {
        const int contributions = static_cast<int>(rng.uniform() * 10);
        for (int k = 0; k < contributions; ++k) {
            const int i = static_cast<int>(rng.uniform() * lightCount);
            const double value = 7 * rng.uniform() - 2;
            collector.addContribution(static_cast<uint32_t>(i), value);
            dense[static_cast<size_t>(i) * cameraCount + j] += value;
            touched[static_cast<size_t>(i) * cameraCount + j] = 1;
        }
        // Half the camera paths also get a term shared by every light path (direct light by a shadow ray).
        if (rng.uniform() < 0.5) {
            const double shared = 3 * rng.uniform() - 1;
            collector.addToCameraPath(shared);
            for (int i = 0; i < lightCount; ++i) dense[static_cast<size_t>(i) * cameraCount + j] += shared;
        }
        collector.endCameraPath();
    }
}

}  // namespace

TEST_CASE("decomposition: the sparse collector gives the sums of the dense matrix", "[decomposition]") {
    PathRng rng(11, 0, RngRole::Test, 1);
    PixelPairCollector collector;
    std::vector<double> dense;
    std::vector<char> touched;
    for (int trial = 0; trial < 300; ++trial) {
        const int lightCount = 1 + static_cast<int>(rng.uniform() * 8);
        const int cameraCount = 1 + static_cast<int>(rng.uniform() * 6);
        const int shiftKind = trial % 3;
        feedRandomPixel(rng, lightCount, cameraCount, collector, dense, touched);
        const PixelIterationSums sums = shiftKind == 0 ? collector.finishPixel(lightCount, cameraCount)
                                        : shiftKind == 1
                                            ? collector.finishPixel(lightCount, cameraCount, 0.0)
                                            : collector.finishPixel(lightCount, cameraCount, 3.7);
        const DenseSums reference = denseSums(dense, lightCount, cameraCount, sums.shift);
        // Every sum is of at most 48 cells of magnitude < 70 (|F| <= 9 * 7 plus the shift): double rounding
        // is a few eps relative to the sum of the squared magnitudes, so 1e-12 of that scale is a safe bound.
        const double scale = 1 + static_cast<double>(reference.sumSquares) +
                             static_cast<double>(reference.lightPathSquares + reference.cameraPathSquares);
        CHECK(sums.lightPathCount == lightCount);
        CHECK(sums.cameraPathCount == cameraCount);
        CHECK(std::fabs(sums.sum - static_cast<double>(reference.sum)) <= 1e-12 * scale);
        CHECK(std::fabs(sums.sumSquares - static_cast<double>(reference.sumSquares)) <= 1e-12 * scale);
        CHECK(std::fabs(sums.cameraPathSquares - static_cast<double>(reference.cameraPathSquares)) <=
              1e-12 * scale);
        CHECK(std::fabs(sums.lightPathSquares - static_cast<double>(reference.lightPathSquares)) <=
              1e-12 * scale);
        int64_t cells = 0, rows = 0;
        for (int i = 0; i < lightCount; ++i) {
            int64_t rowCells = 0;
            for (int j = 0; j < cameraCount; ++j)
                rowCells += touched[static_cast<size_t>(i) * cameraCount + j];
            cells += rowCells;
            rows += rowCells > 0;
        }
        CHECK(sums.nonzeroCells == cells);
        CHECK(sums.lightPathsWithCells == rows);
        long double total = 0;
        for (double value : dense) total += value;
        CHECK(sums.meanLuminance() ==
              Approx(static_cast<double>(total / (lightCount * cameraCount))).margin(1e-13).epsilon(1e-12));
    }
}

TEST_CASE("decomposition: the ANOVA arrangement equals the literal estimators for any shift",
          "[decomposition]") {
    PathRng rng(12, 0, RngRole::Test, 1);
    PixelPairCollector collector;
    std::vector<double> dense;
    std::vector<char> touched;
    for (int trial = 0; trial < 300; ++trial) {
        const int lightCount = 2 + static_cast<int>(rng.uniform() * 7);
        const int cameraCount = 2 + static_cast<int>(rng.uniform() * 5);
        feedRandomPixel(rng, lightCount, cameraCount, collector, dense, touched);
        const DenseSums raw = denseSums(dense, lightCount, cameraCount, 0.0);
        const LiteralTerms literal = literalTerms(raw.sum, raw.sumSquares, raw.cameraPathSquares,
                                                  raw.lightPathSquares, lightCount, cameraCount);
        for (double shift : {std::nan(""), 0.0, -5.0, 40.0}) {
            // The collector keeps the pixel until the next beginPixel(), so one matrix serves every shift
            // (NaN here stands for the pixel's own mean).
            const PixelIterationSums sums = std::isnan(shift)
                                                ? collector.finishPixel(lightCount, cameraCount)
                                                : collector.finishPixel(lightCount, cameraCount, shift);
            const VarianceTerms terms = estimateVarianceTerms(sums);
            // The literal form in long double has error ~1e-19 Q/n; the double rearrangement a few eps of
            // Q'/(a-1)(b-1) <= Q'/n * 4 (Q' of F - shift: a far shift costs digits), so 1e-12 of it is safe.
            const double scale = 1e-12 * (1 + std::max(static_cast<double>(raw.sumSquares), sums.sumSquares) /
                                                  (lightCount * cameraCount));
            INFO("N_L = " << lightCount << ", N_C = " << cameraCount << ", shift " << sums.shift << ", V "
                          << terms.pairVariance << " literal " << static_cast<double>(literal.v));
            REQUIRE(terms.estimable);
            CHECK(std::fabs(terms.pairVariance - static_cast<double>(literal.v)) <= scale);
            CHECK(std::fabs(terms.cameraTerm - static_cast<double>(literal.b)) <= scale);
            CHECK(std::fabs(terms.lightTerm - static_cast<double>(literal.c)) <= scale);
            CHECK(std::fabs(terms.exactA - static_cast<double>(literal.v - literal.b - literal.c)) <= scale);
            // V and A are sums of non-negative mean squares: never negative, whatever the matrix.
            CHECK(terms.pairVariance >= 0);
            CHECK(terms.exactA >= 0);
        }
    }
}

// The z threshold of the statistical tests: each estimate is a mean over thousands of iterations, close to
// normal; |z| > 4 has probability 6e-5 per check, so the ~40 checks below give a false alarm with probability
// < 3e-3 (the seeds are fixed, so a pass is reproducible), while a bias of 4 standard errors is caught.
constexpr double kZThreshold = 4;

struct GridSize {
    int lightCount;
    int cameraCount;
};
const GridSize kGridSizes[] = {{2, 2}, {2, 50}, {50, 2}, {50, 50}};
constexpr int kSyntheticIterations = 4000;

TEST_CASE("decomposition: the estimators are unbiased for synthetic pixels with known V, B, C",
          "[decomposition]") {
    for (const SyntheticPixel& model : {mixedModel(), photonModel()}) {
        const TrueTerms truth = model.trueTerms();
        for (const GridSize& size : kGridSizes) {
            INFO("dense part " << model.dense() << ", N_L = " << size.lightCount
                               << ", N_C = " << size.cameraCount);
            const SyntheticRun run =
                runSynthetic(model, size.lightCount, size.cameraCount, kSyntheticIterations, 21);
            INFO("V " << run.v.mean() << " (" << truth.v << ", z " << zScore(run.v, truth.v) << "), B "
                      << run.b.mean() << " (" << truth.b << ", z " << zScore(run.b, truth.b) << "), C "
                      << run.c.mean() << " (" << truth.c << ", z " << zScore(run.c, truth.c) << ")");
            CHECK(zScore(run.luminance, truth.mean) < kZThreshold);
            CHECK(zScore(run.v, truth.v) < kZThreshold);
            CHECK(zScore(run.b, truth.b) < kZThreshold);
            CHECK(zScore(run.c, truth.c) < kZThreshold);
            CHECK(zScore(run.a, truth.v - truth.b - truth.c) < kZThreshold);
        }
    }
}

TEST_CASE("decomposition: the z test rejects the biased plug-in variance", "[decomposition]") {
    // Q/n - (T/n)^2 has expectation V - D: at N_L = N_C = 2 the bias D is a quarter of V + B + C. This shows
    // that the unbiasedness test above has the power to catch a wrong normalisation.
    for (const SyntheticPixel& model : {mixedModel(), photonModel()}) {
        const TrueTerms truth = model.trueTerms();
        const SyntheticRun run = runSynthetic(model, 2, 2, kSyntheticIterations, 21);
        CHECK(zScore(run.pluginV, truth.v) > kZThreshold);
        CHECK(zScore(run.pluginV, truth.v - exactNoise(truth.v, truth.b, truth.c, 2, 2)) < kZThreshold);
    }
}

TEST_CASE("decomposition: formula (D) gives the variance of the double mean over iterations",
          "[decomposition]") {
    for (const SyntheticPixel& model : {mixedModel(), photonModel()}) {
        const TrueTerms truth = model.trueTerms();
        for (const GridSize& size : kGridSizes) {
            INFO("dense part " << model.dense() << ", N_L = " << size.lightCount
                               << ", N_C = " << size.cameraCount);
            const double lightCount = size.lightCount;
            const double cameraCount = size.cameraCount;
            const SyntheticRun run =
                runSynthetic(model, size.lightCount, size.cameraCount, kSyntheticIterations, 31);
            const double predicted = exactNoise(truth.v, truth.b, truth.c, lightCount, cameraCount);
            // (D') with A = V - B - C is (D) rewritten.
            CHECK(approximateNoise(truth.v - truth.b - truth.c, truth.b, truth.c, lightCount, cameraCount) ==
                  Approx(predicted).epsilon(1e-14));
            // The sample variance s^2 of K values: for normal values (K-1) s^2 / D is chi-square with K-1
            // degrees of freedom, so s^2 / D has standard deviation sqrt(2/(K-1)). The photon term makes the
            // double mean heavy-tailed, for which Var(s^2) = (mu4 - D^2 (K-3)/(K-1)) / K with the fourth
            // central moment mu4; mu4 is estimated from the sample and the chi-square value is kept as the
            // floor. Tolerance 4 sigma.
            const double iterations = kSyntheticIterations;
            const double measured = run.luminance.variance();
            double fourthMoment = 0;
            for (double value : run.luminances) fourthMoment += std::pow(value - run.luminance.mean(), 4);
            fourthMoment /= iterations;
            const double chiSquareVariance = 2 * predicted * predicted / (iterations - 1);
            const double kurtosisVariance =
                (fourthMoment - measured * measured * (iterations - 3) / (iterations - 1)) / iterations;
            const double tolerance = kZThreshold * std::sqrt(std::max(chiSquareVariance, kurtosisVariance));
            INFO("measured " << measured << ", (D) " << predicted << ", tolerance " << tolerance);
            CHECK(std::fabs(measured - predicted) < tolerance);
            // At N_L = N_C = 2 the paper's (D') with A = V overestimates by (B + C)/4, which for the mixed
            // model is 40 % of D: the test resolves it (for the photon model B + C is too small against V).
            if (model.dense() && size.lightCount == 2 && size.cameraCount == 2)
                CHECK(std::fabs(measured - approximateNoise(truth.v, truth.b, truth.c, 2, 2)) > tolerance);
        }
    }
}

TEST_CASE("decomposition: constant F gives V, B, C = 0 to rounding from 1e-12 to 1e12", "[decomposition]") {
    PixelPairCollector collector;
    for (double value : {1e-12, 3.3e-7, 1.0, 7.1e5, 1e12}) {
        for (const GridSize& size : {GridSize{2, 2}, GridSize{5, 7}, GridSize{50, 3}}) {
            for (int pieces = 1; pieces <= 3; ++pieces) {
                // F_ij = value, arriving in 1, 2 or 3 contributions (value / 3 is inexact: F varies by ~eps
                // F).
                collector.beginPixel();
                for (int j = 0; j < size.cameraCount; ++j) {
                    for (int piece = 0; piece < pieces; ++piece)
                        for (int i = 0; i < size.lightCount; ++i)
                            collector.addContribution(static_cast<uint32_t>(i), value / pieces);
                    collector.endCameraPath();
                }
                for (int shiftKind = 0; shiftKind < 2; ++shiftKind) {
                    const PixelIterationSums sums =
                        shiftKind == 0 ? collector.finishPixel(size.lightCount, size.cameraCount)
                                       : collector.finishPixel(size.lightCount, size.cameraCount, value);
                    const VarianceTerms terms = estimateVarianceTerms(sums);
                    INFO("F = " << value << ", pieces " << pieces << ", N_L = " << size.lightCount);
                    // The rounded F deviate from their mean by a few eps F, so their variance is ~(eps F)^2;
                    // a bound of 4 eps F^2 still fails any formula that cancels terms of size F^2.
                    const double bound = 4 * kEpsilon * value * value;
                    CHECK(std::fabs(terms.pairVariance) <= bound);
                    CHECK(std::fabs(terms.cameraTerm) <= bound);
                    CHECK(std::fabs(terms.lightTerm) <= bound);
                    CHECK(std::fabs(terms.exactA) <= bound);
                    CHECK(terms.meanLuminance == Approx(value).epsilon(8 * kEpsilon));
                }
            }
        }
    }
}

TEST_CASE("decomposition: a huge constant plus small noise needs the shift", "[decomposition]") {
    const double offset = 1e8;
    SyntheticPixel noise = mixedModel();
    noise.mean = 0;
    noise.lightSigma *= 1e-3;
    noise.cameraHalfWidth *= 1e-3;
    noise.pairSigma *= 1e-3;
    noise.photonScale *= 1e-3;
    SyntheticPixel shifted = noise;
    shifted.mean = offset;
    const int lightCount = 20, cameraCount = 10;
    PixelPairCollector collector;
    std::vector<double> dense;
    for (uint64_t iteration = 0; iteration < 5; ++iteration) {
        feedSyntheticIteration(noise, lightCount, cameraCount, 41, iteration, collector);
        const VarianceTerms reference = estimateVarianceTerms(collector.finishPixel(lightCount, cameraCount));
        feedSyntheticIteration(shifted, lightCount, cameraCount, 41, iteration, collector, &dense);
        // Adding 1e8 rounds each F by up to 7.5e-9, relative 1e-5 of the noise (sigma ~ 1e-3): V, B, C of the
        // shifted matrix may differ from the noise's by a few 1e-5 of V, so allow 1e-4 of V.
        const double tolerance = 1e-4 * reference.pairVariance;
        const double previousMean = offset + 0.01;  // e.g. the running mean of earlier iterations
        for (const PixelIterationSums& sums :
             {collector.finishPixel(lightCount, cameraCount),
              collector.finishPixel(lightCount, cameraCount, previousMean)}) {
            const VarianceTerms terms = estimateVarianceTerms(sums);
            CHECK(std::fabs(terms.pairVariance - reference.pairVariance) < tolerance);
            CHECK(std::fabs(terms.cameraTerm - reference.cameraTerm) < tolerance);
            CHECK(std::fabs(terms.lightTerm - reference.lightTerm) < tolerance);
            CHECK(std::fabs(terms.exactA - reference.exactA) < tolerance);
        }
        // Unshifted, Q ~ 2e18 carries rounding errors ~ eps Q ~ 100, against V ~ 4e-6: no digit survives. The
        // literal formula in double returns O(1) garbage; the rearranged one with shift 0 clips its sums of
        // squares to [0, noise], so its V is at least half wrong.
        const VarianceTerms unshifted =
            estimateVarianceTerms(collector.finishPixel(lightCount, cameraCount, 0.0));
        const DenseSums raw = denseSums(dense, lightCount, cameraCount, 0.0);
        const LiteralTerms literal =
            literalTerms(static_cast<double>(raw.sum), static_cast<double>(raw.sumSquares),
                         static_cast<double>(raw.cameraPathSquares),
                         static_cast<double>(raw.lightPathSquares), lightCount, cameraCount);
        INFO("V " << reference.pairVariance << ", unshifted " << unshifted.pairVariance << ", literal "
                  << static_cast<double>(literal.v));
        CHECK(std::fabs(unshifted.pairVariance - reference.pairVariance) > 0.5 * reference.pairVariance);
        CHECK(std::fabs(static_cast<double>(literal.v) - reference.pairVariance) >
              10 * reference.pairVariance);
    }
}

TEST_CASE("decomposition: fewer than two paths give no V, B, C and misuse of the collector throws",
          "[decomposition]") {
    PixelPairCollector collector;
    collector.beginPixel();
    collector.addContribution(0, 2.0);
    collector.addContribution(2, 4.0);
    collector.endCameraPath();
    const VarianceTerms single = estimateVarianceTerms(collector.finishPixel(4, 1));
    CHECK(single.hasLuminance);
    CHECK_FALSE(single.estimable);
    CHECK(single.meanLuminance == Approx(1.5).epsilon(1e-15));
    CHECK_THROWS_AS(collector.finishPixel(4, 2), std::logic_error);  // one camera path was ended, not two
    CHECK_THROWS_AS(collector.finishPixel(2, 1), std::logic_error);  // light path index 2 >= N_L
    collector.addContribution(1, 1.0);
    CHECK_THROWS_AS(collector.finishPixel(4, 1), std::logic_error);  // after the last endCameraPath()

    collector.beginPixel();
    const VarianceTerms empty = estimateVarianceTerms(collector.finishPixel(10, 0));
    CHECK_FALSE(empty.hasLuminance);
    PixelVarianceStats stats;
    stats.add(empty);
    stats.add(single);
    CHECK(stats.luminance.count() == 1);
    CHECK(stats.pairVariance.count() == 0);
}

TEST_CASE("decomposition: running statistics merge to the statistics of the whole", "[decomposition]") {
    PathRng rng(51, 0, RngRole::Test, 1);
    std::vector<double> values;
    for (int k = 0; k < 1001; ++k) values.push_back(1e3 + (rng.uniform() - 0.5) * (1 + 10 * rng.uniform()));
    long double mean = 0;
    for (double value : values) mean += value;
    mean /= values.size();
    long double m2 = 0;
    for (double value : values) m2 += (value - mean) * (value - mean);
    RunningStats whole, parts[3];
    for (size_t k = 0; k < values.size(); ++k) {
        whole.add(values[k]);
        parts[k < 100 ? 0 : k < 700 ? 1 : 2].add(values[k]);
    }
    RunningStats merged;
    for (const RunningStats& part : parts) merged.merge(part);
    // Welford and Chan are backward stable: with mean/sd ~ 300 and 1000 values the relative error of M2 is
    // < 1e-13 in practice; 1e-12 is our bound for a merge to equal the whole "to rounding".
    for (const RunningStats& stats : {whole, merged}) {
        CHECK(stats.count() == 1001);
        CHECK(stats.mean() == Approx(static_cast<double>(mean)).epsilon(1e-12));
        CHECK(stats.sumSquaredDeviations() == Approx(static_cast<double>(m2)).epsilon(1e-12));
    }
    RunningStats small;
    for (double value : {1.0, 2.0, 3.0, 4.0}) small.add(value);
    CHECK(small.mean() == 2.5);
    CHECK(small.variance() == Approx(5.0 / 3).epsilon(1e-15));
    CHECK(small.standardError() == Approx(std::sqrt(5.0 / 12)).epsilon(1e-15));
    CHECK_THROWS_AS(RunningStats::fromState(-1, 0, 0), std::invalid_argument);
    CHECK_THROWS_AS(RunningStats::fromState(3, 1, -1), std::invalid_argument);
}

namespace {

// Fills an accumulator with iterations [first, last) of step `step` of random pixels; the pixel (1, 0) has
// one camera path (no V, B, C) so that the counts of the quantities differ.
void accumulateIterations(VarianceAccumulator& accumulator, int first, int last, int step) {
    PixelPairCollector collector;
    std::vector<double> dense;
    std::vector<char> touched;
    for (int iteration = first; iteration < last; iteration += step) {
        for (int y = 0; y < accumulator.height(); ++y) {
            for (int x = 0; x < accumulator.width(); ++x) {
                PathRng rng(61, static_cast<uint64_t>(iteration), RngRole::Test,
                            static_cast<uint64_t>(y * accumulator.width() + x));
                const int cameraCount = x == 1 && y == 0 ? 1 : 3;
                feedRandomPixel(rng, 6, cameraCount, collector, dense, touched);
                accumulator.addPixel(x, y, estimateVarianceTerms(collector.finishPixel(6, cameraCount)));
            }
        }
        accumulator.finishIteration();
    }
}

void checkStatsEqual(const RunningStats& a, const RunningStats& b, double relative) {
    CHECK(a.count() == b.count());
    const double scale = std::fabs(b.mean()) + std::sqrt(b.variance());
    CHECK(std::fabs(a.mean() - b.mean()) <= relative * scale);
    CHECK(std::fabs(a.sumSquaredDeviations() - b.sumSquaredDeviations()) <=
          relative * b.sumSquaredDeviations());
}

void checkPixelsEqual(const VarianceAccumulator& a, const VarianceAccumulator& b, double relative) {
    REQUIRE(a.width() == b.width());
    REQUIRE(a.height() == b.height());
    CHECK(a.lightPathCount() == b.lightPathCount());
    CHECK(a.cameraPathCount() == b.cameraPathCount());
    CHECK(a.iterationCount() == b.iterationCount());
    for (int y = 0; y < a.height(); ++y) {
        for (int x = 0; x < a.width(); ++x) {
            const PixelVarianceStats& p = a.pixel(x, y);
            const PixelVarianceStats& q = b.pixel(x, y);
            checkStatsEqual(p.luminance, q.luminance, relative);
            checkStatsEqual(p.pairVariance, q.pairVariance, relative);
            checkStatsEqual(p.cameraTerm, q.cameraTerm, relative);
            checkStatsEqual(p.lightTerm, q.lightTerm, relative);
            checkStatsEqual(p.exactA, q.exactA, relative);
            CHECK(p.negativePairVariance == q.negativePairVariance);
            CHECK(p.negativeCameraTerm == q.negativeCameraTerm);
            CHECK(p.negativeLightTerm == q.negativeLightTerm);
        }
    }
}

}  // namespace

TEST_CASE("decomposition: merging two half accumulators equals the whole", "[decomposition]") {
    VarianceAccumulator whole(3, 2, 6, 3), even(3, 2, 6, 3), odd(3, 2, 6, 3);
    accumulateIterations(whole, 0, 400, 1);
    accumulateIterations(even, 0, 400, 2);
    accumulateIterations(odd, 1, 400, 2);
    even.merge(odd);
    // Welford's and Chan's rounding over 400 values is ~400 eps of the spread, far below the 1e-12 asked.
    checkPixelsEqual(even, whole, 1e-12);
    CHECK(whole.pixel(1, 0).luminance.count() == 400);
    CHECK(whole.pixel(1, 0).cameraTerm.count() == 0);
    CHECK(whole.pixel(0, 0).cameraTerm.count() == 400);
    // B and C of these random cells are near 0, so some per-iteration estimates are negative; V never is.
    const NegativeEstimateCounts negatives = whole.negativeEstimates();
    CHECK(negatives.pairVariance == 0);
    CHECK(negatives.cameraTerm > 0);
    CHECK(negatives.lightTerm > 0);
    CHECK(negatives.cameraTerm == even.negativeEstimates().cameraTerm);
    CHECK(whole.negativeMeans().pairVariance == 0);
    CHECK(whole.shiftFor(2, 1) == whole.pixel(2, 1).luminance.mean());
    VarianceAccumulator otherSize(2, 3, 6, 3), otherPaths(3, 2, 7, 3);
    CHECK_THROWS_AS(whole.merge(otherSize), std::invalid_argument);
    CHECK_THROWS_AS(whole.merge(otherPaths), std::invalid_argument);
    CHECK_THROWS_AS(whole.pixel(3, 0), std::out_of_range);
}

TEST_CASE("decomposition: save and load round trip is exact and bad files are rejected", "[decomposition]") {
    VarianceAccumulator state(3, 2, 6, 3);
    accumulateIterations(state, 0, 50, 1);
    const std::string path = scratchPath("state.bin");
    state.save(path);
    const VarianceAccumulator loaded = VarianceAccumulator::load(path);
    checkPixelsEqual(loaded, state, 0.0);  // bit-exact: every double is stored with its 64 bits
    for (const auto& entry : std::filesystem::directory_iterator(std::filesystem::path(path).parent_path()))
        CHECK(entry.path().filename().string().rfind("decomposition_test_state.bin.tmp", 0) != 0);

    const std::string good = readBytes(path);
    REQUIRE(good.size() == 44 + 3 * 2 * 18 * 8);
    const std::string badPath = scratchPath("bad.bin");
    const auto rejects = [&](std::string bytes, const std::string& reason) {
        writeBytes(badPath, bytes);
        INFO(reason);
        try {
            VarianceAccumulator::load(badPath);
            FAIL("no InputError");
        } catch (const InputError& error) {
            CHECK(std::string(error.what()).find(badPath) != std::string::npos);
            CHECK(std::string(error.what()).find(reason) != std::string::npos);
        }
    };
    std::string bytes = good;
    bytes[0] = 'X';
    rejects(bytes, "bad magic");
    bytes = good;
    bytes[8] = 2;
    rejects(bytes, "unsupported version 2");
    rejects(good.substr(0, good.size() - 8), "expected");
    rejects(good + "x", "expected");
    rejects(good.substr(0, 20), "shorter than the header");
    bytes = good;
    bytes[44 + 7] = static_cast<char>(0xbf);  // the first count becomes negative
    rejects(bytes, "impossible");
    std::remove(badPath.c_str());
    std::remove(path.c_str());
    try {
        VarianceAccumulator::load(badPath);
        FAIL("no InputError");
    } catch (const InputError& error) {
        CHECK(std::string(error.what()).find(badPath) != std::string::npos);
    }
}

}  // namespace bdpm
