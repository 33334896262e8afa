#include "verify/html_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <sstream>

#include "ref/io/png_writer.h"

namespace bdpm::verify {
namespace {

std::string fmt(const char* format, double value) {
    char text[64];
    std::snprintf(text, sizeof text, format, value);
    return text;
}

std::string base64(const std::vector<uint8_t>& bytes) {
    static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    size_t i = 0;
    for (; i + 2 < bytes.size(); i += 3) {
        const unsigned v = (bytes[i] << 16) | (bytes[i + 1] << 8) | bytes[i + 2];
        for (int s = 18; s >= 0; s -= 6) out += table[(v >> s) & 63];
    }
    if (i < bytes.size()) {
        unsigned v = bytes[i] << 16;
        if (i + 1 < bytes.size()) v |= bytes[i + 1] << 8;
        out += table[(v >> 18) & 63];
        out += table[(v >> 12) & 63];
        out += (i + 1 < bytes.size()) ? table[(v >> 6) & 63] : '=';
        out += '=';
    }
    return out;
}

}  // namespace

std::string escapeHtml(const std::string& text) {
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

std::vector<uint8_t> pngBytes(int width, int height, int channels, const std::vector<uint8_t>& pixels,
                              const std::string& scratchPath) {
    writePng(scratchPath, width, height, channels, pixels);
    std::ifstream in(scratchPath, std::ios::binary);
    std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::remove(scratchPath.c_str());
    return bytes;
}

std::string htmlImage(const std::vector<uint8_t>& png, int shownWidth, const std::string& caption) {
    return "<figure><img alt=\"" + escapeHtml(caption) + "\" width=\"" + std::to_string(shownWidth) +
           "\" style=\"image-rendering:pixelated\" src=\"data:image/png;base64," + base64(png) +
           "\"><figcaption>" + escapeHtml(caption) + "</figcaption></figure>";
}

std::string svgPlot(const std::string& title, const std::string& xLabel, const std::string& yLabel,
                    const std::vector<PlotSeries>& series, bool logScale) {
    auto tx = [&](double v) { return logScale ? std::log10(v) : v; };
    auto usable = [&](double x, double y) {
        return std::isfinite(x) && std::isfinite(y) && (!logScale || (x > 0 && y > 0));
    };
    double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
    for (const PlotSeries& s : series)
        for (size_t i = 0; i < s.x.size(); ++i) {
            if (!usable(s.x[i], s.y[i])) continue;
            const double e = s.yError.empty() ? 0 : s.yError[i];
            x0 = std::min(x0, tx(s.x[i])), x1 = std::max(x1, tx(s.x[i]));
            y0 = std::min(y0, tx(s.y[i] - e > 0 || !logScale ? s.y[i] - e : s.y[i]));
            y1 = std::max(y1, tx(s.y[i] + e));
        }
    if (!std::isfinite(x0)) x0 = 0, x1 = 1, y0 = 0, y1 = 1;
    if (!(x1 > x0)) x1 = x0 + 1;
    if (!(y1 > y0)) y1 = y0 + 1;
    const double padX = 0.04 * (x1 - x0), padY = 0.06 * (y1 - y0);
    x0 -= padX, x1 += padX, y0 -= padY, y1 += padY;
    // L and R leave room for the longest tick labels (8 characters) beside the axis title and at the right
    // edge.
    const double W = 520, H = 320, L = 82, B = 45, T = 28, R = 30;
    auto px = [&](double v) { return L + (tx(v) - x0) / (x1 - x0) * (W - L - R); };
    auto py = [&](double v) { return H - B - (tx(v) - y0) / (y1 - y0) * (H - B - T); };
    std::ostringstream svg;
    svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\""
        << H + 16 * series.size() << "\" style=\"font:12px sans-serif\"><text x=\"" << W / 2
        << "\" y=\"16\" text-anchor=\"middle\">" << escapeHtml(title) << "</text><rect x=\"" << L << "\" y=\""
        << T << "\" width=\"" << W - L - R << "\" height=\"" << H - B - T
        << "\" fill=\"none\" stroke=\"#888\"/>";
    auto label = [&](double v) { return fmt("%.3g", logScale ? std::pow(10, v) : v); };
    for (int k = 0; k <= 4; ++k) {
        const double vx = x0 + (x1 - x0) * k / 4, vy = y0 + (y1 - y0) * k / 4;
        svg << "<text x=\"" << L + (W - L - R) * k / 4 << "\" y=\"" << H - B + 15
            << "\" text-anchor=\"middle\">" << label(vx) << "</text><text x=\"" << L - 4 << "\" y=\""
            << H - B - (H - B - T) * k / 4 + 4 << "\" text-anchor=\"end\">" << label(vy) << "</text>";
    }
    svg << "<text x=\"" << (L + W - R) / 2 << "\" y=\"" << H - 10 << "\" text-anchor=\"middle\">"
        << escapeHtml(xLabel) << (logScale ? " (log)" : "") << "</text><text x=\"14\" y=\"" << H / 2
        << "\" transform=\"rotate(-90 14 " << H / 2 << ")\" text-anchor=\"middle\">" << escapeHtml(yLabel)
        << (logScale ? " (log)" : "") << "</text>";
    for (size_t k = 0; k < series.size(); ++k) {
        const PlotSeries& s = series[k];
        std::string points;
        for (size_t i = 0; i < s.x.size(); ++i) {
            if (!usable(s.x[i], s.y[i])) continue;
            const double cx = px(s.x[i]), cy = py(s.y[i]);
            points += fmt("%.1f,", cx) + fmt("%.1f ", cy);
            if (s.style != PlotSeries::Style::Points) continue;
            svg << "<circle cx=\"" << cx << "\" cy=\"" << cy << "\" r=\"3.5\" fill=\"" << s.colour << "\"/>";
            if (!s.yError.empty() && s.yError[i] > 0) {
                const double low = s.y[i] - s.yError[i];
                const double top = py(s.y[i] + s.yError[i]);
                const double bottom = (!logScale || low > 0) ? py(low) : H - B;
                svg << "<line x1=\"" << cx << "\" x2=\"" << cx << "\" y1=\"" << top << "\" y2=\"" << bottom
                    << "\" stroke=\"" << s.colour << "\"/><line x1=\"" << cx - 4 << "\" x2=\"" << cx + 4
                    << "\" y1=\"" << top << "\" y2=\"" << top << "\" stroke=\"" << s.colour
                    << "\"/><line x1=\"" << cx - 4 << "\" x2=\"" << cx + 4 << "\" y1=\"" << bottom
                    << "\" y2=\"" << bottom << "\" stroke=\"" << s.colour << "\"/>";
            }
        }
        if (s.style != PlotSeries::Style::Points)
            svg << "<polyline fill=\"none\" stroke-width=\"1.5\" stroke=\"" << s.colour << "\""
                << (s.style == PlotSeries::Style::DashedLine ? " stroke-dasharray=\"6,4\"" : "")
                << " points=\"" << points << "\"/>";
        svg << "<text x=\"" << L << "\" y=\"" << H + 12 + 16 * k << "\" fill=\"" << s.colour << "\">"
            << (s.style == PlotSeries::Style::Points ? "&#9679; "
                : s.style == PlotSeries::Style::Line ? "&#8212; "
                                                     : "- - ")
            << escapeHtml(s.label) << "</text>";
    }
    svg << "</svg>";
    return svg.str();
}

}  // namespace bdpm::verify
