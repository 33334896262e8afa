#include "ref/io/coefficient_maps.h"

#include <cmath>
#include <stdexcept>

#include "ref/core/error.h"
#include "ref/io/run_schema.h"

namespace bdpm {

void addSmoothing(Json& object, const SmoothingSettings& settings) {
    object[run_schema::key::kSmooth] = settings.radius;
    object[run_schema::key::kSmoothTolerance] = settings.errorTolerance;
}

SmoothingSettings smoothingFromJson(const Json& object, const std::string& path) {
    SmoothingSettings settings;
    try {
        const double radius = object.at(run_schema::key::kSmooth).number();
        settings.errorTolerance = object.at(run_schema::key::kSmoothTolerance).number();
        if (!(radius >= 0) || radius != std::floor(radius))
            throw std::runtime_error("smooth " + std::to_string(radius) + " must be an integer >= 0");
        if (!(settings.errorTolerance >= 0) || !std::isfinite(settings.errorTolerance))
            throw std::runtime_error("smooth_tolerance " + std::to_string(settings.errorTolerance) +
                                     " must be finite and >= 0");
        settings.radius = static_cast<int>(radius);
    } catch (const std::runtime_error& error) {
        throw InputError(path, 0, error.what());
    }
    return settings;
}

std::vector<double> smoothedCoefficient(const ExrImage& coeffs, const std::string& name,
                                        const SmoothingSettings& settings, const std::string& path) {
    const std::vector<float>& values = coeffs.channel(name, path);
    for (size_t p = 0; p < values.size(); ++p)
        if (!std::isfinite(values[p]))
            throw InputError(path, 0,
                             "channel " + name + ": non-finite value at pixel " + std::to_string(p) + " (x " +
                                 std::to_string(p % coeffs.width) + ", y " +
                                 std::to_string(p / coeffs.width) + ")");
    const std::vector<double> asDouble(values.begin(), values.end());
    if (settings.radius == 0) return asDouble;
    const std::vector<float>& objects = coeffs.channel(run_schema::channel::kObjectId, path);
    std::vector<int> objectIds(objects.size());
    for (size_t p = 0; p < objects.size(); ++p) {
        // -1 (the pixel sees nothing) or an object's index; anything else would not convert to an int.
        if (!(objects[p] >= -1.0f && objects[p] < 2147483648.0f) || objects[p] != std::floor(objects[p]))
            throw InputError(path, 0,
                             "channel object_id: value " + std::to_string(objects[p]) + " at pixel " +
                                 std::to_string(p) + " is not an object index");
        objectIds[p] = static_cast<int>(objects[p]);
    }
    std::vector<double> errors;
    if (settings.errorTolerance > 0) {
        const std::vector<float>& stderrs = coeffs.channel(run_schema::channel::standardError(name), path);
        errors.assign(stderrs.begin(), stderrs.end());
    }
    return smoothWithinObjects(asDouble, errors, objectIds, coeffs.width, coeffs.height, settings);
}

CoefficientMaps coefficientMaps(const ExrImage& coeffs, const std::string& aDefinition,
                                const SmoothingSettings& settings, const std::string& path) {
    using namespace run_schema::channel;
    if (aDefinition != "paper" && aDefinition != "exact")
        throw InputError(path, 0, "A definition '" + aDefinition + "': expected paper or exact");
    CoefficientMaps maps;
    maps.A = smoothedCoefficient(coeffs, aDefinition == "paper" ? kV : kAExact, settings, path);
    maps.B = smoothedCoefficient(coeffs, kB, settings, path);
    maps.C = smoothedCoefficient(coeffs, kC, settings, path);
    return maps;
}

}  // namespace bdpm
