// Inline SVG plots and embedded PNG images for the report.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace bdpm::verify {

struct PlotSeries {
    std::string label, colour;
    std::vector<double> x, y, yError;  // yError empty: no error bars
    enum class Style { Points, Line, DashedLine } style = Style::Points;
};

// A plot (log-log when logScale) with a title, axis labels and a legend; error bars where given.
std::string svgPlot(const std::string& title, const std::string& xLabel, const std::string& yLabel,
                    const std::vector<PlotSeries>& series, bool logScale);

std::string escapeHtml(const std::string& text);
// An <img> of the PNG bytes, shown `shownWidth` pixels wide, pixelated, with a caption.
std::string htmlImage(const std::vector<uint8_t>& png, int shownWidth, const std::string& caption);
// PNG bytes of an 8-bit image (1 or 3 channels).
std::vector<uint8_t> pngBytes(int width, int height, int channels, const std::vector<uint8_t>& pixels,
                              const std::string& scratchPath);

}  // namespace bdpm::verify
