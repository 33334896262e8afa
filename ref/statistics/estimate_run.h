// The whole of `bdpm estimate` after its start-up: the iterations still to do, split over the ranks of an MPI
// run (one rank without MPI), saved at checkpoints and at the end (paper_notes.md section 7, "Killed
// estimates resume" and "Many machines").
#pragma once

#include <functional>

#include "ref/distributed/ranks.h"
#include "ref/render/render_loop.h"
#include "ref/statistics/coefficient_estimate.h"

namespace bdpm {

struct EstimatePlan {
    long long firstIteration = 0;  // the iterations already in the estimate (the same on every rank)
    long long requested = 0;       // the iterations of the whole estimate
    CheckpointSchedule checkpoints;
};

// Called on rank 0 with the estimate holding every rank's iterations: at each checkpoint (final false) and
// once at the end (final true; stopped when the run stopped before `requested`).
using EstimateSaver = std::function<void(const SavedEstimate& estimate, bool final, bool stopped)>;

// Renders iterations [firstIteration, requested), iteration i on rank i mod K, into estimate: on rank 0 the
// estimate to continue (fresh or resumed), on the other ranks a fresh one of the same shape. With one rank
// the sums go into estimate itself, bit for bit those of a run never stopped. With K ranks each sums its own
// and rank 0 adds them to estimate's in rank order whenever it saves: the same sums up to rounding (tested to
// 1e-12 relative). Saves and stops (monitor.advance false, e.g. Ctrl-C) are agreed among the iterations every
// rank has, so that what is saved is always the iterations [firstIteration, firstIteration + K j): a resume
// continues exactly after them. The iteration records keep the time of the rank that rendered each.
// Returns the iterations this rank rendered.
long long runEstimate(BdpmRenderer& renderer, int threadCount, SavedEstimate& estimate,
                      const EstimatePlan& plan, RunMonitor& monitor, const Ranks& ranks,
                      const EstimateSaver& save);

}  // namespace bdpm
