// The run-folder contract between `bdpm` (which writes) and `bdpm-verify` (which reads): file names, EXR
// channel names, JSON keys and the number of variance batches. Both sides spell every name through here.
#pragma once

#include <string>

namespace bdpm::schema {

// Iteration k of a render goes into variance batch varianceBatchOf(k). The batches' variances are
// independent estimates of the same variance, so the spread of any statistic over them is its standard error
// (kVarianceBatches - 1 degrees of freedom); 32 keeps Student's t within 10 % of the normal at the
// Bonferroni-corrected levels of the verifier (t_31 = 3.9 against z = 3.5 at 5e-4).
constexpr int kVarianceBatches = 32;
// floor(32 frac(k / golden ratio)): after K iterations every batch holds K/32 of them within two, and unlike
// k mod 32 it never lines up with the period of a fractional allocation of N_C(p) (a pixel with 1/32 of a
// ray per iteration would put all its camera paths into one batch of k mod 32).
inline int varianceBatchOf(long long iteration) {
    const double position = static_cast<double>(iteration) * 0.61803398874989484820;
    return static_cast<int>((position - static_cast<double>(static_cast<long long>(position))) *
                            kVarianceBatches);
}

// Files of a render folder.
constexpr const char* kRenderExr = "render.exr";
constexpr const char* kRenderJson = "render.json";
constexpr const char* kCheckpointsExr = "checkpoints.exr";

// Channels of render.exr.
constexpr const char* kMean = "mean";                    // the image: each pixel averaged per camera path
constexpr const char* kVariance = "variance";            // variance of one iteration's worth (below)
constexpr const char* kMeanStderr = "mean_stderr";       // standard error of the mean
constexpr const char* kCameraPathsUsed = "N_C";          // camera paths per iteration, averaged
constexpr const char* kCameraPathsTarget = "N_C_target";  // the real N_C(p) asked for
constexpr const char* kIterationsCounted = "iterations";  // iterations in which the pixel had a camera path
constexpr const char* kObjectId = "object_id";           // first-hit object of the pixel centre, -1 none
constexpr const char* kCameraTime = "t_C";               // with --time-pixels
constexpr const char* kMergeTime = "t_M";
// "variance_batch0".."variance_batch31": the variance of batch b alone.
inline std::string varianceBatch(int batch) { return "variance_batch" + std::to_string(batch); }
// checkpoints.exr: "mean_at_N", the image after N iterations.
inline std::string checkpointMean(int iterations) { return "mean_at_" + std::to_string(iterations); }

// Channels of a camera-ray map (optimal.exr, or any --camera-map).
constexpr const char* kRaysReal = "N_C_real";
constexpr const char* kRaysPaper = "N_C_paper";
constexpr const char* kRaysFractional = "N_C_fractional";

// Keys of one iteration record in render.json "iterations".
constexpr const char* kLightSeconds = "T_L";  // per-thread phase timers (steady clock), summed over threads
constexpr const char* kCameraSeconds = "T_C";
constexpr const char* kMergeSeconds = "T_M";
constexpr const char* kLightCpu = "cpu_L";  // the same phases in thread CPU time
constexpr const char* kCameraCpu = "cpu_C";
constexpr const char* kMergeCpu = "cpu_M";
constexpr const char* kWallSeconds = "wall";

}  // namespace bdpm::schema
