#include "ref/optimiser/input_checks.h"

#include <cmath>

#include "ref/core/error.h"

namespace bdpm::input_checks {

void requirePositiveFinite(const std::string& where, double value, const std::string& what) {
    if (!(value > 0.0) || !std::isfinite(value))
        throw InputError(where + ": " + what + " must be finite and > 0, got " + std::to_string(value));
}

void requireNonNegativeFinite(const std::string& where, double value, const std::string& what) {
    if (!(value >= 0.0) || !std::isfinite(value))
        throw InputError(where + ": " + what + " must be finite and >= 0, got " + std::to_string(value));
}

void requireMapsOfOneSize(const std::string& where,
                          std::initializer_list<std::pair<const char*, size_t>> maps) {
    const size_t size = maps.begin()->second;
    bool same = size > 0;
    std::string names, sizes;
    for (const auto& [name, mapSize] : maps) {
        same = same && mapSize == size;
        names += (names.empty() ? "" : ", ") + std::string(name);
        sizes += (sizes.empty() ? "" : ", ") + std::to_string(mapSize);
    }
    if (!same) throw InputError(where + ": " + names + " must be non-empty maps of one size, got " + sizes);
}

}  // namespace bdpm::input_checks
