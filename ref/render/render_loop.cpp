#include "ref/render/render_loop.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>

#include "ref/core/error.h"

namespace bdpm {

std::vector<IterationRecord> renderIterations(BdpmRenderer& renderer, int firstIteration, int count,
                                              const std::string& label, RunMonitor& monitor,
                                              ContributionObserver* observer,
                                              const AfterIteration& afterIteration) {
    std::vector<IterationRecord> records;
    monitor.begin(label, count);
    for (int k = 0; k < count && monitor.advance(k); ++k) {
        records.push_back(renderer.renderIteration(firstIteration + k, observer));
        if (afterIteration) afterIteration(records.back());
    }
    monitor.end(static_cast<long long>(records.size()));
    return records;
}

CheckpointSchedule CheckpointSchedule::parse(const std::string& text, const std::string& option) {
    const bool inSeconds = !text.empty() && text.back() == 's';
    const std::string number = inSeconds ? text.substr(0, text.size() - 1) : text;
    errno = 0;
    char* end = nullptr;
    const double value = std::strtod(number.c_str(), &end);
    const bool whole = !number.empty() && end == number.c_str() + number.size() && errno == 0;
    if (!whole || !std::isfinite(value) || value < 0 ||
        (!inSeconds && (value != std::floor(value) || value > 1e9)))
        throw InputError("command line: " + option + " '" + text +
                         "': expected K (every K iterations), Ns (every N seconds) or 0 (only at the end)");
    CheckpointSchedule schedule;
    schedule.iterations = inSeconds ? 0 : static_cast<int>(value);
    schedule.seconds = inSeconds ? value : 0;
    return schedule;
}

}  // namespace bdpm
