// The auxiliary runs of the paper's section 5 that measure the time sums (`bdpm timing`): N_C(p) = k X(p)
// for X = A and X = B, at N_L and (our extension) at a lower N_L; then the same runs again with per-pixel
// timers for the maps t_C(p), t_M(p). The sums come from the runs without per-pixel timers, whose clocks
// would add their own cost to the totals.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "ref/distributed/ranks.h"
#include "ref/io/json.h"
#include "ref/optimiser/optimiser.h"
#include "ref/optimiser/pixel_timing.h"
#include "ref/render/render_loop.h"
#include "ref/statistics/running_stats.h"

namespace bdpm {

struct TimingRunSettings {
    // N_L (the high level), R, BDD, direct light and seed; each run sets its own camera rays, stochastic
    // rounding and per-pixel timers.
    RenderSettings base;
    double meanCameraRays = 10;  // mean N_C(p) of each run: k = meanCameraRays / mean(max(X, 0))
    int iterations = 4;          // K of each run
    uint32_t lowLightPaths = 0;  // N_L of the second pair of runs; 0 = the paper's single pair
};

// One run of N_C(p) = k X(p) camera paths, stochastically rounded (E[N_C(p)] = k X(p) exactly).
struct TimingRunMeasurement {
    std::string label;
    bool pixelTimers = false;
    TimingRun run;                             // the totals T_C, T_M, T_L over K iterations
    RunningStats cameraTimeSum, mergeTimeSum;  // hat(X t_C), hat(X t_M) of each iteration: their spread
    PixelTimerTotals pixels;                   // per-pixel timers (zero without them) and camera paths
};

struct TimingMeasurement {
    TimingSums sums;       // from the runs without per-pixel timers; two-level when lowLightPaths > 0
    TimingSums paperSums;  // the paper's single pair (the high-N_L runs without per-pixel timers)
    double queryTimeA = 0, queryTimeB = 0;  // hat(A q), hat(B q) of splitQueryCost; 0 with one level
    TimingSums timedSums;                   // the same recovery from the runs with per-pixel timers
    PixelTimes pixelTimes;  // t_C(p), t_M(p) from the runs with per-pixel timers, split like the sums
    TimingSums mapSums;     // timingSumsOfMaps of pixelTimes, with timedSums' t_L
    std::vector<double> cameraPathsA, cameraPathsB;  // camera paths per iteration of the high A-, B-runs
    double rayScaleA = 0, rayScaleB = 0;             // k_A, k_B
    // The per-iteration values of the four sums in the high runs without per-pixel timers: their spread.
    RunningStats spreadAtC, spreadAtM, spreadBtC, spreadBtM;
    std::vector<TimingRunMeasurement> runs;  // every run, in the order made
};

// Makes the runs: A and B at N_L, then at lowLightPaths (if > 0), each without per-pixel timers and at once
// again with them (the same random numbers, so the same work). A and B are the coefficient maps that
// choose the rays. Throws InputError when a map is zero everywhere, on invalid settings, or when the monitor
// stops a run before its first iteration.
TimingMeasurement measureTimingSums(const SceneGeometry& geometry, ThreadPool& pool,
                                    const std::vector<double>& A, const std::vector<double>& B,
                                    const TimingRunSettings& settings, RunMonitor& monitor);

// The render settings of every run measureTimingSums makes (those at the low N_L when it is > 0): what
// their memory is estimated from. Throws InputError when a map is zero everywhere.
std::vector<RenderSettings> timingRunSettings(const std::vector<double>& A, const std::vector<double>& B,
                                              const TimingRunSettings& settings);

// timing.json's measurement (run_schema keys): N_L, K, k_A, k_B, the time sums, N_L,low and the query sums,
// the paper's single-level sums, the per-iteration spread of the high-N_L sums, the sums of the runs with
// per-pixel timers with their ratio to the sums without ("timer_overhead"), and the sums of the maps with
// their ratio to the latter ("direct").
Json timingMeasurementJson(const TimingMeasurement& measurement, const TimingRunSettings& settings);

// Under mpirun every rank makes all the runs on its own machine (paper_notes.md section 7, "Many machines"):
// timing.json's "measured_on", the host and rank whose machine alone measured its times.
Json measuredOnJson(const Ranks& ranks);
// Gathers every rank's timing.json (mine) to rank 0, which gets timing_ranks.json: per rank (in rank order)
// its host, its folder DIR/rankFolder(r) and its time sums. The sums are not combined, since each rank's
// belong to its machine. The other ranks get nothing.
std::optional<Json> timingRanksJson(const Json& mine, const Ranks& ranks);

}  // namespace bdpm
