// A fixed set of worker threads that runs numbered jobs; the caller's thread works too.
// Results never depend on which thread ran which job: jobs write only to their own outputs.
#pragma once

#include <atomic>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "ref/render/iteration_progress.h"

namespace bdpm {

class ThreadPool {
public:
    explicit ThreadPool(int threadCount);
    ~ThreadPool();
    ThreadPool(const ThreadPool&) = delete;
    ThreadPool& operator=(const ThreadPool&) = delete;

    int threadCount() const { return threadCount_; }
    // Runs job(jobIndex, threadIndex) for jobIndex in [0, jobCount); returns when all are done.
    // threadIndex is in [0, threadCount) and is for per-thread scratch and timers only.
    void run(size_t jobCount, const std::function<void(size_t, int)>& job);
    // The same with thread t first running the jobs of block t, [t jobCount / T, (t + 1) jobCount / T), in
    // order, then what is left of the other blocks: jobs whose outputs a later runInBlocks reads by the same
    // blocks (light paths, then the photon grid's parts; a pixel's accumulators, iteration after iteration)
    // mostly stay in one core's caches.
    void runInBlocks(size_t jobCount, const std::function<void(size_t, int)>& job);
    // Runs task(threadIndex) once on every thread of the pool (per-thread buffers, warmed before use).
    void runOnEveryThread(const std::function<void(int)>& task);

    static int hardwareThreads();

    // Where the iteration its jobs belong to is: written by the renderer, read by a progress reporter.
    IterationProgress& iterationProgress() { return iterationProgress_; }

private:
    void workerLoop(int threadIndex);
    void drainJobs(int threadIndex);
    enum class Schedule { Shared, InBlocks, OncePerThread };
    void start(size_t jobCount, const std::function<void(size_t, int)>& job, Schedule schedule);

    int threadCount_;
    std::vector<std::thread> workers_;
    std::mutex mutex_;
    std::condition_variable wake_;
    std::condition_variable done_;
    const std::function<void(size_t, int)>* job_ = nullptr;
    size_t jobCount_ = 0;
    std::atomic<size_t> nextJob_{0};
    // With runInBlocks: per block (one per thread), the next job of the block, on a cache line of its own.
    struct alignas(64) BlockCursor {
        std::atomic<size_t> next{0};
    };
    std::vector<BlockCursor> blockNext_;
    Schedule schedule_ = Schedule::Shared;
    int busyWorkers_ = 0;
    uint64_t generation_ = 0;
    bool stopping_ = false;
    IterationProgress iterationProgress_;
};

}  // namespace bdpm
