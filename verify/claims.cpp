#include "verify/claims.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>

#include "ref/core/error.h"
#include "ref/io/run_schema.h"
#include "ref/optimiser/paper_formulas.h"
#include "verify/claim_table.h"
#include "verify/error_curves.h"
#include "verify/layout.h"
#include "verify/run_folder.h"
#include "verify/text_format.h"

namespace bdpm::verify {
namespace {

// Regions need this many pixels to be judged: fewer give no stable region mean.
constexpr int kMinRegionPixels = 16;

// The pixels that see the scene and have camera paths in every one of runs.
std::vector<char> validIn(const std::vector<const RenderRun*>& runs) {
    std::vector<char> mask(runs.front()->mean.size(), 1);
    for (const RenderRun* run : runs)
        for (size_t p = 0; p < mask.size(); ++p) mask[p] = mask[p] && run->valid(p);
    return mask;
}

std::vector<char> andRegion(const std::vector<char>& mask, const RenderRun& run, int region) {
    std::vector<char> result(mask);
    for (size_t p = 0; p < result.size(); ++p)
        result[p] = result[p] && static_cast<int>(run.objectId[p]) == region;
    return result;
}

int count(const std::vector<char>& mask) { return static_cast<int>(std::count(mask.begin(), mask.end(), 1)); }

// Mean sigma = mean measured variance times CPU seconds per iteration over the mask [Eq. (1)].
Replicated meanSigma(const RenderRun& run, const std::vector<char>& mask) {
    return combine({maskedVariance(run, mask), cpuPerIteration(run)},
                   [](const std::vector<double>& x) { return figureOfMerit(x[0], x[1]); });
}

// H, the spread of a noise map: over square blocks of width/16 pixels with at least half their pixels in
// mask, the variance of log(block mean variance) less the part the measurement noise explains (the mean of
// each block's squared relative standard error, from its batches), square-rooted (0 when noise explains
// all). Logarithms, so that one block under the light cannot decide it, and the time per iteration (a
// common factor) drops out. The value and the leave-one-batch-out replicates.
Replicated blockLogSpread(const RenderRun& run, const std::vector<char>& mask) {
    const int side = std::max(2, run.width / 16);
    const size_t batches = run.batchVariance.size();
    // Per block: the batch sums of its masked pixels' variances.
    std::vector<std::vector<double>> blockBatches;
    for (int by = 0; by < run.height; by += side)
        for (int bx = 0; bx < run.width; bx += side) {
            std::vector<double> sums(batches, 0.0);
            int inside = 0, total = 0;
            for (int y = by; y < std::min(run.height, by + side); ++y)
                for (int x = bx; x < std::min(run.width, bx + side); ++x) {
                    ++total;
                    const size_t p = static_cast<size_t>(y) * run.width + x;
                    if (!mask[p]) continue;
                    ++inside;
                    for (size_t b = 0; b < batches; ++b) sums[b] += run.batchVariance[b][p];
                }
            if (2 * inside >= total && inside > 0) blockBatches.push_back(sums);
        }
    auto spread = [&](int left) {
        std::vector<double> logs;
        double noise = 0;
        for (const std::vector<double>& sums : blockBatches) {
            double s1 = 0, s2 = 0, used = 0;
            for (size_t b = 0; b < batches; ++b) {
                if (static_cast<int>(b) == left) continue;
                s1 += sums[b], s2 += sums[b] * sums[b], used += 1;
            }
            const double mean = s1 / used;
            if (!(mean > 0)) continue;
            logs.push_back(std::log(mean));
            noise += std::max(0.0, (s2 - s1 * s1 / used) / (used - 1)) / used / (mean * mean);
        }
        if (logs.size() < 2) return std::nan("");
        const double variance =
            std::pow(summarise(logs).stddev, 2) - noise / static_cast<double>(logs.size());
        return std::sqrt(std::max(0.0, variance));
    };
    Replicated result;
    result.value = spread(-1);
    for (size_t b = 0; b < batches; ++b) result.leaveOut.push_back(spread(static_cast<int>(b)));
    return result;
}

// (D) of one pixel from the independent estimate, split by term, with a bound on its error (the coefficient
// errors added linearly).
struct PixelPrediction {
    double V = 0, B = 0, C = 0, error = 0;
    double total() const { return V + B + C; }
};
PixelPrediction predictPixel(const ExrImage& k, size_t p, double lightPaths, double cameraPaths) {
    const double nl = lightPaths, nc = cameraPaths;
    const auto at = [&](const char* name) { return static_cast<double>(k.channels.at(name)[p]); };
    PixelPrediction d;  // [Eq. (D)]
    d.V = at("V") / (nl * nc);
    d.B = (1 - 1 / nl) * at("B") / nc;
    d.C = (1 - 1 / nc) * at("C") / nl;
    d.error =
        at("V_stderr") / (nl * nc) + (1 - 1 / nl) * at("B_stderr") / nc + (1 - 1 / nc) * at("C_stderr") / nl;
    return d;
}

// One judged sub-claim: its decision and the texts around it.
struct Judged {
    Decision decision;
    std::string statistic, why;
    bool skipped = false;
    bool empty = false;  // nothing could be judged: UNDECIDED
};

ClaimResult report(const std::string& id, const std::string& where, const Judged& judged, bool logScale) {
    const ClaimSpec& spec = claimSpec(id);
    ClaimResult result;
    result.id = id;
    result.where = where;
    result.title = spec.title;
    result.band = spec.bandText;
    result.statistic = judged.statistic;
    if (judged.skipped) {
        result.verdict = Verdict::Skip;
        result.why = judged.why;
        return result;
    }
    const Decision& d = judged.decision;
    result.verdict = d.verdict;
    if (judged.empty) {
        result.verdict = Verdict::Undecided;
        result.power = "-";
        result.why = judged.why;
        return result;
    }
    const Band& band = spec.band;
    // What the test would catch, on the statistic's scale and, for log ratios, as a factor.
    std::string beyond = fmt("%.3g", d.detectableBeyond);
    if (logScale) {
        const double factor = std::exp(std::max(std::isfinite(band.upper) ? band.upper : 0.0,
                                                std::isfinite(band.lower) ? -band.lower : 0.0) +
                                       d.detectableBeyond);
        beyond += fmt(" (a factor %.3g off)", factor);
    }
    result.power = "FAILs with 90 % probability when the truth lies beyond the band by " + beyond +
                   fmt("; PASSes with 90 %% probability when it lies inside by %.3g", d.passableWithin);
    result.statistic +=
        fmt(" [estimate %.4g, se %.3g, fail t %.2f]", d.estimate.value, d.estimate.standardError, d.failT);
    result.estimate = d.estimate;
    result.why = d.verdict == Verdict::Pass ? "holds: the interval lies inside the band. " + judged.why
                 : d.verdict == Verdict::Fail
                     ? "does not hold: the interval lies outside the band. " + judged.why
                     : "the data cannot tell: the interval straddles the band's edge. " + judged.why;
    return result;
}

Judged nothingToJudge(const std::string& what) {
    Judged j;
    j.empty = true;
    j.statistic = "nothing judged: " + what;
    j.why = "nothing to judge (" + what + "): a claim with no data is undecided, never passed";
    return j;
}

Judged skipped(const std::string& why) {
    Judged j;
    j.skipped = true;
    j.statistic = "-";
    j.why = why;
    return j;
}

// The renders of claim 1: the method's, the uniform baseline and the paper's sweep between its ends, across
// the N_L and n_C of the experiment (the sweep's ends belong to claims 2a, 4 and 8).
std::vector<std::string> predictionRenders(const Manifest& m) {
    std::vector<std::string> names = {kOptimalMember, kUniformMember,
                                      lightPathVariant(m.paperSweep.front(), false),
                                      lightPathVariant(m.paperSweep.front(), true)};
    for (size_t k = 1; k + 1 < m.paperSweep.size(); ++k) names.push_back(paperMember(m.paperSweep[k]));
    return names;
}

// Claim 1a/1b: cells (render, region) where term `dominant` (0 = V, 1 = B) is at least half of (D).
Judged claimPredictionCells(const RadiusRun& d, const Manifest& m, int dominant, const std::string& id,
                            double alpha) {
    std::vector<Replicated> cells;
    std::vector<double> predictionErrors, weights;
    std::string where;
    for (const std::string& name : predictionRenders(m)) {
        const RenderRun& run = d.render(name);
        const std::vector<char> valid = validIn({&run});
        for (size_t region = 0; region < run.objects.size(); ++region) {
            const std::vector<char> mask = andRegion(valid, run, static_cast<int>(region));
            if (count(mask) < kMinRegionPixels) continue;
            PixelPrediction sum;
            double errorSquares = 0;
            for (size_t p = 0; p < mask.size(); ++p) {
                if (!mask[p]) continue;
                const PixelPrediction pixel =
                    predictPixel(d.checkCoeffs, p, run.lightPaths, run.cameraPaths[p]);
                sum.V += pixel.V;
                sum.B += pixel.B;
                sum.C += pixel.C;
                errorSquares += pixel.error * pixel.error;
            }
            const double share = (dominant == 0 ? sum.V : sum.B) / sum.total();
            if (!(share >= 0.5) || !(sum.total() > 0)) continue;
            const double predicted = sum.total() / count(mask);
            cells.push_back(combine({maskedVariance(run, mask)}, [predicted](const std::vector<double>& x) {
                return std::log(x[0] / predicted);
            }));
            predictionErrors.push_back(std::sqrt(errorSquares) / sum.total());
            weights.push_back(
                1 / (std::pow(cells.back().standardError(), 2) + std::pow(predictionErrors.back(), 2)));
            where += name + "/" + run.objects[region] + fmt(" %+.3f; ", cells.back().value);
        }
    }
    if (cells.empty())
        return nothingToJudge(dominant == 0 ? "no cell where V dominates" : "no cell where B dominates");
    double weightSum = 0;
    for (double w : weights) weightSum += w;
    const Replicated pooled = combine(cells, [&](const std::vector<double>& x) {
        double mean = 0;
        for (size_t k = 0; k < x.size(); ++k) mean += weights[k] * x[k] / weightSum;
        return mean;
    });
    // The prediction errors of one region are shared by the renders: add them as if fully correlated.
    double predictionError = 0;
    for (size_t k = 0; k < cells.size(); ++k) predictionError += weights[k] * predictionErrors[k] / weightSum;
    Judged j;
    j.decision = decide(estimateOf(pooled, predictionError * predictionError), claimSpec(id).band, alpha);
    j.statistic =
        fmt("weighted mean log(measured/(D)) %+.4f over %d cells (", pooled.value, int(cells.size())) +
        where + ")";
    j.why = "log(measured/predicted) per cell is listed";
    return j;
}

// Claim 1c: the pixels where C/N_L is at least a tenth of (D).
Judged claimPredictionLightTerm(const RadiusRun& d, const Manifest& m, double alpha) {
    std::vector<Estimate> cells;
    std::string where;
    int pixels = 0;
    for (const std::string& name : predictionRenders(m)) {
        const RenderRun& run = d.render(name);
        std::vector<char> mask = validIn({&run});
        const int validPixels = count(mask);
        double predicted = 0, errorSquares = 0;
        for (size_t p = 0; p < mask.size(); ++p) {
            if (!mask[p]) continue;
            const PixelPrediction pixel = predictPixel(d.checkCoeffs, p, run.lightPaths, run.cameraPaths[p]);
            mask[p] = pixel.C >= 0.1 * pixel.total() && pixel.total() > 0;
            if (!mask[p]) continue;
            predicted += pixel.total();
            errorSquares += pixel.error * pixel.error;
        }
        const int n = count(mask);
        pixels += n;
        // C is judged where the light term matters: in at least 1 % of the pixels that see the scene.
        if (n < kMinRegionPixels || 100 * n < validPixels) continue;
        const double mean = predicted / n;
        const Replicated ratio = combine({maskedVariance(run, mask)}, [mean](const std::vector<double>& x) {
            return std::log(x[0] / mean);
        });
        cells.push_back(estimateOf(ratio, errorSquares / (predicted * predicted)));
        where += name + fmt(" %+.3f (%d px); ", ratio.value, n);
    }
    if (cells.empty())
        return skipped(
            fmt("C/N_L is at least a tenth of (D) in %d pixels of the six renders, under 1 %% of each: the "
                "light term is negligible here, as the paper's (4) assumes",
                pixels));
    Judged j;
    size_t worst = 0;
    j.decision = decideEvery(cells, claimSpec("1c").band, alpha, &worst);
    j.statistic = "log(measured/(D)) " + where;
    j.why = "every render with such pixels is judged";
    return j;
}

// Claim 1d: the mean square relative error of (4) over square blocks of width/8 pixels (each block's summed
// variance; a single pixel's variance is too noisy to judge, paper_notes.md section 5), every pixel of the
// block seeing the scene with C/N_L under a tenth of (D), the premise of (4). The batches split into
// halves a and b give two independent measurements, so (m_a - D)(m_b - D) estimates (m - D)^2 without the
// measurement's own noise; the prediction's noise (its standard error squared) is taken off. Replicates
// leave out one pair of batches (one from each half).
Judged claimPredictionBlocks(const RadiusRun& d, double alpha) {
    const RenderRun& run = d.render(kOptimalMember);
    const std::vector<char> valid = validIn({&run});
    const size_t half = run.batchVariance.size() / 2;
    const int side = std::max(2, run.width / 8);
    struct Block {
        std::vector<size_t> pixels;
        double predicted = 0, predictedError2 = 0;
    };
    std::vector<Block> blocks;
    for (int by = 0; by < run.height; by += side)
        for (int bx = 0; bx < run.width; bx += side) {
            Block block;
            bool usable = true;
            for (int y = by; y < std::min(run.height, by + side) && usable; ++y)
                for (int x = bx; x < std::min(run.width, bx + side) && usable; ++x) {
                    const size_t p = static_cast<size_t>(y) * run.width + x;
                    const PixelPrediction pixel =
                        predictPixel(d.checkCoeffs, p, run.lightPaths, run.cameraPaths[p]);
                    usable = valid[p] && pixel.C < 0.1 * pixel.total();
                    if (!usable) break;
                    const auto at = [&](const char* name) {
                        return static_cast<double>(d.checkCoeffs.channels.at(name)[p]);
                    };
                    const double nl = run.lightPaths, nc = run.cameraPaths[p];
                    block.pixels.push_back(p);
                    block.predicted += varianceNoLightTerm(at("V"), at("B"), nl, nc);  // [Eq. (4)]
                    block.predictedError2 += std::pow(at("V_stderr") / (nl * nc) + at("B_stderr") / nc, 2);
                }
            if (usable && block.predicted > 0) blocks.push_back(block);
        }
    if (blocks.size() < 16) return nothingToJudge(fmt("%d blocks that see the scene", int(blocks.size())));
    auto excess = [&](int leftPair) {
        double sum = 0;
        for (const Block& block : blocks) {
            double a = 0, b = 0;
            for (size_t k = 0; k < half; ++k) {
                if (static_cast<int>(k) == leftPair) continue;
                for (size_t p : block.pixels)
                    a += run.batchVariance[k][p], b += run.batchVariance[k + half][p];
            }
            const double used = static_cast<double>(leftPair < 0 ? half : half - 1);
            const double D = block.predicted;
            sum += ((a / used - D) * (b / used - D) - block.predictedError2) / (D * D);
        }
        return sum / static_cast<double>(blocks.size());
    };
    Replicated value;
    value.value = excess(-1);
    for (size_t k = 0; k < half; ++k) value.leaveOut.push_back(excess(static_cast<int>(k)));
    Judged j;
    j.decision = decide(estimateOf(value), claimSpec("1d").band, alpha);
    j.statistic = fmt("excess mean square relative error %.4f (RMS %.3f) over %d blocks of %dx%d pixels",
                      value.value, std::sqrt(std::max(0.0, value.value)), int(blocks.size()), side, side);
    j.why = "the paper's Figure 3, block by block";
    return j;
}

// Claim 2a: every pair of regions alike in sqrt(mean sigma) at the largest n_C, pixels with N_C(p) >= 3.
Judged claimHomogeneousRegions(const RadiusRun& d, const Manifest& m, double alpha) {
    const RenderRun& run = d.render(paperMember(m.paperSweep.back()));
    std::vector<char> mask = validIn({&run});
    for (size_t p = 0; p < mask.size(); ++p) mask[p] = mask[p] && run.cameraPaths[p] >= 3;
    std::vector<Replicated> regions;
    std::vector<std::string> names;
    const std::vector<char> valid = validIn({&run});
    for (size_t region = 0; region < run.objects.size(); ++region) {
        // The regions (5) governs: most of their pixels have N_C(p) >= 3.
        const std::vector<char> inRegion = andRegion(mask, run, static_cast<int>(region));
        const int governed = count(inRegion), all = count(andRegion(valid, run, static_cast<int>(region)));
        if (governed < kMinRegionPixels || 2 * governed < all) continue;
        regions.push_back(maskedVariance(run, inRegion));
        names.push_back(run.objects[region] + fmt(" (%d px)", count(inRegion)));
    }
    if (regions.size() < 2) return nothingToJudge("fewer than two regions where most pixels have N_C >= 3");
    std::vector<Estimate> cells;
    std::string statistic;
    for (size_t a = 0; a < regions.size(); ++a)
        for (size_t b = a + 1; b < regions.size(); ++b) {
            const Replicated ratio = combine({regions[a], regions[b]}, [](const std::vector<double>& x) {
                return 0.5 * std::log(x[0] / x[1]);
            });
            cells.push_back(estimateOf(ratio));
        }
    for (size_t a = 0; a < regions.size(); ++a)
        statistic += names[a] + fmt(" %.3g; ", std::sqrt(regions[a].value / regions[0].value));
    Judged j;
    j.decision = decideEvery(cells, claimSpec("2a").band, alpha, nullptr);
    j.statistic = "sqrt(mean sigma) relative to " + names[0] + ": " + statistic;
    j.why = fmt("n_C = %g", m.paperSweep.back());
    return j;
}

// log(H(a) / H(b)) over the pixels valid in both.
Replicated spreadRatio(const RenderRun& a, const RenderRun& b) {
    const std::vector<char> mask = validIn({&a, &b});
    return combine({blockLogSpread(a, mask), blockLogSpread(b, mask)},
                   [](const std::vector<double>& x) { return std::log(x[0] / x[1]); });
}

Judged claimMoreHomogeneous(const RadiusRun& d, double alpha) {
    const Replicated ratio = spreadRatio(d.render(kOptimalMember), d.render(kUniformMember));
    if (!std::isfinite(ratio.value)) return nothingToJudge("fewer than two blocks");
    Judged j;
    j.decision = decide(estimateOf(ratio), claimSpec("2b").band, alpha);
    j.statistic = fmt("H_optimal / H_uniform = %.3f", std::exp(ratio.value));
    j.why = "spread of log(block mean sigma) over the same pixels";
    return j;
}

// Claim 2c: where paper rounding raised N_C(p) above x < 3, the noise fell as (D) with the integer says.
Judged claimRoundingDeparture(const RadiusRun& d, double alpha) {
    const RenderRun& run = d.render(kOptimalMember);
    std::vector<char> mask = validIn({&run});
    double atReal = 0, atInteger = 0, errorSquares = 0;
    for (size_t p = 0; p < mask.size(); ++p) {
        const double x = run.cameraPathsTarget[p], used = run.cameraPaths[p];
        mask[p] = mask[p] && x > 0 && x < 3 && used > x;
        if (!mask[p]) continue;
        const PixelPrediction real = predictPixel(d.checkCoeffs, p, run.lightPaths, x);
        atReal += real.total();
        atInteger += predictPixel(d.checkCoeffs, p, run.lightPaths, used).total();
        errorSquares += real.error * real.error;
    }
    const int n = count(mask);
    if (n < kMinRegionPixels) return nothingToJudge(fmt("%d pixels with N_C(p) < 3 raised by rounding", n));
    const double implied = std::log(atInteger / atReal);
    const double meanReal = atReal / n;
    const Replicated beta = combine({maskedVariance(run, mask)}, [&](const std::vector<double>& x) {
        return std::log(x[0] / meanReal) / implied;
    });
    Judged j;
    j.decision = decide(estimateOf(beta, errorSquares / (atReal * atReal) / (implied * implied)),
                        claimSpec("2c").band, alpha);
    j.statistic = fmt("beta %.3f: measured/(D at x) %.3f, implied by rounding %.3f, %d pixels", beta.value,
                      std::exp(beta.value * implied), std::exp(implied), n);
    j.why = "rounding up lowers the noise of the pixels it serves";
    return j;
}

// log(measured CPU time per iteration / (9')) of a member rendered at mean rays n.
Replicated timeModelError(const RenderRun& run, const ReplicatedSums& sums, double n) {
    return combineIndexed({cpuPerIteration(run)}, sums.count(), [&](const std::vector<double>& x, int b) {
        return std::log(x[0] / iterationTime(sums.at(b, n), run.lightPaths, n));  // [Eq. (9')]
    });
}

// The mean measured variance over the mean (D) of the mask's pixels, (D) from the independent estimate with
// the N_C(p) the render used [Eq. (D)].
double noiseModelRatio(const RadiusRun& d, const RenderRun& run, const std::vector<char>& mask) {
    double predicted = 0;
    for (size_t p = 0; p < mask.size(); ++p)
        if (mask[p]) predicted += predictPixel(d.checkCoeffs, p, run.lightPaths, run.cameraPaths[p]).total();
    return maskedVariance(run, mask).value / (predicted / count(mask));
}

// Claim 3: the slope of log(measured mean sigma) on log (S) over the fractional sweep.
Judged claimSweep(const RadiusRun& d, const Manifest& m, const ReplicatedSums& sums, double alpha) {
    std::vector<const RenderRun*> runs;
    for (double n : m.fractionalSweep) runs.push_back(&d.render(fractionalMember(n)));
    // Pixels with an expected 3 camera paths per variance batch in every member: a batch variance needs two.
    std::vector<char> mask = validIn(runs);
    for (const RenderRun* run : runs) {
        const double perBatch = static_cast<double>(run->iterations.size()) / run_schema::kVarianceBatches;
        for (size_t p = 0; p < mask.size(); ++p)
            mask[p] = mask[p] && run->cameraPathsTarget[p] * perBatch >= 3;
    }
    if (count(mask) < kMinRegionPixels) return nothingToJudge("fewer than 16 pixels with 3 paths per batch");
    std::vector<Replicated> inputs;
    for (const RenderRun* run : runs) inputs.push_back(meanSigma(*run, mask));
    const size_t members = runs.size();
    // The least-squares slope of log(measured) on log (S') [Eq. (S), (2')], and of (S) without tau_0.
    auto slope = [&](const std::vector<double>& x, int b, bool withFixedCost) {
        double mx = 0, my = 0;
        std::vector<double> xs, ys;
        for (size_t k = 0; k < members; ++k) {
            const double n = m.fractionalSweep[k];
            const TimingSums t = withFixedCost ? sums.at(b, n) : sums.paper(b);
            xs.push_back(std::log(sigmaOfRays(t, runs[k]->lightPaths, n)));
            ys.push_back(std::log(x[k]));
            mx += xs.back() / members;
            my += ys.back() / members;
        }
        double sxy = 0, sxx = 0;
        for (size_t k = 0; k < members; ++k) {
            sxy += (xs[k] - mx) * (ys[k] - my);
            sxx += (xs[k] - mx) * (xs[k] - mx);
        }
        return sxy / sxx;
    };
    const Replicated beta = combineIndexed(
        inputs, sums.count(), [&](const std::vector<double>& x, int b) { return slope(x, b, true); });
    std::string statistic;
    const double last = inputs[members - 1].value;
    auto model = [&](size_t k) {
        return sigmaOfRays(sums.at(-1, m.fractionalSweep[k]), runs[k]->lightPaths, m.fractionalSweep[k]);
    };
    // Beside each ratio, its two factors' own departures: the noise from (D) and the time from (9').
    for (size_t k = 0; k < members; ++k) {
        const double n = m.fractionalSweep[k];
        statistic +=
            fmt("n_C=%g: %.3f vs (S') %.3f (noise/(D) %.3f, time/(9') %.3f); ", n, inputs[k].value / last,
                model(k) / model(members - 1), noiseModelRatio(d, *runs[k], mask),
                std::exp(timeModelError(*runs[k], sums, n).value));
    }
    std::vector<double> values;
    for (const Replicated& r : inputs) values.push_back(r.value);
    statistic += fmt("slope on the paper's (S) without the fixed cost %.3f (tau_0 = %.3g s); ",
                     slope(values, -1, false), sums.fixedTime(-1));
    Judged j;
    j.decision = decide(estimateOf(beta), claimSpec("3").band, alpha);
    j.statistic = fmt("slope %.3f; sigma/sigma(n_max) measured vs (S'): ", beta.value) + statistic +
                  fmt("%d pixels", count(mask));
    j.why = "(S) with the time sums and the fixed cost re-measured in the same run";
    return j;
}

// Claim 4: sigma at N_L*/3 and 3 N_L* against N_L*, measured and by (S), at n_C = n.
Judged claimWideOptimum(const RadiusRun& d, const ReplicatedSums& sums, double n, const std::string& id,
                        double alpha) {
    const RenderRun& centre = d.render(paperMember(n));
    const RenderRun& third = d.render(lightPathVariant(n, false));
    const RenderRun& triple = d.render(lightPathVariant(n, true));
    std::vector<char> mask = validIn({&centre, &third, &triple});
    for (size_t p = 0; p < mask.size(); ++p)
        mask[p] =
            mask[p] && centre.cameraPaths[p] >= 3 && third.cameraPaths[p] >= 3 && triple.cameraPaths[p] >= 3;
    if (count(mask) < kMinRegionPixels)
        return nothingToJudge("fewer than 16 pixels with N_C >= 3 in all three");
    std::vector<Estimate> cells;
    std::string statistic;
    // The two factors of sigma at N_L*, against which each variant's are printed.
    const double centreNoise = noiseModelRatio(d, centre, mask);
    const double centreTime = std::exp(timeModelError(centre, sums, n).value);
    for (const RenderRun* variant : {&third, &triple}) {
        const std::vector<Replicated> inputs = {meanSigma(*variant, mask), meanSigma(centre, mask)};
        const Replicated departure =
            combineIndexed(inputs, sums.count(), [&](const std::vector<double>& x, int b) {
                const TimingSums t = sums.at(b, n);
                return std::log(x[0] / x[1]) - std::log(sigmaOfRays(t, variant->lightPaths, n) /
                                                        sigmaOfRays(t, centre.lightPaths, n));  // [Eq. (S')]
            });
        cells.push_back(estimateOf(departure));
        const TimingSums t = sums.at(-1, n);
        // Beside the ratio, its two factors' own departures at N_L and at N_L*, as claim 3 prints them.
        statistic +=
            fmt("N_L=%g: sigma/sigma* %.3f, (S') %.3f (noise/(D) %.3f vs %.3f, time/(9') %.3f vs %.3f); ",
                variant->lightPaths, inputs[0].value / inputs[1].value,
                sigmaOfRays(t, variant->lightPaths, n) / sigmaOfRays(t, centre.lightPaths, n),
                noiseModelRatio(d, *variant, mask), centreNoise,
                std::exp(timeModelError(*variant, sums, n).value), centreTime);
    }
    Judged j;
    j.decision = decideEvery(cells, claimSpec(id).band, alpha, nullptr);
    j.statistic = fmt("n_C=%g, N_L*=%g: ", n, centre.lightPaths) + statistic + fmt("%d pixels", count(mask));
    j.why = "departures from the ratios (S) predicts with the fixed cost (S')";
    return j;
}

Judged claimTimeModel(const RadiusRun& d, const Manifest& m, const ReplicatedSums& sums, double alpha) {
    std::vector<Estimate> cells;
    std::string statistic;
    for (double n : m.paperSweep) {
        if (n < 10) continue;
        const Replicated error = timeModelError(d.render(paperMember(n)), sums, n);
        cells.push_back(estimateOf(error));
        statistic += fmt("n_C=%g: measured/(9) %.3f; ", n, std::exp(error.value));
    }
    if (cells.empty()) return nothingToJudge("no n_C >= 10 in the sweep");
    Judged j;
    j.decision = decideEvery(cells, claimSpec("5a").band, alpha, nullptr);
    j.statistic = statistic + "CPU seconds per iteration";
    j.why = "(9) with the fixed cost (9') from the time sums re-measured in the same run";
    return j;
}

// (2) with counted work: the camera and merge phases per iteration as a linear function of the camera rays
// and the photons tested, plus a constant (the fixed cost); the unit costs by least squares over the
// section-5 timing runs and the fractional sweep of the same interleaved run, leaving out the render the
// claim judges (an out-of-sample prediction, so that its own time cannot move the model).
struct CountedWorkModel {
    std::vector<double> unitCosts;  // constant, per camera ray, per photon tested
    double predict(const RenderRun& run) const {
        const std::vector<double> x = run.meanCounters();
        double t = unitCosts[0];
        for (size_t k = 0; k < x.size(); ++k) t += unitCosts[k + 1] * x[k];
        return t;
    }
};

CountedWorkModel fitCountedWork(const RadiusRun& d, const std::string& leftOut) {
    const size_t unknowns = 1 + RenderRun::kCounters;
    std::vector<std::vector<double>> normal(unknowns, std::vector<double>(unknowns + 1, 0.0));
    std::vector<const RenderRun*> members;
    for (const auto& entry : d.renders)
        if (entry.first != leftOut &&
            (entry.first.rfind("timing_", 0) == 0 || entry.first.find("_frac") != std::string::npos))
            members.push_back(&entry.second);
    // Scale the unknowns so that the normal equations stay well conditioned.
    std::vector<double> scale(unknowns, 1.0);
    for (const RenderRun* run : members) {
        const std::vector<double> x = run->meanCounters();
        for (size_t k = 0; k < x.size(); ++k) scale[k + 1] = std::max(scale[k + 1], x[k]);
    }
    for (const RenderRun* member : members) {
        const RenderRun& run = *member;
        double y = 0;
        for (const IterationTime& it : run.iterations)
            y += (it.cpuCamera + it.cpuMerge) / run.iterations.size();
        if (!(y > 0)) continue;  // no time to be relative to
        // Residuals relative to the member's time: every member weighs the same, however long its iteration.
        // In seconds, the n_C = 50 members (0.4 s) set the constant and the 5 ms members the claim compares
        // have no say (paper_notes.md section 5.4, claim 5b).
        std::vector<double> row = {1.0};
        for (double x : run.meanCounters()) row.push_back(x);
        for (size_t k = 0; k < unknowns; ++k) row[k] /= scale[k] * y;
        for (size_t a = 0; a < unknowns; ++a) {
            for (size_t b = 0; b < unknowns; ++b) normal[a][b] += row[a] * row[b];
            normal[a][unknowns] += row[a];
        }
    }
    // Gauss-Jordan with partial pivoting.
    for (size_t c = 0; c < unknowns; ++c) {
        size_t pivot = c;
        for (size_t r = c + 1; r < unknowns; ++r)
            if (std::fabs(normal[r][c]) > std::fabs(normal[pivot][c])) pivot = r;
        std::swap(normal[c], normal[pivot]);
        if (normal[c][c] == 0) throw std::logic_error("counted work: singular fit");
        for (size_t r = 0; r < unknowns; ++r) {
            if (r == c) continue;
            const double f = normal[r][c] / normal[c][c];
            for (size_t k = c; k <= unknowns; ++k) normal[r][k] -= f * normal[c][k];
        }
    }
    CountedWorkModel model;
    for (size_t k = 0; k < unknowns; ++k)
        model.unitCosts.push_back(normal[k][unknowns] / normal[k][k] / scale[k]);
    return model;
}

Judged claimRoundingTime(const RadiusRun& d, const Manifest& m, double alpha) {
    const double n = m.fractionalSweep.front();
    const RenderRun& paper = d.render(paperMember(n));
    const RenderRun& fractional = d.render(fractionalMember(n));
    // [Eq. (2)] with counted work: what the rays paper rounding adds cost at the run's unit costs; the light
    // phase (the same N_L) as measured.
    const CountedWorkModel model = fitCountedWork(d, fractionalMember(n));
    const double light = phaseCpuPerIteration(fractional, 0).value;
    const double implied = std::log((light + model.predict(paper)) / (light + model.predict(fractional)));
    const Replicated beta =
        combine({cpuPerIteration(paper), cpuPerIteration(fractional)},
                [implied](const std::vector<double>& x) { return std::log(x[0] / x[1]) / implied; });
    Judged j;
    j.decision = decide(estimateOf(beta), claimSpec("5b").band, alpha);
    j.statistic =
        fmt("n_C=%g: camera paths %.0f against %.0f per iteration; t_paper/t_fractional measured %.4f, by "
            "(2) with counted work %.4f: beta %.3f",
            n, paper.counters[0], fractional.counters[0], std::exp(beta.value * implied), std::exp(implied),
            beta.value);
    j.why = "paper rounding against fractional allocation of the same real map, interleaved";
    return j;
}

Judged claimTimeModelWorseAtSmall(const RadiusRun& d, const Manifest& m, const ReplicatedSums& sums,
                                  double alpha) {
    // The smallest n_C rendered with the paper's rounding (the fractional sweep's first), where rounding
    // raises the rays most, against the paper sweep's largest. n_C = 5 is only shown: its few per cent a busy
    // neighbour halves (paper_notes.md 5.4).
    const double small = m.fractionalSweep.front(), middle = m.paperSweep.front(),
                 large = m.paperSweep.back();
    const Replicated atSmall = timeModelError(d.render(paperMember(small)), sums, small);
    const Replicated atMiddle = timeModelError(d.render(paperMember(middle)), sums, middle);
    const Replicated atLarge = timeModelError(d.render(paperMember(large)), sums, large);
    const Replicated difference =
        combine({atSmall, atLarge}, [](const std::vector<double>& x) { return x[0] - x[1]; });
    Judged j;
    j.decision = decide(estimateOf(difference), claimSpec("5c").band, alpha);
    j.statistic =
        fmt("measured/(9) %.4f at n_C=%g, %.4f at n_C=%g (not judged), %.4f at n_C=%g",
            std::exp(atSmall.value), small, std::exp(atMiddle.value), middle, std::exp(atLarge.value), large);
    j.why = "the real time exceeds (9) more at the smallest n_C than at the largest";
    return j;
}

Judged claimSmallRadius(const std::vector<RadiusRun>& radii, const std::vector<ReplicatedSums>& sums,
                        const Manifest& m, double alpha) {
    if (radii.size() < 2) return skipped("needs both radii (default and paper profiles)");
    size_t large = 0, small = 1;
    if (radii[small].radius > radii[large].radius) std::swap(large, small);
    std::vector<Estimate> cells;
    std::string statistic;
    for (double n : m.paperSweep) {
        // The two radii's batches are independent, so pairing replicate b of one with b of the other is a
        // valid jackknife unit.
        const Replicated ratio =
            combineIndexed({}, sums[small].count(), [&](const std::vector<double>&, int b) {
                return std::log(optimalLightPaths(sums[small].at(b, n), n) /
                                optimalLightPaths(sums[large].at(b, n), n));  // [Eq. (6')]
            });
        cells.push_back(estimateOf(ratio));
        statistic += fmt("n_C=%g: %.3g; ", n, std::exp(ratio.value));
    }
    Judged j;
    j.decision = decideEvery(cells, claimSpec("6").band, alpha, nullptr);
    j.statistic = "N_L*(small R)/N_L*(large R) " + statistic;
    j.why = "(6) with each radius's re-measured time sums and fixed cost (6')";
    return j;
}

Judged claimBeatsUniform(const RadiusRun& d, double alpha) {
    const RenderRun& opt = d.render(kOptimalMember);
    const RenderRun& uni = d.render(kUniformMember);
    const std::vector<char> valid = validIn({&opt, &uni});
    std::vector<Replicated> inputs;
    std::vector<std::string> names;
    for (size_t region = 0; region < opt.objects.size(); ++region) {
        const std::vector<char> mask = andRegion(valid, opt, static_cast<int>(region));
        if (count(mask) < kMinRegionPixels) continue;
        inputs.push_back(meanSigma(uni, mask));
        inputs.push_back(meanSigma(opt, mask));
        names.push_back(opt.objects[region]);
    }
    if (names.empty()) return nothingToJudge("no region with 16 pixels");
    auto worst = [](const std::vector<double>& x, size_t offset) {
        double w = 0;
        for (size_t k = offset; k < x.size(); k += 2) w = std::max(w, x[k]);
        return w;
    };
    const Replicated ratio =
        combine(inputs, [&](const std::vector<double>& x) { return std::log(worst(x, 0) / worst(x, 1)); });
    std::string statistic;
    for (size_t r = 0; r < names.size(); ++r)
        statistic +=
            names[r] + fmt(" uniform %.3g optimal %.3g; ", inputs[2 * r].value, inputs[2 * r + 1].value);
    Judged j;
    j.decision = decide(estimateOf(ratio), claimSpec("7").band, alpha);
    j.statistic = fmt("worst region sigma, uniform / optimal %.3f: ", std::exp(ratio.value)) + statistic;
    j.why = "the same N_L and mean camera rays";
    return j;
}

Judged claimHomogeneityGrows(const RadiusRun& d, const Manifest& m, double alpha) {
    const Replicated ratio =
        spreadRatio(d.render(paperMember(m.paperSweep.back())), d.render(paperMember(m.paperSweep.front())));
    if (!std::isfinite(ratio.value)) return nothingToJudge("fewer than two blocks");
    Judged j;
    j.decision = decide(estimateOf(ratio), claimSpec("8a").band, alpha);
    j.statistic =
        fmt("H(n_C=%g) / H(n_C=%g) = %.3f", m.paperSweep.back(), m.paperSweep.front(), std::exp(ratio.value));
    j.why = "spread of log(block mean sigma) over the same pixels";
    return j;
}

Judged claimSmallBoxBelow(const RadiusRun& d, const Manifest& m, double alpha) {
    const auto region = [&](const std::string& name) {
        const auto found = std::find(d.objects.begin(), d.objects.end(), name);
        return found == d.objects.end() ? -1 : static_cast<int>(found - d.objects.begin());
    };
    const int smallbox = region("smallbox"), walls = region("walls");
    if (smallbox < 0 || walls < 0) return skipped("the scene has no regions 'smallbox' and 'walls'");
    std::vector<Estimate> cells;
    std::string statistic;
    for (double n : {m.paperSweep.front(), m.paperSweep.back()}) {
        const RenderRun& run = d.render(paperMember(n));
        const std::vector<char> valid = validIn({&run});
        const std::vector<char> box = andRegion(valid, run, smallbox), wall = andRegion(valid, run, walls);
        if (count(box) < kMinRegionPixels || count(wall) < kMinRegionPixels) continue;
        const Replicated ratio =
            combine({maskedVariance(run, box), maskedVariance(run, wall)},
                    [](const std::vector<double>& x) { return 0.5 * std::log(x[0] / x[1]); });
        cells.push_back(estimateOf(ratio));
        statistic += fmt("n_C=%g: %.3f; ", n, std::exp(ratio.value));
    }
    if (cells.empty()) return nothingToJudge("the regions have fewer than 16 pixels");
    Judged j;
    j.decision = decideEvery(cells, claimSpec("8b").band, alpha, nullptr);
    j.statistic = "sqrt(mean sigma) small box / walls " + statistic;
    j.why = "the paper prints 0.14-0.51 for this ratio";
    return j;
}

// The mean variance of the worst 1 % of the pixels (at least one), the paper's own measure as far as it can
// be measured: the worst pixels are chosen on the even variance batches and their variance is measured on the
// odd ones, and the other way round (averaged), since pixels chosen and measured on the same noisy batches
// would be those whose noise happens to be high. The replicates leave batch b out of the measuring half and
// keep the choice: the standard error is that of the chosen pixels' variance (a delete-one jackknife through
// the choice itself is unstable, as for any quantile).
constexpr double kWorstPixelsFraction = 0.01;
// Fewer worst pixels cannot decide: on the 64x64 ci profile (40 pixels) the log ratio's standard error was
// 0.18-0.22.
constexpr double kMinWorstPixels = 100;
Replicated worstPixelsVariance(const RenderRun& run, const std::vector<char>& valid) {
    std::vector<size_t> pixels;
    for (size_t p = 0; p < valid.size(); ++p)
        if (valid[p]) pixels.push_back(p);
    const int batches = static_cast<int>(run.batchVariance.size());
    if (pixels.empty() || batches < 4) return Replicated::exact(NAN);
    const size_t worst = std::max<size_t>(1, static_cast<size_t>(kWorstPixelsFraction * pixels.size()));
    auto halfMean = [&](size_t p, int parity, int without) {
        double sum = 0;
        int n = 0;
        for (int b = parity; b < batches; b += 2)
            if (b != without) sum += run.batchVariance[b][p], ++n;
        return sum / n;
    };
    // The worst pixels by each half (ties broken by index, so the choice is deterministic).
    std::vector<size_t> chosen[2];
    for (int parity = 0; parity < 2; ++parity) {
        std::vector<std::pair<double, size_t>> ranked;
        ranked.reserve(pixels.size());
        for (size_t p : pixels) ranked.push_back({halfMean(p, parity, -1), p});
        std::nth_element(ranked.begin(), ranked.begin() + static_cast<std::ptrdiff_t>(worst - 1),
                         ranked.end(), [](const auto& x, const auto& y) {
                             return x.first > y.first || (x.first == y.first && x.second < y.second);
                         });
        for (size_t i = 0; i < worst; ++i) chosen[parity].push_back(ranked[i].second);
    }
    // Their variance measured on the other half, averaged over both directions.
    auto measured = [&](int without) {
        double total = 0;
        for (int parity = 0; parity < 2; ++parity) {
            double sum = 0;
            for (size_t p : chosen[parity]) sum += halfMean(p, 1 - parity, without);
            total += sum / static_cast<double>(worst);
        }
        return total / 2;
    };
    Replicated result = Replicated::exact(measured(-1));
    for (int b = 0; b < batches; ++b) result.leaveOut.push_back(measured(b));
    return result;
}

// Claims 9a-9c: the time a choice of rays needs to reach an error e is its error measure's sigma over e^2,
// sigma the mean (over the measure's pixels) of the measured variance, weighted as the measure weighs the
// pixels, times the CPU time per iteration: the variance maps measure it far more precisely than one
// checkpoint's error against the reference (whose precision is that of a mean over the image's pixels).
enum class ClaimMeasure { Rms, RelativeRms, WorstPixels };
Replicated measureSigma(const RadiusRun& d, const RenderRun& run, ClaimMeasure measure) {
    const RenderRun& reference = d.converged;
    const std::vector<char> valid = validIn({&run});
    if (measure == ClaimMeasure::WorstPixels)
        return combine({cpuPerIteration(run), worstPixelsVariance(run, valid)},
                       [](const std::vector<double>& x) { return x[0] * x[1]; });
    double meanLuminance = 0;
    int seen = 0;
    for (size_t p = 0; p < valid.size(); ++p)
        if (valid[p] && reference.objectId[p] >= 0) meanLuminance += reference.mean[p], ++seen;
    meanLuminance /= std::max(1, seen);
    const double floor = kRelativeFloor * meanLuminance;
    // The relative measure weighs each pixel by 1 / max(I, floor)^2: a weighted copy of the variance batches.
    RenderRun weighted = run;
    if (measure == ClaimMeasure::RelativeRms)
        for (std::vector<float>& batch : weighted.batchVariance)
            for (size_t p = 0; p < batch.size(); ++p)
                batch[p] =
                    static_cast<float>(batch[p] / std::pow(std::max<double>(reference.mean[p], floor), 2));
    return combine({cpuPerIteration(run), maskedVariance(weighted, valid)},
                   [](const std::vector<double>& x) { return x[0] * x[1]; });
}

const char* claimMeasureName(ClaimMeasure measure) {
    return measure == ClaimMeasure::Rms           ? "RMS error"
           : measure == ClaimMeasure::RelativeRms ? "relative RMS error"
                                                  : "worst 1 % of pixels";
}

Judged claimObjectiveWins(const RadiusRun& d, const std::string& id, double alpha) {
    for (const char* name : {kObjectives[0], kObjectives[1]})
        if (!d.renders.count(name)) return skipped("the profile has no renders of the other objectives");
    struct Comparison {
        std::string faster, slower;
        ClaimMeasure measure;
    };
    std::vector<Comparison> comparisons;
    if (id == "9a") comparisons = {{"rms", kOptimalMember, ClaimMeasure::Rms}};
    if (id == "9b") comparisons = {{"relative", kOptimalMember, ClaimMeasure::RelativeRms}};
    if (id == "9c" && kWorstPixelsFraction * count(validIn({&d.render(kOptimalMember)})) < kMinWorstPixels)
        return skipped("the image is too small: its worst 1 % holds fewer than 100 pixels");
    if (id == "9c")
        comparisons = {{kOptimalMember, "rms", ClaimMeasure::WorstPixels},
                       {kOptimalMember, "relative", ClaimMeasure::WorstPixels}};
    std::vector<Estimate> cells;
    std::string statistic;
    for (const Comparison& c : comparisons) {
        const Replicated ratio = combine(
            {measureSigma(d, d.render(c.faster), c.measure), measureSigma(d, d.render(c.slower), c.measure)},
            [](const std::vector<double>& x) { return std::log(x[0] / x[1]); });
        cells.push_back(estimateOf(ratio));
        statistic += std::string(claimMeasureName(c.measure)) + ": " + c.faster + " / " + c.slower +
                     fmt(" %.3f; ", std::exp(ratio.value));
    }
    Judged j;
    j.decision = decideEvery(cells, claimSpec(id).band, alpha, nullptr);
    j.statistic = "time to target " + statistic;
    j.why = "each objective's own measure, from the measured variance and CPU time";
    return j;
}

// One sub-claim as judged on one run folder, before its texts are made.
struct JudgedClaim {
    std::string id, where;
    Judged judged;
    bool logScale = false;
};

// Every sub-claim of one run folder, in the table's order; alpha is the profile's Bonferroni level.
std::vector<JudgedClaim> judgeRun(const std::string& out, const Manifest& manifest, double alpha) {
    std::vector<RadiusRun> radii;
    std::vector<ReplicatedSums> sums;
    for (double r : manifest.radii) {
        radii.push_back(loadRadius(out, manifest, r));
        sums.push_back(remeasuredSums(radii.back()));
    }
    std::vector<JudgedClaim> claims;
    for (size_t k = 0; k < radii.size(); ++k) {
        const RadiusRun& d = radii[k];
        const std::string where = fmt("R=%g", d.radius);
        auto add = [&](const std::string& id, const Judged& judged, bool logScale) {
            claims.push_back({id, where, judged, logScale});
        };
        add("1a", claimPredictionCells(d, manifest, 0, "1a", alpha), true);
        add("1b", claimPredictionCells(d, manifest, 1, "1b", alpha), true);
        add("1c", claimPredictionLightTerm(d, manifest, alpha), true);
        add("1d", claimPredictionBlocks(d, alpha), false);
        add("2a", claimHomogeneousRegions(d, manifest, alpha), true);
        add("2b", claimMoreHomogeneous(d, alpha), true);
        add("2c", claimRoundingDeparture(d, alpha), false);
        add("3", claimSweep(d, manifest, sums[k], alpha), false);
        add("4a", claimWideOptimum(d, sums[k], manifest.paperSweep.front(), "4a", alpha), true);
        add("4b", claimWideOptimum(d, sums[k], manifest.paperSweep.back(), "4b", alpha), true);
        add("5a", claimTimeModel(d, manifest, sums[k], alpha), true);
        add("5b", claimRoundingTime(d, manifest, alpha), false);
        add("5c", claimTimeModelWorseAtSmall(d, manifest, sums[k], alpha), true);
        add("7", claimBeatsUniform(d, alpha), true);
        add("8a", claimHomogeneityGrows(d, manifest, alpha), true);
        add("8b", claimSmallBoxBelow(d, manifest, alpha), true);
        for (const char* id : {"9a", "9b", "9c"}) add(id, claimObjectiveWins(d, id, alpha), true);
    }
    claims.push_back({"6", "", claimSmallRadius(radii, sums, manifest, alpha), true});
    return claims;
}

// One sub-claim over several runs: every cell's estimates pooled (pooledMean) and decided by the one run's
// rule at the same alpha. A sub-claim that a run skipped, had nothing to judge in or judged on other cells
// keeps the first run's verdict.
Judged pooledClaim(const std::vector<const Judged*>& runs, const std::string& id, double alpha) {
    const Judged& first = *runs.front();
    bool allSkipped = true, poolable = true;
    for (const Judged* run : runs) {
        allSkipped = allSkipped && run->skipped;
        poolable = poolable && !run->skipped && !run->empty && !run->decision.cells.empty() &&
                   run->decision.cells.size() == first.decision.cells.size();
    }
    if (allSkipped) return first;
    if (!poolable) {
        Judged kept = first;
        kept.statistic = "not pooled (a run skipped it, judged nothing or other cells); the first run's: " +
                         first.statistic;
        return kept;
    }
    std::vector<Estimate> cells;
    for (size_t c = 0; c < first.decision.cells.size(); ++c) {
        std::vector<Estimate> perRun;
        for (const Judged* run : runs) perRun.push_back(run->decision.cells[c]);
        cells.push_back(pooledMean(perRun));
    }
    Judged j = first;
    j.decision = decideEvery(cells, claimSpec(id).band, alpha, nullptr);
    // The pooled estimate follows the last word, "pooled", where `report` appends the decided cell.
    std::string firstText = first.statistic;
    while (!firstText.empty() && (firstText.back() == ' ' || firstText.back() == ';')) firstText.pop_back();
    j.statistic =
        fmt("%zu runs pooled; the first run's: ", runs.size()) + firstText + "; each run's reported cell:";
    for (const Judged* run : runs)
        j.statistic += fmt(" [estimate %.4g, se %.3g]", run->decision.estimate.value,
                           run->decision.estimate.standardError);
    j.statistic += "; pooled";
    return j;
}

// The manifests of runs to pool must describe one experiment with different seeds.
void requireOneExperiment(const std::vector<std::string>& outs, const std::vector<Manifest>& manifests) {
    const Manifest& first = manifests.front();
    for (size_t k = 1; k < manifests.size(); ++k) {
        const Manifest& m = manifests[k];
        const std::string path = outs[k] + "/" + kManifest;
        if (m.profile != first.profile || m.scene != first.scene || m.radii != first.radii ||
            m.paperSweep != first.paperSweep || m.fractionalSweep != first.fractionalSweep ||
            m.eps != first.eps)
            throw InputError(path, 0,
                             "not the experiment of " + outs[0] + " (profile '" + m.profile + "' vs '" +
                                 first.profile + "', scene, radii, sweeps and eps must match)");
        for (size_t j = 0; j < k; ++j)
            if (manifests[j].seed == m.seed)
                throw InputError(path, 0,
                                 fmt("seed %u is also the seed of ", m.seed) + outs[j] +
                                     ": pooled runs must be independent");
    }
}

}  // namespace

CheckResult evaluateClaims(const std::string& out) { return evaluateClaims(std::vector<std::string>{out}); }

CheckResult evaluateClaims(const std::vector<std::string>& outs) {
    if (outs.empty()) throw std::logic_error("evaluateClaims: needs a run folder");
    std::vector<Manifest> manifests;
    for (const std::string& out : outs) manifests.push_back(loadManifest(out));
    requireOneExperiment(outs, manifests);
    CheckResult result;
    // Every sub-claim but 6 per radius, and 6 once with two radii: the count is the profile's, not the
    // data's.
    const int perRadius = static_cast<int>(claimTable().size()) - 1;
    const size_t radii = manifests.front().radii.size();
    result.subClaims = perRadius * static_cast<int>(radii) + (radii >= 2 ? 1 : 0);
    const double alpha = result.alphaPerClaim = kFamilyAlpha / result.subClaims;
    std::vector<std::vector<JudgedClaim>> runs;
    for (size_t k = 0; k < outs.size(); ++k) runs.push_back(judgeRun(outs[k], manifests[k], alpha));
    for (size_t c = 0; c < runs.front().size(); ++c) {
        const JudgedClaim& claim = runs.front()[c];
        std::vector<const Judged*> judged;
        for (const std::vector<JudgedClaim>& run : runs) judged.push_back(&run[c].judged);
        result.claims.push_back(report(claim.id, claim.where,
                                       runs.size() == 1 ? claim.judged : pooledClaim(judged, claim.id, alpha),
                                       claim.logScale));
    }
    return result;
}

int checkStatus(const CheckResult& result) {
    bool fail = false, undecided = false;
    for (const ClaimResult& c : result.claims) {
        fail = fail || c.verdict == Verdict::Fail;
        undecided = undecided || c.verdict == Verdict::Undecided;
    }
    return fail ? 1 : undecided ? 3 : 0;
}

}  // namespace bdpm::verify
