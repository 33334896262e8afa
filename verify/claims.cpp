// The seven claims of METHOD.md section 10, judged from bdpm's EXR + JSON only.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <stdexcept>

#include "ref/core/error.h"
#include "ref/optimiser/paper_formulas.h"
#include "verify/verify.h"

namespace bdpm {
namespace verify {

const std::vector<Threshold>& thresholdTable() {
    static const std::vector<Threshold> table = {
        {"family_alpha", 0.01,
         "false-alarm probability of each statistical claim; Bonferroni-divided over its tests"},
        {"homogeneity_min_rays", 3,
         "claims 2-4 judge the pixels with N_C(p) >= 3: METHOD.md section 8, rounding makes the noise "
         "deviate "
         "where N_C(p) < 3"},
        {"homogeneity_map_tolerance", 1e-3,
         "N_C_target must equal (5) recomputed from coeffs.exr; 1e-3 relative covers float storage"},
        {"homogeneity_region_spread", 1.5,
         "max/min of region means of sqrt(sigma) at the largest n_C of the sweep, pixels N_C >= 3, the min "
         "over "
         "regions where those are the majority: the paper's walls and ceiling differ by 1.03 at n_C = 50 "
         "(its "
         "small box, mostly N_C < 3, stays lower) and by 2.3 at n_C = 5 (reported here, not judged)"},
        {"homogeneity_cv_ratio", 0.7,
         "'clearly more homogeneous': the relative spread (q90 - q10)/q50 of the block-smoothed sigma map at "
         "most "
         "0.7 of the uniform baseline's"},
        {"monotone_limit_excess", 0.25,
         "fit sigma = s_inf + c/n_C; the excess c/(n_max s_inf) at the largest n_C must be below 25 %"},
        {"wide_optimum_factor", 2.0,
         "(S) gives at most 5/3 for a threefold change of N_L when its constant terms vanish; 2 leaves room "
         "for the neglected C/N_L term and rounding"},
        {"timing_relative_error", 0.25,
         "(9) against the measured T_L+T_C+T_M for n_C >= 10; the time sums come from a few iterations on "
         "a shared 2-core machine whose load changes between the timing run and the renders"},
        {"timing_min_camera_rays", 10, "the claim is for large n_C only (METHOD.md section 10.4)"},
        {"light_paths_ratio", 1.0, "N_L*(n_C) at R = 0.0015 over N_L*(n_C) at R = 0.0083 must exceed 1"},
    };
    return table;
}

double thresholdValue(const char* name) {
    for (const Threshold& t : thresholdTable())
        if (std::string(t.name) == name) return t.value;
    throw std::logic_error(std::string("no threshold ") + name);
}

namespace {

std::string fmt(const char* format, double a, double b = 0, double c = 0, double d = 0) {
    char text[512];
    std::snprintf(text, sizeof text, format, a, b, c, d);
    return text;
}

std::vector<double> toDouble(const std::vector<float>& values) { return {values.begin(), values.end()}; }

struct RadiusData {
    double radius = 0;
    std::string dir;
    ExrImage coeffs;            // the estimate the optimal map was built from
    ExrImage checkCoeffs;       // an independent estimate, for the predictions
    ChosenCoefficients chosen;  // the A, B that chose the rays (coeffs smoothed as timing.json says)
    std::vector<std::string> objects;
    TimingSums sums;  // measured twice (measuredTimeSums)
    std::vector<double> tC, tM;
    Json optimal;
    std::map<std::string, RenderRun> renders;
    // Relative standard error of a compared render's iteration time from the machine's drift: half the
    // sample standard deviation of log(wall / replicate wall) over the compared renders (each time is the
    // geometric mean of two, whose drifts differ by that log ratio). Each render is its own process on a
    // shared machine whose speed drifts by 10-20 % over a run; the within-render error of the wall time
    // misses that, and a sigma compared across renders must carry it.
    double timeScatter = 0;
};

RadiusData loadRadius(const std::string& out, double radius, const std::vector<double>& sweep) {
    RadiusData data;
    data.radius = radius;
    data.dir = radiusFolder(out, radius);
    const std::string coeffs = data.dir + "/estimate/coeffs.exr";
    data.coeffs = loadExrChecked(coeffs, {"V", "B", "C", "V_stderr", "B_stderr", "C_stderr", "object_id"});
    data.checkCoeffs = loadExrChecked(data.dir + "/estimate_check/coeffs.exr",
                                      {"V", "B", "C", "V_stderr", "B_stderr", "C_stderr"});
    data.sums = measuredTimeSums(data.dir);
    data.chosen = chosenCoefficients(data.coeffs, coeffs, data.dir + "/timing/timing.json");
    const std::string timingExr = data.dir + "/timing/timing.exr";
    const ExrImage timing = loadExrChecked(timingExr, {"t_C", "t_M"});
    data.tC = toDouble(timing.channel("t_C", timingExr));
    data.tM = toDouble(timing.channel("t_M", timingExr));
    data.optimal = loadJsonChecked(data.dir + "/optimal/optimal.json");
    for (const char* key : {"n_C", "light_paths", "light_paths_real"})
        if (!data.optimal.contains(key) || !data.optimal.at(key).isNumber())
            throw InputError(data.dir + "/optimal/optimal.json", 0, std::string("missing '") + key + "'");
    std::vector<std::string> names = {"render_optimal", "render_uniform", "render_nl_third",
                                      "render_nl_triple"};
    for (double n : sweep) {
        names.push_back("render_" + sweepName(n));
        loadJsonChecked(data.dir + "/opt_" + sweepName(n) + "/optimal.json");
    }
    std::vector<double> logRatios(names.size());
    for (size_t k = 0; k < names.size(); ++k)
        data.renders[names[k]] = loadComparedRender(data.dir, names[k], &logRatios[k]);
    data.timeScatter = 0.5 * summarise(logRatios).stddev;
    const RenderRun& first = data.renders.begin()->second;
    for (const auto& entry : data.renders)
        if (entry.second.width != data.coeffs.width || entry.second.height != data.coeffs.height)
            throw InputError(entry.second.folder + "/render.exr", 0, "size differs from coeffs.exr");
    if (data.tC.size() != first.mean.size()) throw InputError(timingExr, 0, "size differs from the renders");
    data.objects = first.objects;
    return data;
}

std::vector<char> validMask(const RenderRun& run) {
    std::vector<char> mask(run.mean.size());
    for (size_t i = 0; i < mask.size(); ++i) mask[i] = run.objectId[i] >= 0 && run.cameraPaths[i] > 0;
    return mask;
}

// A mean with its standard error.
struct Sigma {
    double value = 0;
    double stderr_ = 0;
};
// The standard errors of the measured variance come from the spread of the same mean over the variance
// batches (independent estimates: t with kBatchDof degrees of freedom). Blocks of neighbouring pixels would
// count the spatial variation inside a region as noise, and where two pixels under the light hold 90 % of
// the ceiling's variance (the uniform baseline) they would leave the error of those two pixels out.
constexpr int kBatchDof = 7;

// Mean measured variance over the masked pixels, with its batch standard error.
Sigma batchVariance(const RenderRun& run, const std::vector<char>& mask) {
    double sum = 0;
    int count = 0;
    for (size_t i = 0; i < mask.size(); ++i)
        if (mask[i]) sum += run.variance[i], ++count;
    Sigma s;
    if (count == 0) return s;
    std::vector<double> batchMeans;
    for (const std::vector<float>& batch : run.batchVariance) {
        double batchSum = 0;
        for (size_t i = 0; i < mask.size(); ++i)
            if (mask[i]) batchSum += batch[i];
        batchMeans.push_back(batchSum / count);
    }
    s.value = sum / count;
    s.stderr_ = summarise(batchMeans).stderrOfMean;
    return s;
}

// Mean sigma = mean measured variance * mean wall time over the masked pixels [Eq. (1)].
Sigma batchSigma(const RenderRun& run, const std::vector<char>& mask) {
    const Sigma variance = batchVariance(run, mask);
    Sigma s;
    s.value = variance.value * run.wallMean;
    const double relative = std::hypot(variance.value > 0 ? variance.stderr_ / variance.value : 0,
                                       run.wallMean > 0 ? run.wallStderr / run.wallMean : 0);
    s.stderr_ = s.value * relative;
    return s;
}

// A sigma to be compared with another render's: its error also carries the between-render time scatter.
Sigma acrossRenders(Sigma sigma, double scatter) {
    sigma.stderr_ = std::hypot(sigma.stderr_, scatter * sigma.value);
    return sigma;
}

// The pixels where every one of the named renders has N_C(p) >= minRays: there the noise follows (5); below 3
// rays rounding governs it (METHOD.md section 8), and the share of such pixels changes with n_C and N_L.
// A claim whose data cannot show it either way: it fails, saying why (judged() below).
struct CannotJudge : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// Throws CannotJudge when fewer than 16 pixels remain.
std::vector<char> commonMask(const RadiusData& d, const std::vector<std::string>& names, double minRays) {
    std::vector<char> mask = validMask(d.renders.at(names.front()));
    for (const std::string& name : names) {
        const RenderRun& run = d.renders.at(name);
        const std::vector<char> valid = validMask(run);
        for (size_t i = 0; i < mask.size(); ++i)
            mask[i] = mask[i] && valid[i] && run.cameraPaths[i] >= minRays;
    }
    if (std::count(mask.begin(), mask.end(), 1) < 16)
        throw CannotJudge(
            fmt("R=%g: fewer than 16 pixels have N_C(p) >= %g in every render compared", d.radius, minRays));
    return mask;
}

// Mean sigma of a render over mask, to be compared with other renders'.
Sigma meanSigma(const RadiusData& d, const std::string& name, const std::vector<char>& mask) {
    return acrossRenders(batchSigma(d.renders.at(name), mask), d.timeScatter);
}

// Block means of sigma over masked pixels (blocks with at least half their pixels masked).
std::vector<double> smoothedSigma(const RenderRun& run, const std::vector<char>& mask) {
    const int b = blockSize(run.width);
    std::vector<double> values;
    for (int by = 0; by < run.height; by += b)
        for (int bx = 0; bx < run.width; bx += b) {
            double sum = 0;
            int count = 0, total = 0;
            for (int y = by; y < std::min(run.height, by + b); ++y)
                for (int x = bx; x < std::min(run.width, bx + b); ++x) {
                    ++total;
                    const int i = y * run.width + x;
                    if (!mask[i]) continue;
                    sum += run.variance[i] * run.wallMean;
                    ++count;
                }
            if (count * 2 >= total && count > 0) values.push_back(sum / count);
        }
    return values;
}

// Relative spread (q90 - q10) / q50 of the block-smoothed sigma map: quantiles, because with moments one
// block under the light decides (the uniform baseline's coefficient of variation was 0.31 at one radius, 4.4
// at the other).
double relativeSpread(std::vector<double> values) {
    if (values.size() < 2) return 0;
    std::sort(values.begin(), values.end());
    const auto quantile = [&](double q) {
        const double at = q * static_cast<double>(values.size() - 1);
        const size_t low = static_cast<size_t>(at);
        const size_t high = std::min(values.size() - 1, low + 1);
        return values[low] + (at - static_cast<double>(low)) * (values[high] - values[low]);
    };
    const double median = quantile(0.5);
    return median > 0 ? (quantile(0.9) - quantile(0.1)) / median : 0;
}

ClaimResult claimPrediction(const std::vector<RadiusData>& radii) {
    ClaimResult c;
    c.name = "1 prediction";
    int tests = 0;
    for (const RadiusData& d : radii) tests += 2 * 2 * static_cast<int>(d.objects.size());
    const double alpha = thresholdValue("family_alpha");
    double worstExcess = -INFINITY, worstScore = 0, worstLimit = 0, worstRatio = 1, worstDof = 0;
    std::string where;
    for (const RadiusData& d : radii) {
        const ExrImage& k = d.checkCoeffs;
        const std::vector<float>&V = k.channel("V", ""), &B = k.channel("B", ""), &C = k.channel("C", "");
        const std::vector<float>&sV = k.channel("V_stderr", ""), &sB = k.channel("B_stderr", ""),
              &sC = k.channel("C_stderr", "");
        for (const char* name : {"render_optimal", "render_uniform"}) {
            const RenderRun& run = d.renders.at(name);
            const std::vector<char> valid = validMask(run);
            for (int formula = 0; formula < 2; ++formula) {
                std::vector<double> predicted(run.mean.size(), 0.0), predictedSe(run.mean.size(), 0.0);
                for (size_t i = 0; i < predicted.size(); ++i) {
                    if (!valid[i]) continue;
                    const double nl = run.lightPaths, nc = run.cameraPaths[i];
                    // [Eq. (D)] and [Eq. (4)]; the error bound adds the coefficient errors linearly.
                    predicted[i] = formula == 0 ? varianceExact(V[i], B[i], C[i], nl, nc)
                                                : varianceNoLightTerm(V[i], B[i], nl, nc);
                    predictedSe[i] = formula == 0 ? sV[i] / (nl * nc) + (1 - 1 / nl) * sB[i] / nc +
                                                        (1 - 1 / nc) * sC[i] / nl
                                                  : sV[i] / (nl * nc) + sB[i] / nc;
                }
                for (size_t region = 0; region < d.objects.size(); ++region) {
                    std::vector<char> mask(valid.size());
                    double sum = 0, squares = 0;
                    int count = 0;
                    for (size_t i = 0; i < mask.size(); ++i) {
                        mask[i] = valid[i] && static_cast<int>(run.objectId[i]) == static_cast<int>(region);
                        if (!mask[i]) continue;
                        sum += predicted[i];
                        squares += predictedSe[i] * predictedSe[i];
                        ++count;
                    }
                    if (count < 16 || sum <= 0) continue;
                    const Sigma measured = batchVariance(run, mask);
                    const double ratio = measured.value * count / sum;
                    // Relative variances of the two sides; Welch-Satterthwaite degrees of freedom with the
                    // batches' 7 and the long estimate's as infinite.
                    const double measuredPart =
                        measured.value > 0 ? std::pow(measured.stderr_ / measured.value, 2) : 0;
                    const double predictedPart = squares / (sum * sum);
                    const double se = ratio * std::sqrt(measuredPart + predictedPart);
                    const double dof =
                        measuredPart > 0 ? kBatchDof * std::pow(1 + predictedPart / measuredPart, 2) : 1e6;
                    const double limit = bonferroniT(alpha, tests, true, std::min(dof, 1e6));
                    const double score = se > 0 ? std::fabs(ratio - 1) / se : (ratio == 1 ? 0 : INFINITY);
                    if (score - limit >= worstExcess) {
                        worstExcess = score - limit;
                        worstScore = score;
                        worstLimit = limit;
                        worstRatio = ratio;
                        worstDof = dof;
                        where = fmt("R=%g ", d.radius) + name + " " + d.objects[region] +
                                (formula == 0 ? " (D)" : " (4)");
                    }
                }
            }
        }
    }
    c.statistic =
        fmt("closest to its limit: |measured/predicted - 1|/se = %.2f (ratio %.3f", worstScore, worstRatio) +
        " at " + where + fmt(", limit %.2f with %.3g dof)", worstLimit, worstDof);
    c.threshold = fmt("<= two-sided t (Welch-Satterthwaite dof), alpha 0.01 Bonferroni over %g tests",
                      static_cast<double>(tests));
    c.pass = worstExcess <= 0;
    c.why = c.pass ? "every region's measured variance agrees with (D) and (4) within the combined errors"
                   : "measured variance differs from its prediction at " + where;
    return c;
}

// Region means of sqrt(sigma) [Eq. (1)] over the pixels with N_C(p) >= minRays (regions with >= 16 of them):
// the largest over the smallest, the smallest taken over the regions where such pixels are the majority. In a
// region where most pixels have N_C(p) < 3 (the small box, and at the larger radius the ceiling), the pixels
// with N_C(p) >= 3 are the fringe of what rounding dominates, and the paper's own small box "stays below"
// (METHOD.md section 10.2): such a region may be lower than the others, never higher.
double regionSpread(const RenderRun& run, double minRays) {
    const std::vector<char> valid = validMask(run);
    double lowest = INFINITY, highest = 0;
    for (size_t region = 0; region < run.objects.size(); ++region) {
        double sum = 0;
        int count = 0, pixels = 0;
        for (size_t i = 0; i < valid.size(); ++i) {
            if (!valid[i] || static_cast<int>(run.objectId[i]) != static_cast<int>(region)) continue;
            ++pixels;
            if (run.cameraPaths[i] < minRays) continue;
            sum += std::sqrt(run.variance[i] * run.wallMean);
            ++count;
        }
        if (count < 16) continue;
        if (2 * count >= pixels) lowest = std::min(lowest, sum / count);
        highest = std::max(highest, sum / count);
    }
    // No region where the pixels with N_C(p) >= 3 are the majority: homogeneity cannot be shown.
    return std::isfinite(lowest) ? highest / lowest : INFINITY;
}

ClaimResult claimHomogeneity(const std::vector<RadiusData>& radii, const std::vector<double>& sweep) {
    ClaimResult c;
    c.name = "2 homogeneity";
    const double minRays = thresholdValue("homogeneity_min_rays");
    double worstMap = 0, worstSpread = 1, worstCvRatio = 0;
    std::string statistic;
    for (const RadiusData& d : radii) {
        const RenderRun& opt = d.renders.at("render_optimal");
        const RenderRun& uni = d.renders.at("render_uniform");
        const CameraRayMap expected =
            cameraRayMap(d.chosen.A, d.chosen.B, opt.lightPaths, d.optimal.at("n_C").number());  // [Eq. (5)]
        for (size_t i = 0; i < expected.rays.size(); ++i)
            worstMap = std::max(worstMap, std::fabs(opt.cameraPathsTarget[i] - expected.rays[i]) /
                                              std::max(1.0, expected.rays[i]));
        std::vector<char> mask = validMask(opt);
        for (size_t i = 0; i < mask.size(); ++i) mask[i] = mask[i] && opt.cameraPaths[i] >= minRays;
        // Region spread at the optimum and at the largest n_C of the sweep: the paper's regions come together
        // as n_C grows (METHOD.md section 10.2); the threshold is for the largest n_C.
        const double spreadAtOptimum = regionSpread(opt, minRays);
        const double spread = regionSpread(d.renders.at("render_" + sweepName(sweep.back())), minRays);
        // Each render over its own pixels with N_C(p) >= 3: the optimal map's mask would drop the regions
        // (small box, ceiling) where the uniform baseline is least homogeneous.
        std::vector<char> uniformMask = validMask(uni);
        for (size_t i = 0; i < uniformMask.size(); ++i)
            uniformMask[i] = uniformMask[i] && uni.cameraPaths[i] >= minRays;
        const std::vector<double> blocksOpt = smoothedSigma(opt, mask),
                                  blocksUni = smoothedSigma(uni, uniformMask);
        const double cvOpt = relativeSpread(blocksOpt);
        const double cvUni = relativeSpread(blocksUni);
        // Fewer than two blocks with enough pixels of N_C >= 3: homogeneity cannot be shown, the claim fails.
        const double cvRatio = blocksOpt.size() >= 2 && cvUni > 0 ? cvOpt / cvUni : INFINITY;
        worstSpread = std::max(worstSpread, spread);
        worstCvRatio = std::max(worstCvRatio, cvRatio);
        statistic += fmt("R=%g: region spread of sqrt(sigma) %.3f at the optimum, %.3f at n_C = ", d.radius,
                         spreadAtOptimum, spread) +
                     fmt("%g; relative spread (q90-q10)/q50 of smoothed sigma %.3f vs uniform %.3f",
                         sweep.back(), cvOpt, cvUni) +
                     fmt(" (%g blocks); ", static_cast<double>(blocksOpt.size()));
    }
    const double tol = thresholdValue("homogeneity_map_tolerance");
    c.statistic = statistic + fmt("N_C map deviation from (5) %.2g", worstMap);
    c.threshold =
        fmt("map deviation <= %g, region spread <= %g, relative-spread ratio <= %g (pixels N_C >= %g)", tol,
            thresholdValue("homogeneity_region_spread"), thresholdValue("homogeneity_cv_ratio"), minRays);
    const bool mapOk = worstMap <= tol;
    const bool spreadOk = worstSpread <= thresholdValue("homogeneity_region_spread");
    const bool cvOk = worstCvRatio <= thresholdValue("homogeneity_cv_ratio");
    c.pass = mapOk && spreadOk && cvOk;
    c.why = !mapOk      ? "the N_C(p) of render_optimal is not the map (5) of coeffs.exr"
            : !spreadOk ? "region means of sqrt(sigma) differ too much"
            : !cvOk     ? "the optimal map is not clearly more homogeneous than the uniform baseline"
                        : "sqrt(sigma) is homogeneous and more so than the uniform baseline";
    return c;
}

ClaimResult claimMonotone(const std::vector<RadiusData>& radii, const std::vector<double>& sweep) {
    ClaimResult c;
    c.name = "3 monotone";
    const int tests = static_cast<int>(radii.size() * (sweep.size() - 1));
    const double z = bonferroniT(thresholdValue("family_alpha"), tests, false, kBatchDof);
    double worstRise = -INFINITY, worstExcess = 0;
    std::string statistic;
    for (const RadiusData& d : radii) {
        std::vector<std::string> names;
        for (double n : sweep) names.push_back("render_" + sweepName(n));
        const std::vector<char> mask = commonMask(d, names, thresholdValue("homogeneity_min_rays"));
        std::vector<Sigma> s;
        for (const std::string& name : names) s.push_back(meanSigma(d, name, mask));
        statistic += fmt("R=%g (time scatter %.3f) sigma(n_C):", d.radius, d.timeScatter);
        for (size_t k = 0; k < s.size(); ++k) {
            statistic += fmt(" %.3g", s[k].value);
            if (k == 0) continue;
            const double se = std::hypot(s[k].stderr_, s[k - 1].stderr_);
            worstRise = std::max(worstRise, se > 0 ? (s[k].value - s[k - 1].value) / se : 0);
        }
        // Weighted least squares of sigma = s_inf + c/n_C.
        double w = 0, wx = 0, wy = 0, wxx = 0, wxy = 0;
        for (size_t k = 0; k < s.size(); ++k) {
            const double weight = 1 / std::max(1e-300, s[k].stderr_ * s[k].stderr_), x = 1 / sweep[k];
            w += weight;
            wx += weight * x;
            wy += weight * s[k].value;
            wxx += weight * x * x;
            wxy += weight * x * s[k].value;
        }
        const double slope = (w * wxy - wx * wy) / (w * wxx - wx * wx);
        const double limit = (wy - slope * wx) / w;
        const double excess = limit > 0 ? slope / (sweep.back() * limit) : INFINITY;
        worstExcess = std::max(worstExcess, excess);
        statistic += fmt("; fit s_inf %.3g, excess at n_max %.3f; ", limit, excess);
    }
    c.statistic = statistic + fmt("max rise/se %.2f", worstRise);
    c.threshold = fmt("rise/se <= %.2f (one-sided t, 7 dof, alpha 0.01 Bonferroni over %g), excess <= %g", z,
                      tests, thresholdValue("monotone_limit_excess"));
    const bool flat = worstExcess <= thresholdValue("monotone_limit_excess");
    c.pass = worstRise <= z && flat;
    c.why = worstRise > z ? "the measured sigma rises with n_C beyond its errors"
            : !flat       ? "the measured sigma does not approach a limit by the largest n_C"
                          : "sigma falls with n_C and flattens";
    return c;
}

ClaimResult claimWideOptimum(const std::vector<RadiusData>& radii) {
    ClaimResult c;
    c.name = "4 wide optimum";
    const int tests = static_cast<int>(2 * radii.size());
    const double z = bonferroniT(thresholdValue("family_alpha"), tests, false, kBatchDof);
    const double factor = thresholdValue("wide_optimum_factor");
    double worstRatio = 0, worstBelow = -INFINITY;
    std::string statistic;
    for (const RadiusData& d : radii) {
        const std::vector<char> mask =
            commonMask(d, {"render_optimal", "render_nl_third", "render_nl_triple"},
                       thresholdValue("homogeneity_min_rays"));
        const Sigma opt = meanSigma(d, "render_optimal", mask);
        for (const char* name : {"render_nl_third", "render_nl_triple"}) {
            const Sigma s = meanSigma(d, name, mask);
            const double ratio = s.value / opt.value;
            const double se = std::hypot(s.stderr_, opt.stderr_);
            worstRatio = std::max(worstRatio, ratio);
            worstBelow = std::max(worstBelow, se > 0 ? (opt.value - s.value) / se : 0);
            statistic += fmt("R=%g ", d.radius) + name +
                         fmt(" sigma/sigma* %.3f (time scatter %.3f); ", ratio, d.timeScatter);
        }
    }
    c.statistic = statistic + fmt("max (sigma* - sigma)/se %.2f", worstBelow);
    c.threshold = fmt("ratio <= %g and (sigma* - sigma)/se <= %.2f (one-sided t, 7 dof, Bonferroni over %g)",
                      factor, z, tests);
    c.pass = worstRatio <= factor && worstBelow <= z;
    c.why = worstRatio > factor ? "a threefold change of N_L changes sigma by more than the stated factor"
            : worstBelow > z    ? "sigma at N_L*/3 or 3 N_L* is below sigma at N_L* beyond errors"
                                : "the optimum in N_L is wide";
    return c;
}

ClaimResult claimTiming(const std::vector<RadiusData>& radii, const std::vector<double>& sweep) {
    ClaimResult c;
    c.name = "5 timing model";
    const double limit = thresholdValue("timing_relative_error");
    double worst = 0;
    bool integerBetter = true;
    std::string statistic;
    for (const RadiusData& d : radii) {
        for (double n : sweep) {
            if (n < thresholdValue("timing_min_camera_rays")) continue;
            const RenderRun& run = d.renders.at("render_" + sweepName(n));
            const double predicted = iterationTime(d.sums, run.lightPaths, n);  // [Eq. (9)]
            const double error = run.cpuMean / predicted - 1;
            worst = std::max(worst, std::fabs(error));
            statistic +=
                fmt("R=%g n_C=%g: measured %.4g s, (9) %.4g s; ", d.radius, n, run.cpuMean, predicted);
        }
        const RenderRun& small = d.renders.at("render_" + sweepName(sweep.front()));
        // [Eq. (2)] with the direct per-pixel times, once with the integer and once with the real N_C(p).
        const double integer =
            partialTimes(d.sums.tL, small.lightPaths, d.tC, d.tM, toDouble(small.cameraPaths)).total();
        const double real =
            partialTimes(d.sums.tL, small.lightPaths, d.tC, d.tM, toDouble(small.cameraPathsTarget)).total();
        // The error of one prediction of (2): the scatter of log(measured / (2) with the integer N_C(p)) over
        // the compared renders, which holds the per-pixel maps' own error besides the machine's drift. Two
        // models closer to each other than two such errors cannot be told apart.
        std::vector<double> logModelRatios;
        for (const auto& entry : d.renders) {
            const RenderRun& run = entry.second;
            logModelRatios.push_back(std::log(
                run.cpuMean /
                partialTimes(d.sums.tL, run.lightPaths, d.tC, d.tM, toDouble(run.cameraPaths)).total()));
        }
        const double predictionError = std::hypot(d.timeScatter, summarise(logModelRatios).stddev);
        const double resolution = 2 * predictionError * small.cpuMean;
        const bool decided = std::fabs(integer - real) > resolution;
        const bool better = std::fabs(small.cpuMean - integer) < std::fabs(small.cpuMean - real);
        integerBetter = integerBetter && (!decided || better);
        statistic += fmt("n_C=%g: measured %.4g s, integer N_C %.4g s, real N_C %.4g s", sweep.front(),
                         small.cpuMean, integer, real) +
                     (decided ? std::string("; ")
                              : fmt(" (undecided: they differ by less than 2 prediction errors, %.2g s); ",
                                    resolution));
    }
    c.statistic = statistic + fmt("max |relative error| %.3f", worst);
    c.threshold =
        fmt("|measured/(9) - 1| <= %g for n_C >= %g; integer model closer at the smallest n_C where "
            "the two differ by more than 2 prediction errors",
            limit, thresholdValue("timing_min_camera_rays"));
    c.pass = worst <= limit && integerBetter;
    c.why = worst > limit    ? "the measured iteration time departs from (9) by more than the stated error"
            : !integerBetter ? "the model with the integer N_C(p) is not closer than the continuous one"
                             : "(9) predicts the iteration time; rounding explains the small-n_C excess";
    return c;
}

ClaimResult claimSmallRadius(const std::vector<RadiusData>& radii, const std::vector<double>& sweep,
                             const std::string& out) {
    ClaimResult c;
    c.name = "6 small radius needs more light paths";
    c.threshold = fmt("N_L*(small R)/N_L*(large R) > %g at every n_C", thresholdValue("light_paths_ratio"));
    if (radii.size() < 2) {
        c.skipped = c.pass = true;
        c.statistic = "one radius in this profile";
        c.why = "needs both radii (default and paper profiles)";
        return c;
    }
    const RadiusData* large = &radii[0];
    const RadiusData* small = &radii[1];
    if (small->radius > large->radius) std::swap(large, small);
    double worst = INFINITY;
    for (double n : sweep) {
        auto lightPaths = [&](const RadiusData& d) {
            return loadJsonChecked(radiusFolder(out, d.radius) + "/opt_" + sweepName(n) + "/optimal.json")
                .at("light_paths_real")
                .number();
        };
        const double ratio = lightPaths(*small) / lightPaths(*large);
        worst = std::min(worst, ratio);
        c.statistic += fmt("n_C=%g: %.3g; ", n, ratio);
    }
    c.statistic += fmt("min ratio %.3f", worst);
    c.pass = worst > thresholdValue("light_paths_ratio");
    c.why = c.pass ? "the smaller radius needs more light paths"
                   : "the smaller radius does not need more light paths";
    return c;
}

// The worst region: the largest region mean of sigma, with its block standard error.
Sigma worstRegion(const RenderRun& run, const std::vector<char>& valid, std::string& region) {
    Sigma worst;
    for (size_t r = 0; r < run.objects.size(); ++r) {
        std::vector<char> mask(valid.size());
        int count = 0;
        for (size_t i = 0; i < mask.size(); ++i) {
            mask[i] = valid[i] && static_cast<int>(run.objectId[i]) == static_cast<int>(r);
            count += mask[i];
        }
        if (count < 16) continue;
        const Sigma sigma = batchSigma(run, mask);
        if (sigma.value > worst.value) {
            worst = sigma;
            region = run.objects[r];
        }
    }
    return worst;
}

ClaimResult claimBeatsUniform(const std::vector<RadiusData>& radii) {
    ClaimResult c;
    c.name = "7 optimal beats uniform";
    const double z =
        bonferroniT(thresholdValue("family_alpha"), static_cast<int>(radii.size()), false, kBatchDof);
    double worstScore = INFINITY;
    for (const RadiusData& d : radii) {
        const RenderRun& opt = d.renders.at("render_optimal");
        const RenderRun& uni = d.renders.at("render_uniform");
        std::vector<char> mask = validMask(opt);
        const std::vector<char> uniMask = validMask(uni);
        for (size_t i = 0; i < mask.size(); ++i) mask[i] = mask[i] && uniMask[i];
        std::string regionOpt, regionUni;
        const Sigma worstOpt = acrossRenders(worstRegion(opt, mask, regionOpt), d.timeScatter);
        const Sigma worstUni = acrossRenders(worstRegion(uni, mask, regionUni), d.timeScatter);
        const double se = std::hypot(worstOpt.stderr_, worstUni.stderr_);
        const double score = se > 0 ? (worstUni.value - worstOpt.value) / se : 0;
        worstScore = std::min(worstScore, score);
        c.statistic += fmt("R=%g: worst region sigma uniform %.3g (", d.radius, worstUni.value) + regionUni +
                       fmt(") / optimal %.3g (", worstOpt.value) + regionOpt +
                       fmt(") = %.3f, (uniform - optimal)/se %.2f; ", worstUni.value / worstOpt.value, score);
    }
    c.threshold =
        fmt("(uniform - optimal)/se > %.2f (one-sided t, 7 dof, alpha 0.01 Bonferroni over %g radii)", z,
            double(radii.size()));
    c.pass = worstScore > z;
    c.why =
        c.pass
            ? "the optimal rays give lower worst-region noise in the same time"
            : "the uniform baseline's worst-region noise is not higher than the optimal rays' beyond errors";
    return c;
}

// The claim, or a failed one that says why it cannot be judged.
template <class Claim>
ClaimResult judged(const char* name, Claim&& claim) {
    try {
        return claim();
    } catch (const CannotJudge& error) {
        ClaimResult c;
        c.name = name;
        c.statistic = error.what();
        c.threshold = "enough pixels to judge";
        c.why = std::string("cannot be judged: ") + error.what();
        c.pass = false;
        return c;
    }
}

}  // namespace

std::vector<ClaimResult> evaluateClaims(const std::string& out) {
    const std::string manifestPath = out + "/profile.json";
    const Json manifest = loadJsonChecked(manifestPath);
    std::vector<double> radiiList, sweep;
    try {
        for (const Json& r : manifest.at("radii").items()) radiiList.push_back(r.number());
        for (const Json& n : manifest.at("sweep").items()) sweep.push_back(n.number());
    } catch (const std::runtime_error& e) {
        throw InputError(manifestPath, 0, e.what());
    }
    if (radiiList.empty() || sweep.size() < 2) throw InputError(manifestPath, 0, "needs radii and a sweep");
    std::vector<RadiusData> radii;
    for (double r : radiiList) radii.push_back(loadRadius(out, r, sweep));
    return {claimPrediction(radii),
            claimHomogeneity(radii, sweep),
            judged("3 monotone", [&] { return claimMonotone(radii, sweep); }),
            judged("4 wide optimum", [&] { return claimWideOptimum(radii); }),
            claimTiming(radii, sweep),
            claimSmallRadius(radii, sweep, out),
            claimBeatsUniform(radii)};
}

}  // namespace verify
}  // namespace bdpm
