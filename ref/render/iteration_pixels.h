// One iteration's part of a renderer's PixelAccumulators, taken out exactly, so that a render split over MPI
// ranks adds the same numbers in the same order as one process and its image is the same bits
// (paper_notes.md section 7, "Many machines"). Accumulators that held nothing before an iteration hold
// exactly its part after it (0 + x = x, and a running statistic of one value has that value as its mean);
// rank 0 adds the parts in iteration order with the operations renderIteration uses.
#pragma once

#include <cstdint>
#include <vector>

#include "ref/distributed/message.h"
#include "ref/render/bdpm_renderer.h"

namespace bdpm {

struct IterationPixels {
    int iteration = 0;
    std::vector<double> luminanceSum;   // sum_j L(c_j) over the pixel's camera paths of the iteration
    std::vector<uint64_t> cameraPaths;  // N_k(p)
    std::vector<double> estimate;       // I_k(p) where N_k(p) > 0, else 0
    std::vector<double> cameraSeconds, mergeSeconds;  // the per-pixel timers; empty when not timed
};

// Takes iteration's part out of accumulators that hold that iteration alone, and leaves them empty for the
// next; timed: with the per-pixel timers. Throws std::logic_error when they hold more than one iteration.
IterationPixels takeIterationPixels(PixelAccumulators& pixels, int iteration, bool timed);

// Adds an iteration's part to pixels as renderIteration adds the iteration: after the parts of iterations
// 0..k in this order, pixels are the bits of a renderer that rendered 0..k.
void addIterationPixels(PixelAccumulators& pixels, const IterationPixels& part);

void writeIterationPixels(MessageWriter& message, const IterationPixels& part);
// A part of pixelCount pixels, timed or not, as writeIterationPixels wrote it.
IterationPixels readIterationPixels(MessageReader& message, size_t pixelCount, bool timed);

}  // namespace bdpm
