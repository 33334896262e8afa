// What the machine charges for what the pipeline shares between its threads: reading cache lines another
// core wrote (the photons and the photon grid are written by both threads and read by both, paper_notes.md
// section 8), and reading the thread CPU clock that times every phase.
#include <pthread.h>
#include <sched.h>
#include <time.h>

#include <cstdint>
#include <cstdio>
#include <numeric>
#include <random>
#include <thread>
#include <vector>

#include "bench/bench.h"
#include "ref/core/thread_cpu_clock.h"

namespace bdpm::bench {
namespace {

constexpr size_t kLineWords = 64 / sizeof(uint64_t);

void pinToCpu(int cpu) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    pthread_setaffinity_np(pthread_self(), sizeof set, &set);
}

// Runs work on a new thread pinned to cpu (the caller's own affinity stays as it was, for the benchmarks
// after this one) and returns its thread CPU seconds.
template <class Work>
double onCpu(int cpu, Work&& work) {
    double seconds = 0;
    std::thread thread([&] {
        pinToCpu(cpu);
        const double start = threadCpuSeconds();
        work();
        seconds = threadCpuSeconds() - start;
    });
    thread.join();
    return seconds;
}

// One cycle through every line of `lines` in a random order: line k's first word holds the next line.
struct LineCycle {
    std::vector<uint64_t> words;
    std::vector<uint32_t> order;

    explicit LineCycle(size_t bytes) : words(bytes / sizeof(uint64_t)), order(bytes / 64) {
        std::iota(order.begin(), order.end(), 0u);
        std::shuffle(order.begin(), order.end(), std::mt19937(1));
    }
    size_t lineCount() const { return order.size(); }
    void write() {
        for (size_t k = 0; k < order.size(); ++k)
            words[order[k] * kLineWords] = order[(k + 1) % order.size()];
    }
    // Dependent loads: each waits for the one before (the latency).
    uint64_t chase() const {
        uint64_t line = order[0];
        for (size_t k = 0; k < order.size(); ++k) line = words[line * kLineWords];
        return line;
    }
    // Independent loads in the same order (as many in flight as the core allows).
    uint64_t gather() const {
        uint64_t sum = 0;
        for (uint32_t line : order) sum += words[line * kLineWords];
        return sum;
    }
};

}  // namespace

void benchCores(const BenchContext& context) {
    std::printf(
        "\n== Sharing between cores: lines another core wrote, and the clocks (medians of %d runs) ==\n",
        context.runs);
    std::vector<double> cpuClock, wallClock;
    for (int run = 0; run < context.runs; ++run) {
        constexpr int kReadings = 20000;
        double sink = 0;
        const double cpuStart = threadCpuSeconds();
        for (int k = 0; k < kReadings; ++k) sink += threadCpuSeconds();
        cpuClock.push_back((threadCpuSeconds() - cpuStart) / kReadings);
        const auto wallStart = std::chrono::steady_clock::now();
        for (int k = 0; k < kReadings; ++k)
            sink += std::chrono::steady_clock::now().time_since_epoch().count() * 1e-30;
        wallClock.push_back(secondsSince(wallStart) / kReadings);
        if (sink < 0) std::printf("%g\n", sink);
    }
    std::printf(
        "a reading of the thread CPU clock %.0f ns, of the wall clock %.0f ns (the phase timers read "
        "the CPU clock once a job)\n",
        median(cpuClock) * 1e9, median(wallClock) * 1e9);

    cpu_set_t allowed;
    CPU_ZERO(&allowed);
    if (sched_getaffinity(0, sizeof allowed, &allowed) != 0 || !CPU_ISSET(0, &allowed) ||
        !CPU_ISSET(1, &allowed)) {
        std::printf(
            "(CPUs 0 and 1 are not both ours to pin threads to: the cross-core figures are skipped)\n");
        return;
    }
    // A footprint like the photon grid's at the speed settings (its tested parts: 4.2 MB).
    constexpr size_t kBytes = size_t(4) << 20;
    LineCycle cycle(kBytes);
    std::vector<double> ownChase, otherChase, ownGather, otherGather;
    uint64_t sink = 0;
    for (int run = 0; run < context.runs; ++run) {
        // Written on CPU 1 then read there, and written on CPU 0 then read on CPU 1, interleaved.
        onCpu(1, [&] { cycle.write(); });
        ownChase.push_back(onCpu(1, [&] { sink += cycle.chase(); }));
        onCpu(0, [&] { cycle.write(); });
        otherChase.push_back(onCpu(1, [&] { sink += cycle.chase(); }));
        onCpu(1, [&] { cycle.write(); });
        ownGather.push_back(onCpu(1, [&] { sink += cycle.gather(); }));
        onCpu(0, [&] { cycle.write(); });
        otherGather.push_back(onCpu(1, [&] { sink += cycle.gather(); }));
    }
    if (sink == 1) std::printf("\n");
    const double perLine = 1e9 / static_cast<double>(cycle.lineCount());
    std::printf("%zu MB of lines in a random order, read on CPU 1 (thread CPU ns per line):\n", kBytes >> 20);
    std::printf("  one load after another:  written by CPU 1 %.1f, by CPU 0 %.1f, x%.2f\n",
                median(ownChase) * perLine, median(otherChase) * perLine,
                median(otherChase) / median(ownChase));
    std::printf("  independent loads:       written by CPU 1 %.1f, by CPU 0 %.1f, x%.2f\n",
                median(ownGather) * perLine, median(otherGather) * perLine,
                median(otherGather) / median(ownGather));
}

}  // namespace bdpm::bench
