// Runs of K iterations with progress and a way to stop between iterations (Ctrl-C): the loop every command
// that renders shares.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "ref/render/bdpm_renderer.h"

namespace bdpm {

// Told about each run and each finished iteration; the command line prints progress and answers Ctrl-C.
// The default reports nothing and never stops.
class RunMonitor {
public:
    virtual ~RunMonitor() = default;
    virtual void begin(const std::string& /*label*/, long long /*total*/) {}
    // Before each iteration, with the number done so far; false stops the run there.
    virtual bool advance(long long /*done*/) { return true; }
    virtual void end(long long /*done*/) {}
};

// Called after each iteration with its record.
using AfterIteration = std::function<void(const IterationRecord&)>;

// Renders iterations [firstIteration, firstIteration + count) as one run named label, calling
// afterIteration (if set) after each; returns the records of the iterations done (fewer when stopped).
std::vector<IterationRecord> renderIterations(BdpmRenderer& renderer, int firstIteration, int count,
                                              const std::string& label, RunMonitor& monitor,
                                              ContributionObserver* observer = nullptr,
                                              const AfterIteration& afterIteration = {});

// When a long run saves its state to be resumed: every `iterations` iterations, or, with iterations 0, once
// `seconds` have passed since the last save (a time, so that a save costs the same share of any run); never
// with both 0 (only at the end).
struct CheckpointSchedule {
    int iterations = 0;
    double seconds = 30;

    // Whether to save after an iteration, iterationsSince and secondsSince the last save (or the start).
    bool due(int iterationsSince, double secondsSince) const {
        return iterations > 0 ? iterationsSince >= iterations : seconds > 0 && secondsSince >= seconds;
    }
    // "K" (every K iterations), "Ns" (every N seconds) or "0" (only at the end); throws InputError naming
    // option and text.
    static CheckpointSchedule parse(const std::string& text, const std::string& option);
};

}  // namespace bdpm
