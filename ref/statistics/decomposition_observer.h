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
        collectors_[threadIndex].addContribution(lightPathIndex, value);
    }
    void addToCameraPath(int threadIndex, double value) override {
        collectors_[threadIndex].addToCameraPath(value);
    }
    void endCameraPath(int threadIndex) override { collectors_[threadIndex].endCameraPath(); }
    void endPixel(int threadIndex, int pixelIndex) override;

    // Largest number of (i, F) pairs held for one pixel: the collectors' memory bound.
    size_t peakContributionCount() const;

private:
    VarianceAccumulator& accumulator_;
    std::vector<PixelPairCollector> collectors_;
    std::vector<int> pathCounts_;
    std::vector<size_t> peakContributions_;
    int64_t lightPathCount_;
};

}  // namespace bdpm
