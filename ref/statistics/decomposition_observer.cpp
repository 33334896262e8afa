#include "ref/statistics/decomposition_observer.h"

#include <algorithm>

namespace bdpm {

DecompositionObserver::DecompositionObserver(VarianceAccumulator& accumulator, int threadCount,
                                             int64_t lightPathCount)
    : accumulator_(accumulator), threads_(threadCount), lightPathCount_(lightPathCount) {}

void DecompositionObserver::beginPixel(int threadIndex, int, int cameraPathCount) {
    threads_[threadIndex].collector.beginPixel();
    threads_[threadIndex].pathCount = cameraPathCount;
}

void DecompositionObserver::endPixel(int threadIndex, int pixelIndex) {
    ThreadState& state = threads_[threadIndex];
    state.peakContributions = std::max(state.peakContributions, state.collector.contributionCount());
    const PixelIterationSums sums = state.collector.finishPixel(lightPathCount_, state.pathCount);
    accumulator_.addPixel(pixelIndex % accumulator_.width(), pixelIndex / accumulator_.width(),
                          estimateVarianceTerms(sums));
}

size_t DecompositionObserver::peakContributionCount() const {
    size_t peak = 0;
    for (const ThreadState& state : threads_) peak = std::max(peak, state.peakContributions);
    return peak;
}

}  // namespace bdpm
