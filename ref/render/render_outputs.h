// What a BDPM render writes that its accumulators hold: render.exr's channels and the checkpoint images and
// times (the run-folder schema, ref/io/run_schema.h); render_json.h has the parameters and records.
// `bdpm render` and `bdpm render-set` both write through here.
#pragma once

#include <vector>

#include "ref/io/exr_io.h"
#include "ref/io/json.h"
#include "ref/render/render_set.h"
#include "ref/scene/scene.h"

namespace bdpm {

// The variance of one iteration's worth of camera paths of each pixel: its variance per camera path v(p)
// (WeightedRunningStats) over the camera paths it had per iteration on average, xbar(p). With a fixed N_C(p)
// it is the across-iteration variance of I_k(p); with N_C(p) changing between iterations (fractional
// allocation) the image after K iterations still has variance D(p)/K, as the paper's (1) needs.
std::vector<double> iterationVariance(const std::vector<WeightedRunningStats>& pathEstimate,
                                      const std::vector<double>& meanCameraPaths);

// render.exr: mean, variance, mean_stderr, N_C (camera paths per iteration, averaged), N_C_target,
// iterations, variance_batch0..31, object_id, and t_C, t_M with per-pixel timers.
ExrImage renderImage(const Scene& scene, const RenderSettings& settings, const PixelAccumulators& pixels,
                     int iterationsDone, const std::vector<int>& objectOfPixel);

// Checkpoint times: [{iterations, cpu_seconds, phase_seconds, wall_seconds}].
Json checkpointsJson(const std::vector<Checkpoint>& checkpoints);
// checkpoints.exr: mean_at_N per checkpoint.
ExrImage checkpointImage(const Scene& scene, const std::vector<Checkpoint>& checkpoints);

}  // namespace bdpm
