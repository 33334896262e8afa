#include "ref/optimiser/coefficient_smoothing.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "ref/core/error.h"

namespace bdpm {

std::vector<double> smoothWithinObjects(const std::vector<double>& values,
                                        const std::vector<double>& standardErrors,
                                        const std::vector<int>& objectIds, int width, int height,
                                        const SmoothingSettings& settings) {
    const size_t pixelCount = static_cast<size_t>(width) * static_cast<size_t>(height);
    const bool useErrors = settings.errorTolerance > 0;
    if (values.size() != pixelCount || objectIds.size() != pixelCount ||
        (useErrors && standardErrors.size() != pixelCount))
        throw InputError("smoothing: maps of " + std::to_string(values.size()) + ", " +
                         std::to_string(standardErrors.size()) + " and " + std::to_string(objectIds.size()) +
                         " values for " + std::to_string(width) + "x" + std::to_string(height) + " pixels");
    if (settings.radius < 0)
        throw InputError("smoothing: radius " + std::to_string(settings.radius) + " must be >= 0");
    if (!(settings.errorTolerance >= 0) || !std::isfinite(settings.errorTolerance))
        throw InputError("smoothing: tolerance " + std::to_string(settings.errorTolerance) +
                         " must be finite and >= 0");
    if (settings.radius == 0) return values;
    const int radius = settings.radius;
    std::vector<double> smoothed(values);
    for (int y = 0; y < height; ++y) {
        for (int x = 0; x < width; ++x) {
            const size_t centre = static_cast<size_t>(y) * width + x;
            if (objectIds[centre] < 0) continue;
            // Mean over the window's admitted pixels (the centre always is one of them).
            double sum = 0;
            int count = 0;
            for (int wy = std::max(0, y - radius); wy <= std::min(height - 1, y + radius); ++wy)
                for (int wx = std::max(0, x - radius); wx <= std::min(width - 1, x + radius); ++wx) {
                    const size_t pixel = static_cast<size_t>(wy) * width + wx;
                    if (objectIds[pixel] != objectIds[centre]) continue;
                    if (useErrors && std::fabs(values[pixel] - values[centre]) >
                                         settings.errorTolerance *
                                             std::hypot(standardErrors[pixel], standardErrors[centre]))
                        continue;
                    sum += values[pixel];
                    ++count;
                }
            smoothed[centre] = sum / count;
        }
    }
    return smoothed;
}

}  // namespace bdpm
