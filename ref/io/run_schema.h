// The run-folder contract: the file names, EXR channels and JSON keys that the `bdpm` commands write and
// that later commands, the scripts and `bdpm-verify` read, each spelled once. README.md lists the same
// channels; tests/test_run_schema.cpp checks the commands' outputs, and the README, against this file.
#pragma once

#include <string>
#include <vector>

namespace bdpm::run_schema {

// Iteration k also goes into variance batch varianceBatchOf(k) (render.exr's variance_batch<b>): the
// batches' variances are independent estimates of the same variance, so their spread is the standard
// error of any statistic of the variance map (Student t with kVarianceBatches - 1 degrees of freedom).
// 32 keeps Student's t within 10 % of the normal at the verifier's Bonferroni-corrected levels (t_31 = 3.9
// against z = 3.5 at 5e-4).
inline constexpr int kVarianceBatches = 32;
// Iterations in blocks of 32 (k / 32), each block's 32 iterations dealt to the 32 batches by its own
// permutation (Fisher-Yates on a splitmix64 stream of the block index, no seed: a property of the schema).
// After K iterations every batch holds K/32 of them within one, and a pixel's camera paths fall on the
// batches at random whatever pattern its N_C(p) follows across iterations. Until stop 26 the batch was
// floor(32 frac(k / golden ratio)), which lined up with fractional allocation's Beatty sequence: a pixel with
// 0.29 rays per iteration had no paths in 15 of the 32 batches and 4 in two others (paper_notes.md 5.4).
int varianceBatchOf(long long iteration);

// File names inside an output folder.
namespace file {
inline constexpr char kRenderExr[] = "render.exr";
inline constexpr char kRenderPng[] = "render.png";
inline constexpr char kRenderJson[] = "render.json";
inline constexpr char kReferenceExr[] = "reference.exr";
inline constexpr char kReferencePng[] = "reference.png";
inline constexpr char kReferenceJson[] = "reference.json";
inline constexpr char kCoeffsExr[] = "coeffs.exr";
inline constexpr char kCoeffsPng[] = "coeffs.png";
inline constexpr char kCoeffsJson[] = "coeffs.json";
inline constexpr char kCoeffsState[] = "coeffs.state";  // VarianceAccumulator::save, for resume and merge
inline constexpr char kPredictedExr[] = "predicted.exr";
inline constexpr char kPredictedJson[] = "predicted.json";
inline constexpr char kTimingExr[] = "timing.exr";
inline constexpr char kTimingJson[] = "timing.json";
inline constexpr char kOptimalExr[] = "optimal.exr";
inline constexpr char kOptimalJson[] = "optimal.json";
inline constexpr char kCheckpointsExr[] =
    "checkpoints.exr";  // a render's image after 1, 2, 4, ... iterations
// bdpm timing under mpirun: each rank's timing.json and timing.exr in DIR/rankFolder(rank), and rank 0's
// list of them.
inline constexpr char kTimingRanksJson[] = "timing_ranks.json";
std::string rankFolder(int rank);  // "rank<r>"
}  // namespace file

// EXR channel names (one float per pixel, row-major, row 0 at the top).
namespace channel {
// render.exr, reference.exr, coeffs.exr
inline constexpr char kMean[] = "mean";  // image: each pixel averaged per camera path
// render.exr: the variance of one iteration's worth of camera paths (variance per camera path over the mean
// camera paths per iteration; with a fixed N_C(p), the across-iteration variance of the pixel estimate);
// reference.exr, coeffs.exr: the across-iteration (across-sample) variance.
inline constexpr char kVariance[] = "variance";
inline constexpr char kMeanStderr[] = "mean_stderr";        // standard error of kMean
inline constexpr char kIterations[] = "iterations";         // iterations that counted for the pixel
inline constexpr char kObjectId[] = "object_id";            // first-hit object index, -1 where nothing is hit
inline constexpr char kCameraPaths[] = "N_C";               // camera paths used per iteration (the integers)
inline constexpr char kCameraPathsTarget[] = "N_C_target";  // the real N_C(p) asked for
inline constexpr char kCameraTime[] = "t_C";                // seconds per camera path without merging
inline constexpr char kMergeTime[] = "t_M";                 // seconds per (camera path, light path) pair
inline constexpr char kSamples[] = "samples";               // reference.exr: paths per pixel
// coeffs.exr: the per-pixel coefficients of (D) and their standard errors (standardError(name)).
inline constexpr char kV[] = "V";
inline constexpr char kB[] = "B";
inline constexpr char kC[] = "C";
inline constexpr char kAExact[] = "A_exact";  // V - B - C, for which (D') is exact
// timing.exr: the camera paths of the A-run and the B-run (real: averaged over iterations).
inline constexpr char kCameraPathsA[] = "N_C_A";
inline constexpr char kCameraPathsB[] = "N_C_B";
// optimal.exr: the map (5), real and rounded.
inline constexpr char kCameraRaysReal[] = "N_C_real";
inline constexpr char kCameraRaysPaper[] = "N_C_paper";            // max(1, round(N_C_real))
inline constexpr char kCameraRaysFractional[] = "N_C_fractional";  // iteration 0 of the fractional rule
// predicted.exr: the predicted one-iteration variance.
inline constexpr char kVarianceExact[] = "D";                     // (D)
inline constexpr char kVariancePaper[] = "D_paper";               // (D') with A = V
inline constexpr char kVariancePaperExactA[] = "D_paper_exactA";  // (D') with A = V - B - C
inline constexpr char kVarianceNoLightTerm[] = "D_4";             // (4)

// "variance_batch<b>": kVariance over the iterations k with varianceBatchOf(k) = b: their per-path variance
// over the render's mean camera paths per iteration.
std::string varianceBatch(int batch);
// checkpoints.exr: "mean_at_<n>", the image after n iterations.
std::string checkpointMean(int iterations);
// name + "_stderr".
std::string standardError(const std::string& name);
}  // namespace channel

// Every channel of each output EXR.
std::vector<std::string> renderChannels(bool timePixels);
std::vector<std::string> referenceChannels();
std::vector<std::string> coefficientChannels();
std::vector<std::string> predictedChannels();
std::vector<std::string> timingChannels();
std::vector<std::string> optimalChannels();

// JSON keys.
namespace key {
// Every summary.
inline constexpr char kCommand[] = "command";
inline constexpr char kParameters[] = "parameters";  // render.json, coeffs.json: runParameters below
inline constexpr char kObjects[] = "objects";        // names of the object ids
inline constexpr char kInterrupted[] = "interrupted";
inline constexpr char kIterationsDone[] = "iterations_done";
inline constexpr char kIterationsRequested[] = "iterations_requested";
inline constexpr char kIterationRecords[] = "iterations";  // one record per iteration, keys below
inline constexpr char kMeanLuminance[] = "mean_luminance";
inline constexpr char kMeanVariance[] = "mean_variance";
inline constexpr char kRegionMeanLuminance[] = "region_mean_luminance";
// coeffs.json: the most MPI ranks any part of the estimate was rendered on (1 without MPI); render.json,
// timing.json's kMeasuredOn and timing_ranks.json, only under mpirun: the ranks of the run.
inline constexpr char kRanks[] = "ranks";
// render.json, reference.json, coeffs.json, timing.json: the memory estimated before the run (bytes, and
// bytes by part) and the peak resident memory after its outputs but the JSON were written (bytes).
inline constexpr char kMemory[] = "memory";
inline constexpr char kMemoryEstimateBytes[] = "estimate_bytes";
inline constexpr char kMemoryEstimateParts[] = "estimate_parts";
inline constexpr char kPeakResidentBytes[] = "peak_resident_bytes";
// An iteration record.
inline constexpr char kIteration[] = "iteration";
inline constexpr char kLightSeconds[] = "T_L";
inline constexpr char kCameraSeconds[] = "T_C";
inline constexpr char kMergeSeconds[] = "T_M";
inline constexpr char kWallSeconds[] = "wall";
inline constexpr char kLightCpuSeconds[] = "cpu_L";  // the phases in thread CPU time, summed over threads
inline constexpr char kCameraCpuSeconds[] = "cpu_C";
inline constexpr char kMergeCpuSeconds[] = "cpu_M";
inline constexpr char kLightRays[] = "light_rays";
inline constexpr char kPhotons[] = "photons";
inline constexpr char kCameraPathCount[] = "camera_paths";  // also coeffs.json's uniform N_C parameter
inline constexpr char kCameraRays[] = "camera_rays";
inline constexpr char kShadowRays[] = "shadow_rays";
inline constexpr char kQueries[] = "queries";
inline constexpr char kPhotonsTested[] = "photons_tested";
inline constexpr char kPhotonsFound[] = "photons_found";
// The run parameters.
inline constexpr char kOptions[] = "options";  // every option as given or defaulted, as text
inline constexpr char kScene[] = "scene";
inline constexpr char kWidth[] = "width";
inline constexpr char kHeight[] = "height";
inline constexpr char kSceneSize[] = "scene_size";
inline constexpr char kRadiusFraction[] = "radius_fraction";
inline constexpr char kRadius[] = "radius";
inline constexpr char kLightPaths[] = "light_paths";  // also timing.json's N_L and optimal.json's integer N_L
inline constexpr char kDiffuseDepth[] = "bdd";
inline constexpr char kDirectLight[] = "direct";  // "shadow" or "photons"
inline constexpr char kSeed[] = "seed";           // coeffs.json after merge: the list of merged seeds
inline constexpr char kThreads[] = "threads";
inline constexpr char kRounding[] = "rounding";
inline constexpr char kPipeline[] = "pipeline";  // "paths" or "wavefront"
inline constexpr char kMeanCameraRaysTarget[] = "mean_camera_rays_target";
// render.json
inline constexpr char kMemberName[] = "name";          // the member of a render set
inline constexpr char kCameraMap[] = "camera_map";     // the --camera-map file ("" for uniform rays)
inline constexpr char kCheckpoints[] = "checkpoints";  // [{iterations, cpu_seconds, phase_seconds, wall}]
inline constexpr char kCheckpointIterations[] = "iterations";
inline constexpr char kCheckpointCpuSeconds[] = "cpu_seconds";
inline constexpr char kCheckpointPhaseSeconds[] = "phase_seconds";
inline constexpr char kCheckpointWallSeconds[] = "wall_seconds";
inline constexpr char kMeanCameraRaysUsed[] = "mean_camera_rays_used";
inline constexpr char kRegionMeanVariance[] = "region_mean_variance";
// reference.json
inline constexpr char kSamplesRequested[] = "samples_requested";
inline constexpr char kSamplesDone[] = "samples_done";
inline constexpr char kRayCount[] = "rays";
// coeffs.json: image means, region means and counts of negative estimates.
inline constexpr char kVbar[] = "Vbar";
inline constexpr char kBbar[] = "Bbar";
inline constexpr char kCbar[] = "Cbar";
inline constexpr char kAbarExact[] = "Abar_exact";
inline constexpr char kRegionV[] = "region_V";
inline constexpr char kRegionB[] = "region_B";
inline constexpr char kRegionC[] = "region_C";
inline constexpr char kRegionAExact[] = "region_A_exact";
inline constexpr char kRegionVariance[] = "region_variance";
inline constexpr char kNegativeEstimates[] = "negative_estimates";
inline constexpr char kPerIteration[] = "per_iteration";
inline constexpr char kPixelMeans[] = "pixel_means";
// The time sums of (S), (6)-(9) (timing.json, optimal.json).
inline constexpr char kLightPathTime[] = "t_L";
inline constexpr char kAbar[] = "Abar";  // and kBbar: here the means of the clamped maps
inline constexpr char kHatAtC[] = "hat_A_tC";
inline constexpr char kHatAtM[] = "hat_A_tM";
inline constexpr char kHatBtC[] = "hat_B_tC";
inline constexpr char kHatBtM[] = "hat_B_tM";
// The coefficients that chose the rays (timing.json, optimal.json).
inline constexpr char kCoeffs[] = "coeffs";             // path of coeffs.exr
inline constexpr char kADefinition[] = "a_definition";  // "paper" (A = V) or "exact" (A = V - B - C)
inline constexpr char kSmooth[] = "smooth";
inline constexpr char kSmoothTolerance[] = "smooth_tolerance";
// timing.json
inline constexpr char kIterationsPerRun[] = "iterations_per_run";
inline constexpr char kRayScaleA[] = "k_A";
inline constexpr char kRayScaleB[] = "k_B";
inline constexpr char kLightPathsLow[] = "light_paths_low";
inline constexpr char kQueryTime[] = "query_time";  // hat_A_q, hat_B_q
inline constexpr char kHatAq[] = "hat_A_q";
inline constexpr char kHatBq[] = "hat_B_q";
inline constexpr char kPaperSingleLevel[] = "paper_single_level";  // the sums of the paper's single pair
inline constexpr char kSpread[] =
    "spread";  // per time sum: mean, stddev, iterations of the per-iteration values
inline constexpr char kSpreadMean[] = "mean";
inline constexpr char kSpreadStddev[] = "stddev";
inline constexpr char kSpreadIterations[] = "iterations";
inline constexpr char kPixelTimerRuns[] = "pixel_timer_runs";  // the same runs with per-pixel timers
inline constexpr char kTimerOverhead[] = "timer_overhead";     // their sums over the sums without timers
inline constexpr char kDirectSums[] = "direct";   // the sums of timing.exr's maps, and their ratios
inline constexpr char kRatioPrefix[] = "ratio_";  // "ratio_" + a time-sum key
// timing.json under mpirun only: the one machine that measured its times, {host, rank, ranks, note}.
inline constexpr char kMeasuredOn[] = "measured_on";
inline constexpr char kHost[] = "host";  // MPI_Get_processor_name
inline constexpr char kRank[] = "rank";
inline constexpr char kNote[] = "note";  // what the times are and are not (also in timing_ranks.json)
// timing_ranks.json: {command, ranks, note, per_rank: [{rank, host, folder, t_L, Abar, ..., hat_B_tM}]}.
inline constexpr char kPerRank[] = "per_rank";
inline constexpr char kFolder[] = "folder";  // the rank's folder, DIR/rankFolder(rank)
// optimal.json
inline constexpr char kTiming[] = "timing";  // path of timing.json
inline constexpr char kEps[] = "eps";
inline constexpr char kCameraRaysMin[] = "nc_min";
inline constexpr char kCameraRaysMax[] = "nc_max";
inline constexpr char kSigmaInf[] = "sigma_inf";
inline constexpr char kLightPathsInf[] = "light_paths_inf";
inline constexpr char kCameraRaysForTolerance[] = "camera_rays_for_tolerance";
inline constexpr char kMeanCameraRays[] = "n_C";
inline constexpr char kMeanCameraRaysClamped[] = "n_C_clamped";
inline constexpr char kLightPathsReal[] = "light_paths_real";
inline constexpr char kLightPathsClamped[] = "light_paths_clamped";
inline constexpr char kSigmaPredicted[] = "sigma_predicted";
inline constexpr char kTauPredicted[] = "tau_predicted";
inline constexpr char kMeanCameraRaysPaperRounding[] = "mean_N_C_paper_rounding";
inline constexpr char kNegativePixels[] = "negative_pixels";
inline constexpr char kEmptyPixels[] = "empty_pixels";
inline constexpr char kLightTermKept[] = "light_term_kept";
inline constexpr char kExactVariant[] = "exact_variant";
inline constexpr char kNoiseLevelPaper[] = "noise_level_paper";
inline constexpr char kWorstVarianceOfPaperMap[] = "worst_variance_of_paper_map";
inline constexpr char kNoiseLevelWithLightTerm[] = "noise_level_with_light_term";
inline constexpr char kMaxRelativeRayChange[] = "max_relative_ray_change";
inline constexpr char kIrreduciblePixels[] = "irreducible_pixels";
inline constexpr char kTimingMaps[] = "timing_maps";        // path of timing.exr
inline constexpr char kObjective[] = "objective";           // homogeneous, rms or relative
inline constexpr char kRelativeFloor[] = "relative_floor";  // the floor of the relative measures
inline constexpr char kVarianceModel[] = "variance_model";  // "(4)" or "(D')"
inline constexpr char kPredicted[] = "predicted";           // every measure, real map and each rounding
// predicted.json
inline constexpr char kMeanD[] = "mean_D";
inline constexpr char kMeanDPaper[] = "mean_D_paper";
inline constexpr char kMeanD4[] = "mean_D_4";
}  // namespace key

// The top-level keys each summary always has (optional ones, e.g. exact_variant, are left out).
std::vector<std::string> renderJsonKeys();
std::vector<std::string> referenceJsonKeys();
std::vector<std::string> coefficientJsonKeys();
std::vector<std::string> timingJsonKeys();
std::vector<std::string> optimalJsonKeys();
// The keys of every iteration record and of the run parameters.
std::vector<std::string> iterationRecordKeys();
std::vector<std::string> runParameterKeys();

}  // namespace bdpm::run_schema
