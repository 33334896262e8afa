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

// Renders iterations [firstIteration, firstIteration + count) as one run named label, calling
// afterIteration (if set) after each; returns the records of the iterations done (fewer when stopped).
std::vector<IterationRecord> renderIterations(BdpmRenderer& renderer, int firstIteration, int count,
                                              const std::string& label, RunMonitor& monitor,
                                              ContributionObserver* observer = nullptr,
                                              const std::function<void()>& afterIteration = {});

}  // namespace bdpm
