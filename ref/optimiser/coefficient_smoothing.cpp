#include "ref/optimiser/coefficient_smoothing.h"

#include <algorithm>
#include <string>

#include "ref/core/error.h"

namespace bdpm {

std::vector<double> smoothWithinObjects(const std::vector<double>& values, const std::vector<int>& objectIds,
                                        int width, int height, int radius) {
    const size_t pixelCount = static_cast<size_t>(width) * static_cast<size_t>(height);
    if (values.size() != pixelCount || objectIds.size() != pixelCount)
        throw InputError("smoothing: maps of " + std::to_string(values.size()) + " and " +
                         std::to_string(objectIds.size()) + " values for " + std::to_string(width) + "x" +
                         std::to_string(height) + " pixels");
    if (radius < 0) throw InputError("smoothing: radius " + std::to_string(radius) + " must be >= 0");
    if (radius == 0) return values;
    std::vector<double> smoothed(values);
    for (int y = 0; y < height; ++y) {
        for (int x = 0; x < width; ++x) {
            const size_t centre = static_cast<size_t>(y) * width + x;
            if (objectIds[centre] < 0) continue;
            // Mean over the window's pixels of the same object (the centre is always one of them).
            double sum = 0;
            int count = 0;
            for (int wy = std::max(0, y - radius); wy <= std::min(height - 1, y + radius); ++wy)
                for (int wx = std::max(0, x - radius); wx <= std::min(width - 1, x + radius); ++wx) {
                    const size_t pixel = static_cast<size_t>(wy) * width + wx;
                    if (objectIds[pixel] != objectIds[centre]) continue;
                    sum += values[pixel];
                    ++count;
                }
            smoothed[centre] = sum / count;
        }
    }
    return smoothed;
}

}  // namespace bdpm
