// `bdpm optimize --objective`: which error the rays are chosen for (paper_notes.md section 6). Homogeneous is
// the paper's (5)-(9), unchanged; rms minimises the image's mean variance for the time
// (mean_variance_rays.h); relative makes the noise homogeneous relative to brightness
// (relative_noise_rays.h). Each result carries the predictions of every objective's measure, for the real map
// and for each rounding rule.
#pragma once

#include <string>
#include <vector>

#include "ref/optimiser/objective_predictions.h"
#include "ref/optimiser/optimiser.h"
#include "ref/optimiser/pixel_times.h"
#include "ref/optimiser/relative_noise_rays.h"

namespace bdpm {

enum class Objective { Homogeneous, Rms, Relative };

// "homogeneous", "rms", "relative"; anything else throws InputError naming the value.
Objective parseObjective(const std::string& name);
const char* objectiveName(Objective objective);

struct ObjectiveInputs {
    std::vector<double> A, B, C;    // coefficient estimates per pixel (negative ones are clamped and counted)
    std::vector<double> luminance;  // I(p), the mean of the estimate
    TimingSums sums;                // the measured sums of the paper's Sec. 5 (the homogeneous objective)
    PixelTimes times;               // robust t_C(p), t_M(p) (robustPixelTimes); t_L is sums.tL
};

struct ObjectiveSettings {
    Objective objective = Objective::Homogeneous;
    double eps = 0.1;
    double ncMin = 5.0;
    double ncMax = 50.0;
    bool keepLightTerm = false;  // homogeneous, relative: the exact variant of (5); rms: the same map
    double relativeFloor = kRelativeLuminanceFloor;
    double nlMax = kDefaultMaxLightPaths;
};

struct ObjectiveRays {
    Objective objective = Objective::Homogeneous;
    // The chosen rays. sigmaInf, sigmaPredicted, cameraRaysForTolerance are on the objective's own measure:
    // (S) for homogeneous, (R2) for rms, (S) of the weighted maps for relative. sums: homogeneous, the
    // measured sums it used; relative, those of the weighted maps (Q3) it used; rms, which uses the maps
    // themselves, the sums of the clamped A, B with the per-pixel times (Q3), for comparison.
    OptimalRays rays;
    RelativeWeights relative;  // the weights of every relative measure, and the floor
    // Every measure, for the real map and after each rounding rule.
    NoiseMeasures real, paper, fractional, stochastic;
};

// Throws InputError on invalid inputs (sizes, eps, bounds; the relative objective needs Ibar > 0).
ObjectiveRays optimiseForObjective(const ObjectiveInputs& inputs, const ObjectiveSettings& settings);

}  // namespace bdpm
