#include "ref/render/iteration_progress.h"

#include <chrono>
#include <cstdio>

namespace bdpm {
namespace {

int64_t nowNanoseconds() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

const char* phaseName(IterationProgress::Phase phase) {
    switch (phase) {
        case IterationProgress::Phase::LightPaths:
            return "light paths";
        case IterationProgress::Phase::PhotonGrid:
            return "photon grid";
        case IterationProgress::Phase::CameraPaths:
            return "camera paths and merging";
    }
    return "";
}

}  // namespace

void IterationProgress::beginIteration(int iteration) {
    iteration_.store(iteration, std::memory_order_relaxed);
    startNanoseconds_.store(nowNanoseconds(), std::memory_order_relaxed);
    running_.store(true, std::memory_order_relaxed);
}

void IterationProgress::beginPhase(Phase phase, size_t jobCount) {
    jobsDone_.store(0, std::memory_order_relaxed);
    jobCount_.store(jobCount, std::memory_order_relaxed);
    phase_.store(static_cast<int>(phase), std::memory_order_relaxed);
}

IterationProgress::Snapshot IterationProgress::snapshot() const {
    Snapshot snapshot;
    snapshot.running = running_.load(std::memory_order_relaxed);
    snapshot.iteration = iteration_.load(std::memory_order_relaxed);
    snapshot.phase = static_cast<Phase>(phase_.load(std::memory_order_relaxed));
    snapshot.jobsDone = jobsDone_.load(std::memory_order_relaxed);
    snapshot.jobCount = jobCount_.load(std::memory_order_relaxed);
    snapshot.seconds =
        1e-9 * static_cast<double>(nowNanoseconds() - startNanoseconds_.load(std::memory_order_relaxed));
    return snapshot;
}

std::string describeProgress(const IterationProgress::Snapshot& snapshot) {
    char text[160];
    const int length = std::snprintf(text, sizeof text, "iteration %d: %s", snapshot.iteration + 1,
                                     phaseName(snapshot.phase));
    std::string line(text, static_cast<size_t>(length));
    if (snapshot.jobCount > 0) {
        std::snprintf(text, sizeof text, ", %zu/%zu jobs", std::min(snapshot.jobsDone, snapshot.jobCount),
                      snapshot.jobCount);
        line += text;
    }
    std::snprintf(text, sizeof text, ", %.1f s into it", snapshot.seconds);
    return line + text;
}

IterationProgressReporter::IterationProgressReporter(const IterationProgress& progress, double afterSeconds,
                                                     std::function<void(const std::string&)> print)
    : progress_(progress),
      afterSeconds_(afterSeconds),
      print_(std::move(print)),
      thread_([this] { watch(); }) {}

IterationProgressReporter::~IterationProgressReporter() {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        stopping_ = true;
    }
    wake_.notify_all();
    thread_.join();
}

void IterationProgressReporter::watch() {
    using Clock = std::chrono::steady_clock;
    const auto period = std::chrono::duration<double>(1.0 / kLinesPerSecond);
    bool printed = false;
    int lastIteration = 0;
    IterationProgress::Phase lastPhase = IterationProgress::Phase::LightPaths;
    Clock::time_point lastLine;
    std::unique_lock<std::mutex> lock(mutex_);
    while (!wake_.wait_for(lock, period, [this] { return stopping_; })) {
        const IterationProgress::Snapshot snapshot = progress_.snapshot();
        if (!snapshot.running || snapshot.seconds < afterSeconds_) continue;
        const Clock::time_point now = Clock::now();
        const bool changed = !printed || snapshot.iteration != lastIteration || snapshot.phase != lastPhase;
        if (!changed && now - lastLine < std::chrono::seconds(1)) continue;
        print_(describeProgress(snapshot));
        printed = true;
        lastIteration = snapshot.iteration;
        lastPhase = snapshot.phase;
        lastLine = now;
    }
}

}  // namespace bdpm
