// Benchmarks run by `make bench`: each prints medians of several runs and ratios measured in one run.
#pragma once

#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

namespace bdpm::bench {

struct BenchContext {
    std::string sourceDir;  // repository root, to find scenes/
    std::string binaryDir;  // the build folder, to find bdpm
    int runs = 5;           // medians are taken over this many runs
};

inline double median(std::vector<double> values) {
    if (values.empty()) return 0.0;
    std::sort(values.begin(), values.end());
    const size_t mid = values.size() / 2;
    return values.size() % 2 ? values[mid] : 0.5 * (values[mid - 1] + values[mid]);
}

inline double secondsSince(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void benchBvh(const BenchContext& context);            // bench/bvh_bench.cpp
void benchRender(const BenchContext& context);         // bench/render_bench.cpp
void benchDecomposition(const BenchContext& context);  // bench/decomposition_bench.cpp
void benchCores(const BenchContext& context);          // bench/core_bench.cpp

}  // namespace bdpm::bench
