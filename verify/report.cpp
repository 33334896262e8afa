#include "verify/report.h"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "ref/io/exr_io.h"
#include "ref/io/json.h"
#include "ref/io/png_writer.h"
#include "ref/io/run_schema.h"
#include "ref/optimiser/paper_formulas.h"
#include "verify/claim_table.h"
#include "verify/claims.h"
#include "verify/error_curves.h"
#include "verify/html_plot.h"
#include "verify/layout.h"
#include "verify/run_folder.h"
#include "verify/text_format.h"

namespace bdpm::verify {
namespace {

const char* kColours[] = {"#1b9e77", "#d95f02", "#7570b3", "#e7298a",
                          "#66a61e", "#e6ab02", "#a6761d", "#666666"};
// Maps are shown at least 320 pixels wide whatever the profile's resolution.
constexpr int kShownWidth = 320;

std::string caption(const std::string& whatToSee) {
    return "<p class=\"see\"><b>What to see:</b> " + escapeHtml(whatToSee) + "</p>";
}

// The value below which a fraction q of the finite values lie.
double quantile(std::vector<float> values, double q) {
    values.erase(std::remove_if(values.begin(), values.end(), [](float v) { return !std::isfinite(v); }),
                 values.end());
    if (values.empty()) return 1;
    std::sort(values.begin(), values.end());
    return values[static_cast<size_t>(q * (values.size() - 1))];
}

// sqrt(sigma(p)) = sqrt(measured variance x CPU seconds per iteration) [Eq. (1)], NaN where nothing is seen.
std::vector<float> sqrtSigmaMap(const RenderRun& run) {
    const double tau = cpuPerIteration(run).value;
    std::vector<float> map(run.mean.size(), NAN);
    for (size_t p = 0; p < map.size(); ++p)
        if (run.valid(p)) map[p] = static_cast<float>(std::sqrt(run.variance(p) * tau));
    return map;
}

class Report {
public:
    explicit Report(std::string out) : out_(std::move(out)) {
        mkdir((out_ + "/report_images").c_str(), 0755);
    }

    std::string falseColourImage(const std::vector<float>& values, int width, int height, double lower,
                                 double upper, const std::string& text) {
        const std::string scratch = out_ + "/report_images/scratch.png";
        return htmlImage(pngBytes(width, height, 3, falseColour(values, lower, upper), scratch), kShownWidth,
                         text);
    }
    std::string grayImage(const std::vector<float>& luminance, int width, int height,
                          const std::string& text) {
        const std::string scratch = out_ + "/report_images/scratch.png";
        return htmlImage(pngBytes(width, height, 1, toneMapPreview(luminance), scratch), kShownWidth, text);
    }
    std::string colourBar(double lower, double upper) {
        std::vector<float> ramp(256 * 12);
        for (int y = 0; y < 12; ++y)
            for (int x = 0; x < 256; ++x) ramp[y * 256 + x] = float(lower + (upper - lower) * x / 255.0);
        return falseColourImage(ramp, 256, 12, lower, upper,
                                fmt("colour scale: %.3g (left) to %.3g (right)", lower, upper));
    }

private:
    std::string out_;
};

std::string claimsSection(const CheckResult& result) {
    std::string html =
        fmt("<h2>Verdicts</h2><p>%d sub-claims; the whole check's false-alarm rate is %g, so each "
            "FAIL is declared at %.2g (Bonferroni). PASS needs the 90 %% interval inside the band, FAIL "
            "the Bonferroni interval outside it; anything else is UNDECIDED.</p>",
            result.subClaims, kFamilyAlpha, result.alphaPerClaim);
    html +=
        "<table><tr><th>claim</th><th>where</th><th>verdict</th><th>statistic</th><th>band</th><th>power</th>"
        "<th>why</th></tr>";
    for (const ClaimResult& c : result.claims) {
        const std::string verdict = verdictName(c.verdict);
        html += "<tr><td>" + escapeHtml(c.id + " " + c.title) + "</td><td>" + escapeHtml(c.where) +
                "</td><td class=\"" + verdict + "\">" + verdict + "</td><td>" + escapeHtml(c.statistic) +
                "</td><td>" + escapeHtml(c.band) + "</td><td>" + escapeHtml(c.power) + "</td><td>" +
                escapeHtml(c.why) + "</td></tr>";
    }
    html +=
        "</table><h3>The declared "
        "table</h3><table><tr><th>claim</th><th>statistic</th><th>domain</th><th>band</th>"
        "<th>reason</th></tr>";
    for (const ClaimSpec& spec : claimTable())
        html += "<tr><td>" + escapeHtml(std::string(spec.id) + " " + spec.title) + "</td><td>" +
                escapeHtml(spec.statistic) + "</td><td>" + escapeHtml(spec.domain) + "</td><td>" +
                escapeHtml(spec.bandText) + "</td><td>" + escapeHtml(spec.reason) + "</td></tr>";
    return html + "</table>";
}

// The paper's printed region means of sqrt(sigma) (Tables 6-7), as ratios to the walls.
struct PaperRegions {
    double radius, meanRays, walls, ceiling, smallbox;
};
const PaperRegions kPaperRegions[] = {{0.0083, 5, 1.6, 0.7, 0.22},
                                      {0.0083, 50, 1.45, 1.5, 0.6},
                                      {0.0015, 5, 1.8, 0.9, 0.3},
                                      {0.0015, 50, 1.47, 1.46, 0.75}};

std::string radiusSection(Report& report, const std::string& out, const Manifest& m, const RadiusRun& d,
                          Json& errorJson) {
    const RenderRun& opt = d.render(kOptimalMember);
    const int w = opt.width, h = opt.height;
    const ReplicatedSums sums = remeasuredSums(d);
    std::string html = fmt("<h2>Radius %g of the scene size</h2>", d.radius);
    html +=
        fmt("<p>The paper's optimum: N_L* = %g, n_C = %g (mean after rounding %.3g), predicted sigma %.3g, "
            "sigma_inf "
            "%.3g (CPU seconds x radiance^2).</p>",
            opt.lightPaths, d.optimal.at("n_C").number(), d.optimal.at("mean_N_C_paper_rounding").number(),
            d.optimal.at("sigma_predicted").number(), d.optimal.at("sigma_inf").number());

    // The image and the camera rays (5) chose.
    html += report.grayImage(d.converged.mean, w, h, "the converged BDPM image (the noise reference)");
    const double raysUpper = std::max(1.0, quantile(opt.cameraPathsTarget, 0.99));
    html += report.falseColourImage(opt.cameraPathsTarget, w, h, 0, raysUpper,
                                    fmt("N_C(p) of (5), 0 to %.3g (the 99th percentile)", raysUpper));
    html += report.colourBar(0, raysUpper);
    html += caption(
        "more camera rays where the noise per ray is high (the walls and the floor), fewer on the ceiling "
        "and the small box, where the paper's rounding then gives most pixels a single ray.");

    // Figure 3: (4) against the measurement, on one scale.
    std::vector<float> predicted(w * h, NAN);
    const std::vector<float> measuredMap = sqrtSigmaMap(opt);
    const double tau = cpuPerIteration(opt).value;
    const auto& k = d.checkCoeffs.channels;
    for (int p = 0; p < w * h; ++p)
        if (opt.valid(p))
            predicted[p] =
                float(std::sqrt(std::max(0.0, varianceNoLightTerm(k.at("V")[p], k.at("B")[p], opt.lightPaths,
                                                                  opt.cameraPaths[p])) *
                                tau));  // [Eq. (4)]
    const double upper = quantile(measuredMap, 0.99);
    html += "<h3>The prediction (4) against the measurement (the paper's Figure 3)</h3>";
    html +=
        report.falseColourImage(predicted, w, h, 0, upper, "predicted sqrt(sigma): (4) with the N_C(p) used");
    html += report.falseColourImage(measuredMap, w, h, 0, upper, "measured sqrt(sigma)");
    html += report.colourBar(0, upper);
    html += caption(
        "the two maps should look alike pixel by pixel (claim 1d); the measured one is noisier, because "
        "each pixel's variance is itself estimated from a few hundred iterations.");

    // Tables 6-7: sqrt(sigma) for N_L*/3, N_L*, 3 N_L* at the two ends of the sweep.
    html +=
        "<h3>sqrt(sigma) at N_L*/3, N_L*, 3 N_L* and n_C = 5, 50 (the paper's Tables "
        "6-7)</h3><table><tr><th></th>";
    const std::vector<double> ends = {m.paperSweep.front(), m.paperSweep.back()};
    std::vector<float> all;
    for (double n : ends)
        for (const std::string& name :
             {lightPathVariant(n, false), paperMember(n), lightPathVariant(n, true)}) {
            const std::vector<float> map = sqrtSigmaMap(d.render(name));
            all.insert(all.end(), map.begin(), map.end());
        }
    const double gridUpper = quantile(all, 0.99);
    for (double n : ends) html += fmt("<th>n_C = %g</th>", n);
    html += "</tr>";
    for (int row = 0; row < 3; ++row) {
        html += std::string("<tr><td>") + (row == 0 ? "N_L*/3" : row == 1 ? "N_L*" : "3 N_L*") + "</td>";
        for (double n : ends) {
            const std::string name = row == 0   ? lightPathVariant(n, false)
                                     : row == 1 ? paperMember(n)
                                                : lightPathVariant(n, true);
            const RenderRun& run = d.render(name);
            html += "<td>" +
                    report.falseColourImage(sqrtSigmaMap(run), w, h, 0, gridUpper,
                                            fmt("N_L = %g", run.lightPaths)) +
                    "</td>";
        }
        html += "</tr>";
    }
    html += "</table>" + report.colourBar(0, gridUpper);
    html += caption(
        "the rows differ little (the optimum in N_L is wide, claim 4); at n_C = 50 the regions are closer "
        "to each other than at n_C = 5, where rounding distorts the ceiling and the small box (claim 8).");

    // Region pattern against the paper's printed values.
    html +=
        "<h3>Region means of sqrt(sigma) relative to the walls, with the paper's</h3><table><tr><th>n_C</th>";
    for (const std::string& name : d.objects) html += "<th>" + escapeHtml(name) + "</th>";
    html += "<th>paper: ceiling</th><th>paper: small box</th></tr>";
    const auto walls = std::find(d.objects.begin(), d.objects.end(), "walls");
    for (double n : ends) {
        const RenderRun& run = d.render(paperMember(n));
        std::vector<double> regionMean(d.objects.size(), NAN);
        std::vector<char> valid(run.mean.size());
        for (size_t p = 0; p < valid.size(); ++p) valid[p] = run.valid(p);
        for (size_t r = 0; r < d.objects.size(); ++r) {
            std::vector<char> mask(valid);
            int count = 0;
            for (size_t p = 0; p < mask.size(); ++p)
                count += (mask[p] = mask[p] && int(run.objectId[p]) == int(r));
            if (count >= 16) regionMean[r] = std::sqrt(maskedVariance(run, mask).value);
        }
        const double wallMean = walls == d.objects.end() ? NAN : regionMean[walls - d.objects.begin()];
        html += fmt("<tr><td>%g</td>", n);
        for (double v : regionMean) html += fmt("<td>%.3f</td>", v / wallMean);
        const PaperRegions* paper = nullptr;
        for (const PaperRegions& row : kPaperRegions)
            if (std::fabs(row.radius - d.radius) < 1e-9 && row.meanRays == n) paper = &row;
        html += paper ? fmt("<td>%.3f</td><td>%.3f</td>", paper->ceiling / paper->walls,
                            paper->smallbox / paper->walls)
                      : std::string("<td>-</td><td>-</td>");
        html += "</tr>";
    }
    html +=
        "</table>" + caption(
                         "the paper's units are its own, so only ratios carry over: the small box below the "
                         "walls at both n_C (claim 8b), the ceiling closer to the walls at n_C = 50.");

    // sigma against n_C: the fractional sweep with (S), the paper sweep beside it.
    PlotSeries fractional{"measured, fractional allocation", kColours[1], {}, {}, {},
                          PlotSeries::Style::Points};
    PlotSeries paper{"measured, paper rounding", kColours[2], {}, {}, {}, PlotSeries::Style::Points};
    PlotSeries model{"(S') at N_L*(n_C): (S) with the fixed cost, re-measured time sums",
                     kColours[0],
                     {},
                     {},
                     {},
                     PlotSeries::Style::Line};
    for (double n : m.fractionalSweep) {
        const RenderRun& run = d.render(fractionalMember(n));
        std::vector<char> valid(run.mean.size());
        for (size_t p = 0; p < valid.size(); ++p) valid[p] = run.valid(p);
        const Replicated s = combine({maskedVariance(run, valid), cpuPerIteration(run)},
                                     [](const std::vector<double>& x) { return x[0] * x[1]; });
        fractional.x.push_back(n), fractional.y.push_back(s.value),
            fractional.yError.push_back(s.standardError());
    }
    for (double n : m.paperSweep) {
        const RenderRun& run = d.render(paperMember(n));
        std::vector<char> valid(run.mean.size());
        for (size_t p = 0; p < valid.size(); ++p) valid[p] = run.valid(p);
        const Replicated s = combine({maskedVariance(run, valid), cpuPerIteration(run)},
                                     [](const std::vector<double>& x) { return x[0] * x[1]; });
        paper.x.push_back(n), paper.y.push_back(s.value), paper.yError.push_back(s.standardError());
    }
    for (double n = m.fractionalSweep.front(); n <= m.paperSweep.back() * 1.001; n *= 1.15) {
        model.x.push_back(n);
        model.y.push_back(sigmaOfRays(
            sums.at(-1, n), std::max(1.0, std::round(optimalLightPaths(d.chosenSums, n))), n));  // [Eq. (S')]
    }
    html += "<h3>The noise against the number of rays</h3>";
    html += svgPlot("mean sigma against n_C (each at N_L*(n_C))", "n_C", "mean sigma, CPU s x radiance^2",
                    {fractional, paper, model}, true);
    html += caption(
        "the measured points follow (S): sigma falls with n_C and flattens towards sigma_inf (claim 3). "
        "Paper rounding lies above the curve at small n_C, where it gives pixels more rays than (5) asked.");
    std::vector<PlotSeries> nlSeries;
    int colour = 0;
    for (double n : ends) {
        PlotSeries points{fmt("measured, n_C = %g", n), kColours[colour + 1], {}, {}, {},
                          PlotSeries::Style::Points};
        PlotSeries curve{fmt("(S'), n_C = %g", n), kColours[colour + 1], {}, {}, {}, PlotSeries::Style::Line};
        for (const std::string& name :
             {lightPathVariant(n, false), paperMember(n), lightPathVariant(n, true)}) {
            const RenderRun& run = d.render(name);
            std::vector<char> valid(run.mean.size());
            for (size_t p = 0; p < valid.size(); ++p) valid[p] = run.valid(p);
            const Replicated s = combine({maskedVariance(run, valid), cpuPerIteration(run)},
                                         [](const std::vector<double>& x) { return x[0] * x[1]; });
            points.x.push_back(run.lightPaths), points.y.push_back(s.value),
                points.yError.push_back(s.standardError());
        }
        const double centre = d.render(paperMember(n)).lightPaths;
        for (double f = 0.25; f <= 4.01; f *= 1.1)
            curve.x.push_back(centre * f),
                curve.y.push_back(sigmaOfRays(sums.at(-1, n), centre * f, n));  // [Eq. (S')]
        nlSeries.push_back(points), nlSeries.push_back(curve);
        colour += 2;
    }
    html += svgPlot("mean sigma against N_L", "N_L", "mean sigma, CPU s x radiance^2", nlSeries, true);
    html += caption(
        "a threefold change of N_L changes sigma little, as (S) predicts: the optimum is wide (claim 4). "
        "The curves are (S) over all pixels, the points the measured mean over all pixels.");
    PlotSeries timePoints{"measured CPU time per iteration", kColours[1], {}, {}, {},
                          PlotSeries::Style::Points};
    PlotSeries identity{"measured = (9')", "#888888", {}, {}, {}, PlotSeries::Style::Line};
    // The paper's sweep and the smallest n_C rendered with the paper's rounding, which claim 5c judges.
    std::vector<double> timed = m.paperSweep;
    timed.insert(timed.begin(), m.fractionalSweep.front());
    for (double n : timed) {
        const RenderRun& run = d.render(paperMember(n));
        const Replicated t = cpuPerIteration(run);
        const double model9 = iterationTime(sums.at(-1, n), run.lightPaths, n);  // [Eq. (9')]
        timePoints.x.push_back(model9), timePoints.y.push_back(t.value),
            timePoints.yError.push_back(t.standardError());
        identity.x.push_back(model9), identity.y.push_back(model9);
    }
    html += svgPlot("measured iteration time against (9')", "(9') = (9) + tau_0, CPU s", "measured, CPU s",
                    {timePoints, identity}, true);
    html += caption(
        "the points lie near the line for n_C >= 10 (claim 5a); those of n_C = 5 and, further, of the "
        "smallest n_C (the paper's rounding of the map for 0.5) lie above it, by what rounding adds (claims "
        "5b, 5c).");

    // Speed against error, measured at each checkpoint against the converged image.
    html += "<h3>Speed against error, measured</h3>";
    const ReferenceImage reference = convergedReference(d.converged);
    double meanLuminance = 0;
    int count = 0;
    for (size_t p = 0; p < reference.mean.size(); ++p)
        if (reference.objectId[p] >= 0) meanLuminance += reference.mean[p], ++count;
    meanLuminance /= std::max(1, count);
    Json radiusJson = Json::object();
    // Plotted: the paper's rays, the two baselines and the rays of the other objectives (paper rounding); the
    // table adds fractional allocation and the exact variant, where the set has them.
    std::vector<std::string> plotted = {kOptimalMember, kUniformMember, kDefaultMember};
    std::vector<std::string> tabled = {kOptimalMember, fractionalOf(kOptimalMember), kExactMember};
    for (const char* objective : kObjectives) {
        plotted.push_back(objective);
        tabled.insert(tabled.end(), {objective, fractionalOf(objective)});
    }
    tabled.insert(tabled.end(), {kUniformMember, kDefaultMember});
    const auto present = [&](std::vector<std::string> names) {
        names.erase(std::remove_if(names.begin(), names.end(),
                                   [&](const std::string& n) { return !d.renders.count(n); }),
                    names.end());
        return names;
    };
    plotted = present(plotted), tabled = present(tabled);
    const std::vector<ErrorMeasure> measures = {ErrorMeasure::Rms, ErrorMeasure::RelativeRms,
                                                ErrorMeasure::WorstRegion};
    std::map<std::string, std::vector<ErrorCurve>> curves;  // per member, per measure
    std::vector<double> targets;
    for (ErrorMeasure measure : measures) {
        const double target =
            measure == ErrorMeasure::RelativeRms ? kErrorTarget : kErrorTarget * meanLuminance;
        targets.push_back(target);
        Json measureJson = Json::object();
        measureJson["target"] = target;
        std::vector<PlotSeries> series;
        for (size_t c = 0; c < tabled.size(); ++c) {
            const ErrorCurve curve = errorCurve(d.render(tabled[c]), reference, measure, target);
            curves[tabled[c]].push_back(curve);
            Json points = Json::array();
            for (const ErrorPoint& point : curve.points) {
                Json entry = Json::object();
                entry["iterations"] = point.iterations;
                entry["cpu_seconds"] = point.cpuSeconds;
                entry["error"] = point.error;
                entry["error_stderr"] = point.errorStderr;
                points.push(entry);
            }
            Json entry = Json::object();
            entry["points"] = points;
            entry["sigma"] = curve.sigma;
            entry["time_to_target"] = curve.timeToTarget;
            entry["time_to_target_stderr"] = curve.timeToTargetStderr;
            entry["reached"] = curve.reached;
            measureJson[tabled[c]] = entry;
            const auto shown = std::find(plotted.begin(), plotted.end(), tabled[c]);
            if (shown == plotted.end()) continue;
            const std::string seriesColour = kColours[(shown - plotted.begin()) % 8];
            PlotSeries measured{tabled[c] + " (measured)", seriesColour, {}, {}, {},
                                PlotSeries::Style::Points};
            PlotSeries extrapolated{tabled[c] + ": sqrt(sigma/t) beyond the last checkpoint (extrapolated)",
                                    seriesColour,
                                    {},
                                    {},
                                    {},
                                    PlotSeries::Style::DashedLine};
            for (const ErrorPoint& point : curve.points)
                measured.x.push_back(point.cpuSeconds), measured.y.push_back(point.error),
                    measured.yError.push_back(point.errorStderr);
            if (!curve.points.empty() && !curve.reached &&
                curve.timeToTarget > curve.points.back().cpuSeconds)
                for (double t = curve.points.back().cpuSeconds; t <= curve.timeToTarget * 1.01; t *= 1.2)
                    extrapolated.x.push_back(t), extrapolated.y.push_back(std::sqrt(curve.sigma / t));
            series.push_back(measured);
            if (!extrapolated.x.empty()) series.push_back(extrapolated);
        }
        PlotSeries targetLine{"target", "#bbbbbb", {}, {}, {}, PlotSeries::Style::Line};
        double tMin = INFINITY, tMax = 0;
        for (const PlotSeries& series_ : series)
            for (double x : series_.x) tMin = std::min(tMin, x), tMax = std::max(tMax, x);
        targetLine.x = {tMin, tMax}, targetLine.y = {target, target};
        series.push_back(targetLine);
        html += svgPlot(std::string(errorMeasureName(measure)) + " against CPU time", "CPU seconds",
                        errorMeasureName(measure), series, true);
        radiusJson[errorMeasureName(measure)] = measureJson;
    }
    html += caption(
        "lower is better; each point is a checkpoint of the render (after 1, 2, 4, ... iterations) with its "
        "error bar, against the converged image of the optimal rays (noise only: BDPM's bias is common to "
        "both). The errors fall as 1/sqrt(time); dashed lines extrapolate that law to the target where a "
        "render stopped before reaching it. The paper's rays are made for the worst pixel, so they should "
        "win on the worst region; the rms rays on the RMS error, the relative rays on the relative error "
        "(claims 9a-9c).");
    // The time each choice needs to reach each target, and its ratios to the paper's rays and to the default.
    auto ratio = [&](const ErrorCurve& a, const ErrorCurve& b) {
        const double r = a.timeToTarget / b.timeToTarget;
        const double se =
            r * std::hypot(a.timeToTargetStderr / a.timeToTarget, b.timeToTargetStderr / b.timeToTarget);
        return fmt("%.2f &plusmn; %.2f", r, se);
    };
    std::string table = "<table><tr><th>rays</th>";
    for (size_t j = 0; j < measures.size(); ++j)
        table += std::string("<th>") + errorMeasureName(measures[j]) +
                 fmt(" (target %.3g): CPU s", targets[j]) + "</th><th>/ optimal</th><th>/ default</th>";
    table += "</tr>";
    for (const std::string& name : tabled) {
        table += "<tr><td>" + escapeHtml(name) + "</td>";
        for (size_t j = 0; j < measures.size(); ++j) {
            const ErrorCurve& curve = curves[name][j];
            table += fmt("<td>%.3g &plusmn; %.2g%s</td>", curve.timeToTarget, curve.timeToTargetStderr,
                         curve.reached ? "" : " (extrapolated)");
            table +=
                "<td>" + ratio(curve, curves[kOptimalMember][j]) + "</td><td>" +
                (curves.count(kDefaultMember) ? ratio(curve, curves[kDefaultMember][j]) : std::string("-")) +
                "</td>";
        }
        table += "</tr>";
    }
    html +=
        table + "</table>" +
        caption(
            "the time to reach each target: measured where a checkpoint got there, else extrapolated from "
            "the last checkpoint by the 1/time law (labelled). Ratios below 1 are faster than the paper's "
            "rays "
            "(or the default of one camera path per pixel).");
    errorJson[fmt("R%.4f", d.radius)] = radiusJson;
    (void)out;
    return html;
}

}  // namespace

void writeReport(const std::vector<std::string>& outs) {
    const std::string& out = outs.at(0);
    const Manifest manifest = loadManifest(out);
    const CheckResult result = evaluateClaims(outs);
    std::string pooled;
    for (size_t k = 1; k < outs.size(); ++k)
        pooled += fmt("%s%u", k == 1 ? "" : ", ", loadManifest(outs[k]).seed);
    Report report(out);
    std::string html =
        "<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>bdpm-verify report</title><style>"
        "body{font-family:sans-serif;max-width:1200px;margin:auto;line-height:1.4}figure{display:inline-"
        "block;"
        "margin:6px;vertical-align:top}table{border-collapse:collapse;margin:8px 0}td,th{border:1px solid "
        "#aaa;"
        "padding:3px "
        "6px;vertical-align:top;font-size:13px}.PASS{color:#070;font-weight:bold}.FAIL{color:#b00;"
        "font-weight:bold}.UNDECIDED{color:#a60;font-weight:bold}.SKIP{color:#777}.see{background:#f4f4f4;"
        "padding:6px}</style></head><body><h1>Optimal number of rays in bidirectional photon mapping: "
        "verification report</h1><p>Profile <b>" +
        escapeHtml(manifest.profile) + "</b>, scene " + escapeHtml(manifest.scene) +
        fmt(", seed %u. ", manifest.seed) +
        (pooled.empty() ? std::string()
                        : "The verdicts pool this run with the runs of seed " + pooled +
                              " (the second look, paper_notes.md 5.2: at most 0.01 false alarms per look); "
                              "the maps and curves are this run's. ") +
        "Every number is read from the EXR and JSON files that <code>bdpm</code> wrote; the formulas are "
        "those of "
        "Ershov &amp; Voloboy (GraphiCon 2021) as paper_notes.md in the repository restores them. sigma(p) = "
        "D(p) "
        "tau [Eq. (1)] is the variance reached in a fixed time (lower is better); tau is the CPU time of an "
        "iteration, measured with every compared render interleaved in one process.</p>";
    html += claimsSection(result);
    Json errorJson = Json::object();
    for (double radius : manifest.radii)
        html += radiusSection(report, out, manifest, loadRadius(out, manifest, radius), errorJson);
    html += "</body></html>\n";
    writeFileAtomic(out + "/error_vs_time.json", errorJson.dump() + "\n");
    writeFileAtomic(out + "/report.html", html);
}

}  // namespace bdpm::verify
