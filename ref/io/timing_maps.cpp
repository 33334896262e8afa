#include "ref/io/timing_maps.h"

#include <cmath>
#include <stdexcept>

#include "ref/core/error.h"
#include "ref/io/exr_io.h"

namespace bdpm {

namespace {

std::vector<double> checkedChannel(const ExrImage& image, const std::string& name, const std::string& path,
                                   bool nonNegative) {
    const std::vector<float>& values = image.channel(name, path);
    for (size_t p = 0; p < values.size(); ++p)
        if (!std::isfinite(values[p]) || (nonNegative && values[p] < 0))
            throw InputError(path, 0,
                             "channel " + name + ": invalid value " + std::to_string(values[p]) +
                                 " at pixel " + std::to_string(p) + " (x " + std::to_string(p % image.width) +
                                 ", y " + std::to_string(p / image.width) + ")");
    return std::vector<double>(values.begin(), values.end());
}

}  // namespace

TimingMaps readTimingMaps(const std::string& path, int expectedWidth, int expectedHeight) {
    const ExrImage image = readExr(path);
    if (image.width != expectedWidth || image.height != expectedHeight)
        throw InputError(path, 0,
                         "timing maps are " + std::to_string(image.width) + "x" +
                             std::to_string(image.height) + " but the coefficients are " +
                             std::to_string(expectedWidth) + "x" + std::to_string(expectedHeight));
    TimingMaps maps;
    maps.width = image.width;
    maps.height = image.height;
    maps.cameraTime = checkedChannel(image, "t_C", path, false);
    maps.mergeTime = checkedChannel(image, "t_M", path, false);
    const std::vector<double> pathsA = checkedChannel(image, "N_C_A", path, true);
    const std::vector<double> pathsB = checkedChannel(image, "N_C_B", path, true);
    maps.timedPaths.resize(pathsA.size());
    for (size_t p = 0; p < pathsA.size(); ++p) maps.timedPaths[p] = pathsA[p] + pathsB[p];
    return maps;
}

TimingRayScales rayScalesFromJson(const Json& timing, const std::string& path) {
    TimingRayScales scales;
    try {
        scales.kA = timing.at("k_A").number();
        scales.kB = timing.at("k_B").number();
    } catch (const std::runtime_error& error) {
        throw InputError(path, 0, error.what());
    }
    for (double k : {scales.kA, scales.kB})
        if (!(k > 0.0) || !std::isfinite(k))
            throw InputError(path, 0, "k_A and k_B must be finite and > 0, got " + std::to_string(k));
    return scales;
}

std::string timingMapsBeside(const std::string& timingJsonPath) {
    const size_t slash = timingJsonPath.find_last_of('/');
    return (slash == std::string::npos ? std::string() : timingJsonPath.substr(0, slash + 1)) + "timing.exr";
}

PixelTimes objectivePixelTimes(const std::string& timingMapsPath, const Json& timing,
                               const std::string& timingPath, const ExrImage& coeffs,
                               const std::string& coeffsPath, const std::vector<double>& A,
                               const std::vector<double>& B, const TimingSums& sums) {
    const TimingMaps maps = readTimingMaps(timingMapsPath, coeffs.width, coeffs.height);
    const TimingRayScales scales = rayScalesFromJson(timing, timingPath);
    const std::vector<float>& objects = coeffs.channel("object_id", coeffsPath);
    const PixelTimes robust =
        robustPixelTimes(maps.cameraTime, maps.mergeTime, maps.timedPaths,
                         std::vector<int>(objects.begin(), objects.end()), maps.width, maps.height);
    return scaleToTimingSums(robust, A, B, scales.kA, scales.kB, sums);
}

}  // namespace bdpm
