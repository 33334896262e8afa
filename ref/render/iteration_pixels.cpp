#include "ref/render/iteration_pixels.h"

#include <stdexcept>
#include <string>

#include "ref/io/run_schema.h"

namespace bdpm {

IterationPixels takeIterationPixels(PixelAccumulators& pixels, int iteration, bool timed) {
    const size_t pixelCount = pixels.pathLuminanceSum.size();
    const size_t batchStart = static_cast<size_t>(run_schema::varianceBatchOf(iteration)) * pixelCount;
    IterationPixels part;
    part.iteration = iteration;
    part.luminanceSum.resize(pixelCount);
    part.cameraPaths.resize(pixelCount);
    part.estimate.resize(pixelCount);
    if (timed) part.cameraSeconds.resize(pixelCount), part.mergeSeconds.resize(pixelCount);
    for (size_t p = 0; p < pixelCount; ++p) {
        // A pixel with camera paths has one estimate, one without none: anything else is a second iteration.
        const int64_t estimates = pixels.iterationEstimate[p].count();
        if (estimates != (pixels.cameraPathCount[p] > 0 ? 1 : 0))
            throw std::logic_error("iteration " + std::to_string(iteration) + ": pixel " + std::to_string(p) +
                                   " holds " + std::to_string(estimates) + " estimates, not one iteration's");
        part.luminanceSum[p] = pixels.pathLuminanceSum[p];
        part.cameraPaths[p] = pixels.cameraPathCount[p];
        part.estimate[p] = pixels.iterationEstimate[p].mean();
        if (timed)
            part.cameraSeconds[p] = pixels.cameraSeconds[p], part.mergeSeconds[p] = pixels.mergeSeconds[p];
        // Empty again, so that the renderer's next iteration is its part alone; only this iteration's batch
        // was touched.
        pixels.pathLuminanceSum[p] = 0;
        pixels.cameraPathCount[p] = 0;
        pixels.iterationEstimate[p] = RunningStats();
        pixels.pathEstimate[p] = WeightedRunningStats();
        pixels.batchEstimate[batchStart + p] = WeightedRunningStats();
        pixels.cameraSeconds[p] = 0;
        pixels.mergeSeconds[p] = 0;
    }
    return part;
}

void addIterationPixels(PixelAccumulators& pixels, const IterationPixels& part) {
    const size_t pixelCount = pixels.pathLuminanceSum.size();
    const size_t batchStart = static_cast<size_t>(run_schema::varianceBatchOf(part.iteration)) * pixelCount;
    const bool timed = !part.cameraSeconds.empty();
    for (size_t p = 0; p < pixelCount; ++p) {
        // renderIteration's own updates: the sums, then I_k(p) with its weight N_k(p) where it had paths.
        pixels.pathLuminanceSum[p] += part.luminanceSum[p];
        pixels.cameraPathCount[p] += part.cameraPaths[p];
        if (timed)
            pixels.cameraSeconds[p] += part.cameraSeconds[p], pixels.mergeSeconds[p] += part.mergeSeconds[p];
        if (part.cameraPaths[p] == 0) continue;
        const double weight = static_cast<double>(part.cameraPaths[p]);
        pixels.iterationEstimate[p].add(part.estimate[p]);
        pixels.pathEstimate[p].add(part.estimate[p], weight);
        pixels.batchEstimate[batchStart + p].add(part.estimate[p], weight);
    }
}

void writeIterationPixels(MessageWriter& message, const IterationPixels& part) {
    message.put(part.iteration);
    message.putArray(part.luminanceSum);
    message.putArray(part.cameraPaths);
    message.putArray(part.estimate);
    if (part.cameraSeconds.empty()) return;
    message.putArray(part.cameraSeconds);
    message.putArray(part.mergeSeconds);
}

IterationPixels readIterationPixels(MessageReader& message, size_t pixelCount, bool timed) {
    IterationPixels part;
    part.iteration = message.get<int>();
    part.luminanceSum = message.getArray<double>(pixelCount);
    part.cameraPaths = message.getArray<uint64_t>(pixelCount);
    part.estimate = message.getArray<double>(pixelCount);
    if (!timed) return part;
    part.cameraSeconds = message.getArray<double>(pixelCount);
    part.mergeSeconds = message.getArray<double>(pixelCount);
    return part;
}

}  // namespace bdpm
