// The checks the optimiser's formulas and objectives make of their inputs, with one message format:
// "<where>: <what> must be finite and > 0, got <value>" (an InputError, exit status 2 at the command line).
#pragma once

#include <cstddef>
#include <initializer_list>
#include <string>
#include <utility>

namespace bdpm::input_checks {

void requirePositiveFinite(const std::string& where, double value, const std::string& what);
void requireNonNegativeFinite(const std::string& where, double value, const std::string& what);
// maps: (name, size) of each map; all must be non-empty and of one size.
void requireMapsOfOneSize(const std::string& where,
                          std::initializer_list<std::pair<const char*, size_t>> maps);

}  // namespace bdpm::input_checks
