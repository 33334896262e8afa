// Benchmarks run by `make bench`: each prints medians of several runs and ratios measured in one run.
#pragma once

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <chrono>
#include <string>
#include <thread>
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

// Runs work on a thread of its own that runs on CPU 0 only (when CPU 0 is among the process's CPUs) and waits
// for it. A VM's two vCPUs can differ by a third (paper_notes.md section 8), so what a 1-thread figure
// compares must meet the same one. The caller's own affinity and placement stay as they were: a thread
// pinned and then set free stayed on its CPU, and the 2-thread pool made next started beside it there (the
// in-process speed-up read 1.45-1.52 instead of 1.7).
template <class Work>
void runOnCpu0(Work&& work) {
    std::thread thread([&] {
        cpu_set_t allowed;
        CPU_ZERO(&allowed);
        if (sched_getaffinity(0, sizeof allowed, &allowed) == 0 && CPU_ISSET(0, &allowed)) {
            cpu_set_t only;
            CPU_ZERO(&only);
            CPU_SET(0, &only);
            pthread_setaffinity_np(pthread_self(), sizeof only, &only);
        }
        work();
    });
    thread.join();
}

inline double secondsSince(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void benchBvh(const BenchContext& context);            // bench/bvh_bench.cpp
void benchRender(const BenchContext& context);         // bench/render_bench.cpp
void benchDecomposition(const BenchContext& context);  // bench/decomposition_bench.cpp
void benchCores(const BenchContext& context);          // bench/core_bench.cpp

}  // namespace bdpm::bench
