#include "ref/render/render_loop.h"

namespace bdpm {

std::vector<IterationRecord> renderIterations(BdpmRenderer& renderer, int firstIteration, int count,
                                              const std::string& label, RunMonitor& monitor,
                                              ContributionObserver* observer,
                                              const std::function<void()>& afterIteration) {
    std::vector<IterationRecord> records;
    monitor.begin(label, count);
    for (int k = 0; k < count && monitor.advance(k); ++k) {
        records.push_back(renderer.renderIteration(firstIteration + k, observer));
        if (afterIteration) afterIteration();
    }
    monitor.end(static_cast<long long>(records.size()));
    return records;
}

}  // namespace bdpm
