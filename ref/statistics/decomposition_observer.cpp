#include "ref/statistics/decomposition_observer.h"

#include <algorithm>

namespace bdpm {

DecompositionObserver::DecompositionObserver(VarianceAccumulator& accumulator, int threadCount,
                                             int64_t lightPathCount)
    : accumulator_(accumulator),
      collectors_(threadCount),
      pathCounts_(threadCount, 0),
      peakContributions_(threadCount, 0),
      lightPathCount_(lightPathCount) {}

void DecompositionObserver::beginPixel(int threadIndex, int, int cameraPathCount) {
    collectors_[threadIndex].beginPixel();
    pathCounts_[threadIndex] = cameraPathCount;
}

void DecompositionObserver::endPixel(int threadIndex, int pixelIndex) {
    PixelPairCollector& collector = collectors_[threadIndex];
    peakContributions_[threadIndex] =
        std::max(peakContributions_[threadIndex], collector.contributionCount());
    const PixelIterationSums sums = collector.finishPixel(lightPathCount_, pathCounts_[threadIndex]);
    accumulator_.addPixel(pixelIndex % accumulator_.width(), pixelIndex / accumulator_.width(),
                          estimateVarianceTerms(sums));
}

size_t DecompositionObserver::peakContributionCount() const {
    return *std::max_element(peakContributions_.begin(), peakContributions_.end());
}

}  // namespace bdpm
