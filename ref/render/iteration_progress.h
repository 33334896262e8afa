// Progress within long iterations (paper_notes.md section 7, "Resource limits"): the renderer marks each
// iteration and phase in the thread pool's IterationProgress, its workers count finished jobs (one relaxed
// atomic add per job of 1024 light paths or 256 pixels, never per path), and a reporter thread reads it and
// prints. Nothing the iteration computes reads it, so it cannot change a result.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

namespace bdpm {

class IterationProgress {
public:
    enum class Phase : int { LightPaths, PhotonGrid, CameraPaths };

    void beginIteration(int iteration);
    // jobCount 0: a phase whose jobs are not counted.
    void beginPhase(Phase phase, size_t jobCount);
    void finishJob() { jobsDone_.fetch_add(1, std::memory_order_relaxed); }
    void endIteration() { running_.store(false, std::memory_order_relaxed); }

    struct Snapshot {
        bool running = false;  // an iteration is under way
        int iteration = 0;
        Phase phase = Phase::LightPaths;
        size_t jobsDone = 0, jobCount = 0;
        double seconds = 0;  // since the iteration began
    };
    Snapshot snapshot() const;

private:
    std::atomic<bool> running_{false};
    std::atomic<int> iteration_{0};
    std::atomic<int> phase_{0};
    std::atomic<size_t> jobsDone_{0}, jobCount_{0};
    std::atomic<int64_t> startNanoseconds_{0};
};

// "iteration 4: camera paths and merging, 37/256 jobs, 12.3 s into it" (iterations counted from 1, as the
// per-iteration progress counts them).
std::string describeProgress(const IterationProgress::Snapshot& snapshot);

// Prints describeProgress lines from a thread of its own while it lives: nothing until an iteration has run
// afterSeconds, then a line when the iteration or phase changes and otherwise one a second, at most
// kLinesPerSecond a second (it looks every 1 / kLinesPerSecond s).
class IterationProgressReporter {
public:
    static constexpr double kLinesPerSecond = 4;

    IterationProgressReporter(const IterationProgress& progress, double afterSeconds,
                              std::function<void(const std::string&)> print);
    ~IterationProgressReporter();
    IterationProgressReporter(const IterationProgressReporter&) = delete;
    IterationProgressReporter& operator=(const IterationProgressReporter&) = delete;

private:
    void watch();

    const IterationProgress& progress_;
    double afterSeconds_;
    std::function<void(const std::string&)> print_;
    std::mutex mutex_;
    std::condition_variable wake_;
    bool stopping_ = false;
    std::thread thread_;
};

}  // namespace bdpm
