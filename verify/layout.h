// The layout of a verifier run folder OUT: what `bdpm-verify run` writes and `check` and `report` read.
//   OUT/profile.json                    the manifest (profile, scene, seed, radii, sweeps)
//   OUT/scene.scene                     the scene at the profile's resolution
//   OUT/reference/                      the path tracer's image
//   OUT/R0.0083/estimate/, estimate_check/   two independent estimates of V, B, C
//   OUT/R0.0083/timing/                 the time sums that chose the rays (bdpm timing)
//   OUT/R0.0083/optimal/, opt_nc5/ ...  bdpm optimize: the paper's optimum and each n_C of the sweeps
//   OUT/R0.0083/maps/NAME.exr           the camera-ray maps the verifier builds itself
//   OUT/R0.0083/set.json                the render set: every member's role
//   OUT/R0.0083/renders/NAME/           bdpm render-set: every render compared, interleaved
//   OUT/R0.0083/converged/              a long render of the optimal rays: the noise reference
#pragma once

#include <cstdio>
#include <string>

namespace bdpm::verify {

constexpr const char* kManifest = "profile.json";
constexpr const char* kSceneCopy = "scene.scene";
constexpr const char* kReference = "reference";
constexpr const char* kEstimate = "estimate";
constexpr const char* kEstimateCheck = "estimate_check";
constexpr const char* kTiming = "timing";
constexpr const char* kOptimal = "optimal";
constexpr const char* kMaps = "maps";
constexpr const char* kSetFile = "set.json";
constexpr const char* kRenders = "renders";
constexpr const char* kConverged = "converged";

inline std::string number(double value) {
    char text[32];
    std::snprintf(text, sizeof text, "%g", value);
    return text;
}
inline std::string radiusFolder(const std::string& out, double radius) {
    char text[32];
    std::snprintf(text, sizeof text, "/R%.4f", radius);
    return out + text;
}
// bdpm optimize with n_C fixed: "opt_nc5".
inline std::string optimiseFolder(double meanRays) { return "opt_nc" + number(meanRays); }

// Members of the render set.
constexpr const char* kOptimalMember = "optimal";  // the paper's optimum, paper rounding
constexpr const char* kUniformMember = "uniform";  // the same N_L and mean rays, uniform
constexpr const char* kDefaultMember = "default";  // 1 camera path per pixel, N_L = pixels
// Beyond the paper: the rays bdpm optimize --objective chooses for other errors (and --exact), each also with
// fractional allocation; "optimal_frac" is the paper's map with fractional allocation.
const char* const kObjectives[] = {"rms", "relative"};
constexpr const char* kExactMember = "exact";
inline std::string objectiveFolder(const std::string& objective) { return "opt_" + objective; }
inline std::string fractionalOf(const std::string& member) { return member + "_frac"; }
// The paper's sweep (paper rounding) and the fractional sweep, at N_L*(n_C) with the map (5).
inline std::string paperMember(double meanRays) { return "nc" + number(meanRays); }
inline std::string fractionalMember(double meanRays) { return "nc" + number(meanRays) + "_frac"; }
// N_L*/3 and 3 N_L* at n_C with the map (5) for that N_L.
inline std::string lightPathVariant(double meanRays, bool triple) {
    return paperMember(meanRays) + (triple ? "_nl_triple" : "_nl_third");
}
// The timing runs of the paper's section 5 again, interleaved with the renders: N_C(p) = k X(p) (X = A, B),
// stochastic rounding, at N_L,high and N_L,low.
inline std::string timingMember(char coefficient, bool low) {
    return std::string("timing_") + coefficient + (low ? "_low" : "");
}
// The A-run with a quarter of the rays at N_L,high: its intercept in k is the fixed cost of an iteration.
constexpr const char* kTimingFewRaysMember = "timing_A_few";
// The fixed cost's run has this fraction of the A-run's rays.
constexpr double kFewRaysFraction = 0.25;

}  // namespace bdpm::verify
