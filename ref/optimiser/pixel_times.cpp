#include "ref/optimiser/pixel_times.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

#include "ref/core/error.h"

namespace bdpm {

namespace {

// Median of a non-empty list (the mean of the two middle values for an even count); reorders values.
double median(std::vector<double>& values) {
    const size_t middle = values.size() / 2;
    std::nth_element(values.begin(), values.begin() + middle, values.end());
    const double upper = values[middle];
    if (values.size() % 2 == 1) return upper;
    const double lower = *std::max_element(values.begin(), values.begin() + middle);
    return 0.5 * (lower + upper);
}

std::vector<double> robustMap(const std::vector<double>& raw, const std::vector<double>& timedPaths,
                              const std::vector<int>& objectIds, int width, int height, int radius) {
    const size_t pixelCount = raw.size();
    // Fallbacks: the median of each object's timed pixels, and of the whole image's.
    std::map<int, std::vector<double>> byObject;
    std::vector<double> timed;
    for (size_t p = 0; p < pixelCount; ++p)
        if (timedPaths[p] > 0) {
            byObject[objectIds[p]].push_back(raw[p]);
            timed.push_back(raw[p]);
        }
    const double imageMedian = timed.empty() ? 0.0 : median(timed);
    std::map<int, double> objectMedian;
    for (auto& entry : byObject) objectMedian[entry.first] = median(entry.second);

    std::vector<double> cleaned(pixelCount);
    std::vector<double> window;
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            const size_t centre = static_cast<size_t>(y) * width + x;
            window.clear();
            for (int wy = std::max(0, y - radius); wy <= std::min(height - 1, y + radius); ++wy)
                for (int wx = std::max(0, x - radius); wx <= std::min(width - 1, x + radius); ++wx) {
                    const size_t pixel = static_cast<size_t>(wy) * width + wx;
                    if (timedPaths[pixel] > 0 && objectIds[pixel] == objectIds[centre])
                        window.push_back(raw[pixel]);
                }
            // A camera path costs time (it casts its primary ray at least), so a median <= 0, the timer's
            // noise around a small cost, is no measurement: it falls back as a window without timed pixels
            // does.
            double value = window.empty() ? 0.0 : median(window);
            if (!(value > 0) && objectMedian.count(objectIds[centre]))
                value = objectMedian[objectIds[centre]];
            if (!(value > 0)) value = imageMedian;
            cleaned[centre] = std::max(0.0, value);
        }

    return cleaned;
}

// [Eq. (T2)] One map scaled so that k_A hat(A t) + k_B hat(B t) equals the measured target.
void scaleToTarget(std::vector<double>& times, const std::vector<double>& A, const std::vector<double>& B,
                   double kA, double kB, double target) {
    double weighted = 0.0, weights = 0.0;
    for (size_t p = 0; p < times.size(); ++p) {
        const double pathsPerIteration = kA * std::max(A[p], 0.0) + kB * std::max(B[p], 0.0);
        weighted += pathsPerIteration * times[p];
        weights += pathsPerIteration;
    }
    if (target == 0.0 || weights == 0.0) {
        std::fill(times.begin(), times.end(), 0.0);
    } else if (weighted == 0.0) {
        std::fill(times.begin(), times.end(), target / weights);
    } else {
        for (double& value : times) value *= target / weighted;
    }
}

}  // namespace

PixelTimes robustPixelTimes(const std::vector<double>& cameraTime, const std::vector<double>& mergeTime,
                            const std::vector<double>& timedPaths, const std::vector<int>& objectIds,
                            int width, int height, int radius) {
    const size_t pixelCount = static_cast<size_t>(width) * static_cast<size_t>(height);
    if (width <= 0 || height <= 0 || cameraTime.size() != pixelCount || mergeTime.size() != pixelCount ||
        timedPaths.size() != pixelCount || objectIds.size() != pixelCount)
        throw InputError("pixel times: maps of " + std::to_string(cameraTime.size()) + ", " +
                         std::to_string(mergeTime.size()) + ", " + std::to_string(timedPaths.size()) +
                         " and " + std::to_string(objectIds.size()) + " values for " + std::to_string(width) +
                         "x" + std::to_string(height) + " pixels");
    if (radius < 0) throw InputError("pixel times: radius " + std::to_string(radius) + " must be >= 0");
    for (size_t p = 0; p < pixelCount; ++p)
        if (!(timedPaths[p] >= 0) || !std::isfinite(timedPaths[p]) || !std::isfinite(cameraTime[p]) ||
            !std::isfinite(mergeTime[p]))
            throw InputError("pixel times: pixel " + std::to_string(p) + " has t_C " +
                             std::to_string(cameraTime[p]) + ", t_M " + std::to_string(mergeTime[p]) +
                             ", paths " + std::to_string(timedPaths[p]));
    // [Eq. (T1)]
    PixelTimes times;
    times.cameraTime = robustMap(cameraTime, timedPaths, objectIds, width, height, radius);
    times.mergeTime = robustMap(mergeTime, timedPaths, objectIds, width, height, radius);
    return times;
}

PixelTimes scaleToTimingSums(const PixelTimes& times, const std::vector<double>& A,
                             const std::vector<double>& B, double kA, double kB, const TimingSums& sums) {
    const size_t n = times.cameraTime.size();
    if (times.mergeTime.size() != n || A.size() != n || B.size() != n)
        throw InputError("pixel times: maps of " + std::to_string(n) + ", " +
                         std::to_string(times.mergeTime.size()) + ", " + std::to_string(A.size()) + " and " +
                         std::to_string(B.size()) + " values");
    for (double k : {kA, kB})
        if (!(k > 0.0) || !std::isfinite(k))
            throw InputError("pixel times: k_A, k_B must be finite and > 0, got " + std::to_string(k));
    validateTimingSums(sums);
    PixelTimes scaled = times;
    scaleToTarget(scaled.cameraTime, A, B, kA, kB, kA * sums.hatAtC + kB * sums.hatBtC);
    scaleToTarget(scaled.mergeTime, A, B, kA, kB, kA * sums.hatAtM + kB * sums.hatBtM);
    return scaled;
}

}  // namespace bdpm
