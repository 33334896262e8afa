// Connects the renderer to the variance decomposition: the nonzero F(l_i, c_j) of each pixel go to a
// per-thread collector, then the pixel's estimates of V, B, C go to the accumulator.
#pragma once

#include <vector>

#include "ref/render/bdpm_renderer.h"
#include "ref/statistics/variance_decomposition.h"

namespace bdpm {

class DecompositionObserver : public ContributionObserver {
public:
    DecompositionObserver(VarianceAccumulator& accumulator, int threadCount, int64_t lightPathCount);

    void beginPixel(int threadIndex, int pixelIndex, int cameraPathCount) override;
    void addContribution(int threadIndex, uint32_t lightPathIndex, double value) override {
        threads_[threadIndex].collector.addContribution(lightPathIndex, value);
    }
    void addToCameraPath(int threadIndex, double value) override {
        threads_[threadIndex].collector.addToCameraPath(value);
    }
    void endCameraPath(int threadIndex) override { threads_[threadIndex].collector.endCameraPath(); }
    void endPixel(int threadIndex, int pixelIndex) override;

    // Largest number of (i, F) pairs held for one pixel: the collectors' memory bound.
    size_t peakContributionCount() const;

private:
    // What one thread holds, on cache lines of its own (it writes them for every contribution).
    struct alignas(64) ThreadState {
        PixelPairCollector collector;
        int pathCount = 0;
        size_t peakContributions = 0;
    };
    VarianceAccumulator& accumulator_;
    std::vector<ThreadState> threads_;
    int64_t lightPathCount_;
};

}  // namespace bdpm
