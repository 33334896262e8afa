// `bdpm-verify report`: OUT/report.html (images as base64 PNG, plots as inline SVG) and
// OUT/error_vs_time.json.
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <sstream>

#include "ref/core/error.h"
#include "ref/io/png_writer.h"
#include "ref/optimiser/paper_formulas.h"
#include "verify/verify.h"

namespace bdpm {
namespace verify {
namespace {

std::string fmt(const char* format, double a, double b = 0, double c = 0) {
    char text[256];
    std::snprintf(text, sizeof text, format, a, b, c);
    return text;
}

std::string escape(const std::string& text) {
    std::string out;
    for (char ch : text) {
        if (ch == '<')
            out += "&lt;";
        else if (ch == '>')
            out += "&gt;";
        else if (ch == '&')
            out += "&amp;";
        else
            out += ch;
    }
    return out;
}

std::string base64(const std::string& bytes) {
    static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    size_t i = 0;
    for (; i + 2 < bytes.size(); i += 3) {
        const unsigned v = (uint8_t(bytes[i]) << 16) | (uint8_t(bytes[i + 1]) << 8) | uint8_t(bytes[i + 2]);
        for (int s = 18; s >= 0; s -= 6) out += table[(v >> s) & 63];
    }
    if (i < bytes.size()) {
        unsigned v = uint8_t(bytes[i]) << 16;
        if (i + 1 < bytes.size()) v |= uint8_t(bytes[i + 1]) << 8;
        out += table[(v >> 18) & 63];
        out += table[(v >> 12) & 63];
        out += (i + 1 < bytes.size()) ? table[(v >> 6) & 63] : '=';
        out += '=';
    }
    return out;
}

// Writes OUT/report_images/NAME.png and returns an <img> tag with the same bytes embedded.
std::string image(const std::string& out, const std::string& name, int width, int height, int channels,
                  const std::vector<uint8_t>& pixels, const std::string& caption) {
    mkdir((out + "/report_images").c_str(), 0755);
    const std::string path = out + "/report_images/" + name + ".png";
    writePng(path, width, height, channels, pixels);
    std::ifstream in(path, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const int shown = std::max(192, std::min(384, width * 3));
    return "<figure><img alt=\"" + escape(caption) + "\" width=\"" + std::to_string(shown) +
           "\" style=\"image-rendering:pixelated\" src=\"data:image/png;base64," + base64(bytes) +
           "\"><figcaption>" + escape(caption) + "</figcaption></figure>";
}

std::string colourBar(const std::string& out, const std::string& name, double lower, double upper) {
    std::vector<float> ramp(256 * 12);
    for (int y = 0; y < 12; ++y)
        for (int x = 0; x < 256; ++x) ramp[y * 256 + x] = float(lower + (upper - lower) * x / 255.0);
    return image(out, name, 256, 12, 3, falseColour(ramp, lower, upper),
                 fmt("colour bar: %.3g (left) to %.3g (right)", lower, upper));
}

struct Series {
    std::string label;
    std::string colour;
    std::vector<double> x, y;
    bool line = true;
};

// A log-log (or linear) plot as inline SVG.
std::string plot(const std::string& title, const std::string& xLabel, const std::string& yLabel,
                 const std::vector<Series>& series, bool logScale) {
    double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
    auto tx = [&](double v) { return logScale ? std::log10(v) : v; };
    for (const Series& s : series)
        for (size_t i = 0; i < s.x.size(); ++i) {
            if (!(s.x[i] > 0 && s.y[i] > 0) || !std::isfinite(s.y[i])) continue;
            x0 = std::min(x0, tx(s.x[i]));
            x1 = std::max(x1, tx(s.x[i]));
            y0 = std::min(y0, tx(s.y[i]));
            y1 = std::max(y1, tx(s.y[i]));
        }
    if (!(x1 > x0)) x1 = x0 + 1;
    if (!(y1 > y0)) y1 = y0 + 1;
    const double padY = 0.05 * (y1 - y0);
    y0 -= padY;
    y1 += padY;
    const double W = 420, H = 260, L = 60, B = 40, T = 25;
    auto px = [&](double v) { return L + (tx(v) - x0) / (x1 - x0) * (W - L - 10); };
    auto py = [&](double v) { return H - B - (tx(v) - y0) / (y1 - y0) * (H - B - T); };
    std::ostringstream svg;
    svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\""
        << H + 16 * series.size() << "\" style=\"font:11px sans-serif\"><text x=\"" << W / 2
        << "\" y=\"14\" text-anchor=\"middle\">" << escape(title) << "</text><rect x=\"" << L << "\" y=\""
        << T << "\" width=\"" << W - L - 10 << "\" height=\"" << H - B - T
        << "\" fill=\"none\" stroke=\"#888\"/>";
    auto label = [&](double v) { return fmt("%.3g", logScale ? std::pow(10, v) : v); };
    for (int k = 0; k <= 4; ++k) {
        const double vx = x0 + (x1 - x0) * k / 4, vy = y0 + (y1 - y0) * k / 4;
        svg << "<text x=\"" << L + (W - L - 10) * k / 4 << "\" y=\"" << H - B + 14
            << "\" text-anchor=\"middle\">" << label(vx) << "</text><text x=\"" << L - 4 << "\" y=\""
            << H - B - (H - B - T) * k / 4 + 4 << "\" text-anchor=\"end\">" << label(vy) << "</text>";
    }
    svg << "<text x=\"" << W / 2 << "\" y=\"" << H - 8 << "\" text-anchor=\"middle\">" << escape(xLabel)
        << (logScale ? " (log)" : "") << "</text><text x=\"12\" y=\"" << H / 2
        << "\" transform=\"rotate(-90 12 " << H / 2 << ")\" text-anchor=\"middle\">" << escape(yLabel)
        << (logScale ? " (log)" : "") << "</text>";
    for (size_t k = 0; k < series.size(); ++k) {
        const Series& s = series[k];
        std::string points;
        for (size_t i = 0; i < s.x.size(); ++i) {
            if (!(s.x[i] > 0 && s.y[i] > 0) || !std::isfinite(s.y[i])) continue;
            points += fmt("%.1f,%.1f ", px(s.x[i]), py(s.y[i]));
            if (!s.line)
                svg << "<circle cx=\"" << px(s.x[i]) << "\" cy=\"" << py(s.y[i]) << "\" r=\"3\" fill=\""
                    << s.colour << "\"/>";
        }
        if (s.line)
            svg << "<polyline fill=\"none\" stroke-width=\"1.5\" stroke=\"" << s.colour << "\" points=\""
                << points << "\"/>";
        svg << "<text x=\"" << L << "\" y=\"" << H + 12 + 16 * k << "\" fill=\"" << s.colour << "\">"
            << escape(s.label) << "</text>";
    }
    svg << "</svg>";
    return svg.str();
}

std::vector<double> toDouble(const std::vector<float>& v) { return {v.begin(), v.end()}; }

double maskedMean(const std::vector<double>& values, const std::vector<char>& mask) {
    double sum = 0;
    int count = 0;
    for (size_t i = 0; i < values.size(); ++i)
        if (mask[i]) {
            sum += values[i];
            ++count;
        }
    return count ? sum / count : 0;
}

double meanSigmaOf(const RenderRun& run) {
    double sum = 0;
    int count = 0;
    for (size_t i = 0; i < run.variance.size(); ++i)
        if (run.objectId[i] >= 0 && run.cameraPaths[i] > 0) {
            sum += run.variance[i];
            ++count;
        }
    return count ? sum / count * run.wallMean : 0;  // [Eq. (1)]
}

// Speed against error for one radius: curves and the time each run needs to reach the stated error.
Json errorVsTime(const std::string& dir, const ExrImage& reference, std::string& html) {
    const RenderRun converged = loadRender(dir + "/render_converged");
    const std::vector<float>& refMean = reference.channel("mean", "reference.exr");
    const std::vector<float>& refStderr = reference.channel("mean_stderr", "reference.exr");
    if (refMean.size() != converged.mean.size()) throw InputError(dir, 0, "reference size differs");
    std::vector<char> mask(refMean.size());
    for (size_t i = 0; i < mask.size(); ++i) mask[i] = converged.objectId[i] >= 0;
    // Squared bias of the converged BDPM image against the path tracer, less the noise of both.
    std::vector<double> bias2(mask.size()), convergedNoise(mask.size()), refNoise(mask.size());
    for (size_t i = 0; i < mask.size(); ++i) {
        const double d = converged.mean[i] - refMean[i];
        bias2[i] = d * d;
        convergedNoise[i] = converged.variance[i] / std::max(1, converged.iterations);
        refNoise[i] = double(refStderr[i]) * refStderr[i];
    }
    const double biasSquared = std::max(
        0.0, maskedMean(bias2, mask) - maskedMean(convergedNoise, mask) - maskedMean(refNoise, mask));
    const double meanLuminance = maskedMean(toDouble(converged.mean), mask);
    const double target = 0.03 * meanLuminance;
    Json result = Json::object();
    result["target_rms_error"] = target;
    result["target_definition"] = "3 % of the mean luminance of the converged BDPM image";
    result["bias_rms"] = std::sqrt(biasSquared);
    // What the two images' noise lets us resolve: a bias_rms of 0 means a bias below this.
    result["bias_rms_resolution"] = std::sqrt(maskedMean(convergedNoise, mask) + maskedMean(refNoise, mask));
    std::vector<Series> noiseSeries, totalSeries;
    const char* colours[] = {"#1b9e77", "#d95f02", "#7570b3"};
    int k = 0;
    Json runs = Json::object();
    for (const char* name : {"render_optimal", "render_uniform", "render_default"}) {
        const RenderRun run = loadComparedRender(dir, name);
        std::vector<double> dTau(mask.size()), diff2(mask.size());
        for (size_t i = 0; i < mask.size(); ++i) {
            dTau[i] = run.variance[i] * run.wallMean;
            const double d = run.mean[i] - converged.mean[i];
            diff2[i] = d * d;
        }
        const double sigma = maskedMean(dTau, mask);  // mean D tau: noise variance after T seconds is sigma/T
        Json entry = Json::object();
        Series noise{name, colours[k], {}, {}, true}, total{name, colours[k], {}, {}, true};
        Json curve = Json::array();
        for (double t = 0.1; t <= 1e4; t *= std::pow(10.0, 0.25)) {
            const double rmsNoise = std::sqrt(sigma / t), rmsTotal = std::sqrt(sigma / t + biasSquared);
            noise.x.push_back(t);
            noise.y.push_back(rmsNoise);
            total.x.push_back(t);
            total.y.push_back(rmsTotal);
            Json point = Json::object();
            point["time"] = t;
            point["rms_noise"] = rmsNoise;
            point["rms_total"] = rmsTotal;
            curve.push(point);
        }
        entry["curve"] = curve;
        entry["sigma_mean"] = sigma;
        entry["light_paths"] = run.lightPaths;
        entry["mean_camera_rays"] = maskedMean(toDouble(run.cameraPaths), mask);
        // The measured point: this render's own RMS difference to the converged image, less that image's
        // noise.
        const double measuredTime = run.wallMean * run.iterations;
        entry["measured_time"] = measuredTime;
        entry["measured_rms_noise"] =
            std::sqrt(std::max(0.0, maskedMean(diff2, mask) - maskedMean(convergedNoise, mask)));
        entry["time_to_target_noise"] = sigma / (target * target);
        entry["time_to_target_total"] =
            target * target > biasSquared ? sigma / (target * target - biasSquared) : INFINITY;
        runs[name] = entry;
        noiseSeries.push_back(noise);
        totalSeries.push_back(total);
        noiseSeries.push_back(Series{std::string(name) + " (measured)",
                                     colours[k],
                                     {measuredTime},
                                     {entry["measured_rms_noise"].number()},
                                     false});
        ++k;
    }
    result["runs"] = runs;
    const double tOpt = runs.at("render_optimal").at("time_to_target_noise").number();
    result["ratio_uniform_over_optimal"] =
        runs.at("render_uniform").at("time_to_target_noise").number() / tOpt;
    result["ratio_default_over_optimal"] =
        runs.at("render_default").at("time_to_target_noise").number() / tOpt;
    html += plot("RMS error against the converged BDPM image (noise only)", "render time, s", "RMS error",
                 noiseSeries, true);
    html += plot("RMS error against the path-traced reference (bias included)", "render time, s", "RMS error",
                 totalSeries, true);
    html +=
        "<p>Target RMS error " + fmt("%.3g", target) + " (3 % of the mean luminance); bias RMS " +
        fmt("%.3g", std::sqrt(biasSquared)) + ". Time to reach it (noise only): optimal " +
        fmt("%.3g s", tOpt) + ", uniform " +
        fmt("%.3g s", runs.at("render_uniform").at("time_to_target_noise").number()) + ", 1 path/pixel " +
        fmt("%.3g s", runs.at("render_default").at("time_to_target_noise").number()) +
        fmt("; ratios uniform/optimal %.2f, default/optimal %.2f.",
            result["ratio_uniform_over_optimal"].number(), result["ratio_default_over_optimal"].number()) +
        " With bias: optimal " +
        fmt("%.3g s", runs.at("render_optimal").at("time_to_target_total").number()) + ", uniform " +
        fmt("%.3g s", runs.at("render_uniform").at("time_to_target_total").number()) + ", 1 path/pixel " +
        fmt("%.3g s", runs.at("render_default").at("time_to_target_total").number()) +
        " (inf: the bias alone exceeds the target).</p>";
    return result;
}

}  // namespace

void writeReport(const std::string& out) {
    const Json manifest = loadJsonChecked(out + "/profile.json");
    std::vector<double> radii, sweep;
    for (const Json& r : manifest.at("radii").items()) radii.push_back(r.number());
    for (const Json& n : manifest.at("sweep").items()) sweep.push_back(n.number());
    const ExrImage reference = loadExrChecked(out + "/reference/reference.exr", {"mean", "mean_stderr"});
    std::string html =
        "<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>bdpm-verify report</title><style>"
        "body{font-family:sans-serif;max-width:1100px;margin:auto;line-height:1.4}figure{display:inline-"
        "block;"
        "margin:6px}table{border-collapse:collapse}td,th{border:1px solid #aaa;padding:3px 6px}"
        ".PASS{color:#070}.FAIL{color:#b00}.SKIP{color:#777}</style></head><body>"
        "<h1>Optimal number of rays in bidirectional photon mapping: verification report</h1>"
        "<p>Profile <b>" +
        escape(manifest.at("profile").string()) + "</b>, scene " + escape(manifest.at("scene").string()) +
        ". Every number below is read from the EXR and JSON files that <code>bdpm</code> wrote; the "
        "formulas are those of Ershov &amp; Voloboy (GraphiCon 2021), METHOD.md sections 3-8. sigma(p) = "
        "D(p) tau "
        "[Eq. (1)] is the variance reached in a fixed time: lower is better, and homogeneous sigma is the "
        "paper's "
        "optimum.</p>";

    html +=
        "<h2>Claims</h2><table><tr><th>claim</th><th>verdict</th><th>statistic</th><th>threshold</th>"
        "<th>why</th></tr>";
    try {
        for (const ClaimResult& c : evaluateClaims(out)) {
            const std::string verdict = c.skipped ? "SKIP" : c.pass ? "PASS" : "FAIL";
            html += "<tr><td>" + escape(c.name) + "</td><td class=\"" + verdict + "\">" + verdict +
                    "</td><td>" + escape(c.statistic) + "</td><td>" + escape(c.threshold) + "</td><td>" +
                    escape(c.why) + "</td></tr>";
        }
    } catch (const std::exception& e) {
        html += "<tr><td colspan=\"5\">inputs missing or malformed: " + escape(e.what()) + "</td></tr>";
    }
    html += "</table><h3>Threshold table</h3><table><tr><th>name</th><th>value</th><th>reason</th></tr>";
    for (const Threshold& t : thresholdTable())
        html += "<tr><td>" + std::string(t.name) + "</td><td>" + fmt("%g", t.value) + "</td><td>" +
                escape(t.reason) + "</td></tr>";
    html += "</table>";

    Json errorJson = Json::object();
    for (double radius : radii) {
        const std::string dir = radiusFolder(out, radius);
        const std::string tag = fmt("R%.4f", radius);
        html += "<h2>Radius " + fmt("%g", radius) + " of the scene size</h2>";
        const RenderRun opt = loadComparedRender(dir, "render_optimal");
        const RenderRun converged = loadRender(dir + "/render_converged");
        const ExrImage coeffs = loadExrChecked(dir + "/estimate_check/coeffs.exr", {"V", "B", "C"});
        const TimingSums sums = measuredTimeSums(dir);
        const Json optimal = loadJsonChecked(dir + "/optimal/optimal.json");
        const int w = opt.width, h = opt.height;
        html += "<p>Optimal rays: N_L* = " + fmt("%g", optimal.at("light_paths").number()) +
                ", n_C = " + fmt("%g", optimal.at("n_C").number()) + " (mean after rounding " +
                fmt("%.3g", opt.meanCameraRaysUsed) + "), predicted sigma " +
                fmt("%.3g", optimal.at("sigma_predicted").number()) + ", sigma_inf " +
                fmt("%.3g", optimal.at("sigma_inf").number()) + " (per-thread seconds).</p>";
        html += image(out, tag + "_render", w, h, 1, toneMapPreview(converged.mean), "converged BDPM image");
        // N_C(p) on a scale that ends at its 99th percentile: a few pixels under the light take far more
        // rays.
        std::vector<float> rays(opt.cameraPathsTarget);
        std::sort(rays.begin(), rays.end());
        const double raysUpper = rays.empty() ? 1 : std::max(1.0f, rays[size_t(0.99 * (rays.size() - 1))]);
        html += image(out, tag + "_nc", w, h, 3, falseColour(opt.cameraPathsTarget, 0, raysUpper),
                      fmt("N_C(p) from (5), 0 to %.3g (99th percentile; max ", raysUpper) +
                          fmt("%.3g)", rays.empty() ? 0.0 : rays.back()));
        html += colourBar(out, tag + "_nc_bar", 0, raysUpper);
        // Predicted and measured sqrt(sigma) on one colour scale (the paper's Figure 3).
        std::vector<float> predicted(w * h), measured(w * h);
        const std::vector<float>&V = coeffs.channel("V", ""), &B = coeffs.channel("B", ""),
              &C = coeffs.channel("C", "");
        std::vector<double> sorted;
        for (int i = 0; i < w * h; ++i) {
            const bool valid = opt.objectId[i] >= 0 && opt.cameraPaths[i] > 0;
            predicted[i] = valid
                               ? float(std::sqrt(std::max(0.0, varianceExact(V[i], B[i], C[i], opt.lightPaths,
                                                                             opt.cameraPaths[i])) *
                                                 opt.wallMean))
                               : NAN;
            measured[i] = valid ? float(std::sqrt(opt.variance[i] * opt.wallMean)) : NAN;
            if (valid) sorted.push_back(measured[i]);
        }
        std::sort(sorted.begin(), sorted.end());
        const double upper = sorted.empty() ? 1 : sorted[size_t(0.99 * (sorted.size() - 1))];
        html += "<br>" + image(out, tag + "_sigma_predicted", w, h, 3, falseColour(predicted, 0, upper),
                               "predicted sqrt(sigma), (D) with the integer N_C(p)");
        html += image(out, tag + "_sigma_measured", w, h, 3, falseColour(measured, 0, upper),
                      "measured sqrt(sigma) = sqrt(variance x wall time)");
        html += colourBar(out, tag + "_bar", 0, upper);

        // sigma against n_C: measured (wall seconds) and (S) at N_L*(n_C) scaled to wall time.
        Series measuredNc{"measured mean sigma (wall s)", "#d95f02", {}, {}, false};
        Series modelNc{"sigma_min(n_C) of (S), scaled by wall/cpu", "#1b9e77", {}, {}, true};
        Series timeMeasured{"measured T_L+T_C+T_M against (9)", "#d95f02", {}, {}, false};
        Series timeLine{"measured = (9)", "#888", {}, {}, true};
        std::string regionRows;
        for (double n : sweep) {
            const RenderRun run = loadComparedRender(dir, "render_" + sweepName(n));
            measuredNc.x.push_back(n);
            measuredNc.y.push_back(meanSigmaOf(run));
            modelNc.x.push_back(n);
            modelNc.y.push_back(sigmaMin(sums, n) * run.wallMean / run.cpuMean);
            const double model = iterationTime(sums, run.lightPaths, n);
            timeMeasured.x.push_back(model);
            timeMeasured.y.push_back(run.cpuMean);
            timeLine.x.push_back(model);
            timeLine.y.push_back(model);
            // Region means of sqrt(sigma) (the paper's table).
            regionRows += "<tr><td>" + fmt("%g", n) + "</td>";
            for (size_t region = 0; region < run.objects.size(); ++region) {
                double sum = 0;
                int count = 0;
                for (size_t i = 0; i < run.variance.size(); ++i)
                    if (int(run.objectId[i]) == int(region) && run.cameraPaths[i] > 0) {
                        sum += std::sqrt(run.variance[i] * run.wallMean);
                        ++count;
                    }
                regionRows += "<td>" + (count ? fmt("%.3g", sum / count) : std::string("-")) + "</td>";
            }
            regionRows += "</tr>";
        }
        std::sort(timeLine.x.begin(), timeLine.x.end());
        std::sort(timeLine.y.begin(), timeLine.y.end());
        html += "<h3>Noise against the number of rays</h3>";
        html += plot("sigma against n_C, N_L = N_L*(n_C)", "n_C", "sigma", {measuredNc, modelNc}, true);
        Series measuredNl{"measured mean sigma", "#d95f02", {}, {}, false};
        for (const char* name : {"render_nl_third", "render_optimal", "render_nl_triple"}) {
            const RenderRun run = loadComparedRender(dir, name);
            measuredNl.x.push_back(run.lightPaths);
            measuredNl.y.push_back(meanSigmaOf(run));
        }
        Series modelNl{"(S) at n_C, scaled by wall/cpu", "#1b9e77", {}, {}, true};
        const double nC = optimal.at("n_C").number();
        for (double f = 0.25; f <= 4.01; f *= 1.25) {
            const double nl = optimal.at("light_paths").number() * f;
            modelNl.x.push_back(nl);
            modelNl.y.push_back(sigmaOfRays(sums, nl, nC) * opt.wallMean / opt.cpuMean);
        }
        html += plot("sigma against N_L at the optimal n_C", "N_L", "sigma", {measuredNl, modelNl}, true);
        html += plot("measured against modelled iteration time (9)", "(9), s", "measured, s",
                     {timeMeasured, timeLine}, true);
        html += "<h3>Region means of sqrt(sigma)</h3><table><tr><th>n_C</th>";
        for (const std::string& name : opt.objects) html += "<th>" + escape(name) + "</th>";
        html +=
            "</tr>" + regionRows +
            "</table><p>The paper (its own units; only the pattern carries over): R = 0.0083: walls 1.6, "
            "ceiling "
            "0.7, small box 0.22 at n_C = 5; 1.45 / 1.5 / 0.6 at n_C = 50. R = 0.0015: 1.8 / 0.9 / 0.3, then "
            "1.47 / 1.46 / 0.75. The regions should come closer together as n_C grows, the small box "
            "below.</p>";
        html += "<h3>Speed against error</h3>";
        errorJson[tag] = errorVsTime(dir, reference, html);
    }
    html += "</body></html>\n";
    writeFileAtomic(out + "/error_vs_time.json", errorJson.dump() + "\n");
    writeFileAtomic(out + "/report.html", html);
}

}  // namespace verify
}  // namespace bdpm
