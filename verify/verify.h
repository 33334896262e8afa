// bdpm-verify: runs the paper's experiment by calling bdpm, then judges only what bdpm wrote to disk.
// Links the formula functions of ref/optimiser and the readers of ref/io, none of the renderer.
#pragma once

#include <string>
#include <vector>

#include "ref/io/exr_io.h"
#include "ref/io/json.h"
#include "ref/optimiser/paper_formulas.h"

namespace bdpm {
namespace verify {

// One experiment's sizes; every number is chosen before any run is seen.
struct Profile {
    std::string name;
    int width = 64;
    int height = 64;
    std::vector<double> radii;  // fractions of the scene size
    std::vector<double> sweep;  // n_C values of the sweep (>= 4 over 10x)
    int estimateIterations = 32;
    int estimateLightPaths = 10000;
    int estimateCameraPaths = 8;
    int timingIterations = 4;
    double renderBudgetSeconds = 4;  // wall time aimed at per measurement render
    int minIterations = 32;
    int maxIterations = 256;
    int referenceSamples = 2048;
    double convergedBudgetSeconds = 20;  // the converged BDPM image of each radius
    int threads = 2;
    // Direct light at the camera vertices before the last (bdpm --direct): "shadow" by default, where the
    // paper's premise that C/N_L is negligible holds; "photons" (METHOD.md's reading) on request.
    std::string direct = "shadow";
    // bdpm timing --smooth and --smooth-tolerance: the coefficients are averaged over a 5x5 window within
    // objects, over the neighbours within 2 combined standard errors (paper_notes.md section 5).
    int smoothRadius = 2;
    double smoothTolerance = 2;
};

// Throws InputError for an unknown name.
Profile profileByName(const std::string& name);

// t_L, Abar, Bbar and the four time sums of a timing.json, checked (InputError naming the file).
TimingSums readSums(const std::string& path);
// The time sums as measured twice, by timing/ before the renders and by its replicate time_timing/ after the
// renders' replicates: each time the geometric mean of the two (the machine's drift, as for the renders);
// Abar and Bbar from timing/, which chose the rays. Used where (9) is compared with measured times.
TimingSums measuredTimeSums(const std::string& radiusDir);

// The A and B maps that chose the rays: coeffs.exr's V and B, smoothed within objects as timing.json says.
struct ChosenCoefficients {
    std::vector<double> A, B;
};
ChosenCoefficients chosenCoefficients(const ExrImage& coeffs, const std::string& coeffsPath,
                                      const std::string& timingPath);

// Folder names inside OUT (one sub-folder per radius): the contract between run, check and report.
std::string radiusFolder(const std::string& out, double radius);
std::string sweepName(double meanCameraRays);  // "nc5"

// `bdpm-verify run`: every bdpm call of the experiment; returns bdpm's exit status on the first failure.
int runExperiment(const Profile& profile, const std::string& scene, const std::string& out,
                  const std::string& bdpmPath, unsigned seed);

// What one measurement render wrote (render.exr + render.json), checked for NaN and sizes.
struct RenderRun {
    std::string folder;
    int width = 0;
    int height = 0;
    std::vector<float> mean, variance, cameraPaths, cameraPathsTarget, objectId;
    std::vector<std::vector<float>> batchVariance;  // variance_batch0..7: independent estimates of variance
    std::vector<std::string> objects;
    double lightPaths = 0;
    int iterations = 0;
    double wallMean = 0;  // mean wall time per iteration, s
    double wallStderr = 0;
    double cpuMean = 0;  // mean of T_L + T_C + T_M (per-thread timers summed), s
    double cpuStderr = 0;
    double meanCameraRaysUsed = 0;
};
RenderRun loadRender(const std::string& folder);

// Mean wall and thread-summed (T_L + T_C + T_M) times per iteration of a render.json, with their standard
// errors (two-pass); InputError naming the file with fewer than 2 iterations or a missing time.
struct IterationTimes {
    int iterations = 0;
    double wallMean = 0, wallStderr = 0, cpuMean = 0, cpuStderr = 0;
};
IterationTimes readIterationTimes(const Json& json, const std::string& jsonPath);

// The renders whose sigma is compared with each other's (claims 3, 4, 5, 7; the report's speed against error)
// are timed twice: once as measured, once by a short replicate in the folder timeReplicateName(name), run
// after all the renders in the reverse order, so that a slow drift of the machine's speed largely cancels in
// the geometric mean of the two, and what remains is measured by their differences.
std::string timeReplicateName(const std::string& renderName);  // "time_render_optimal"
// loadRender with the replicate folded in: wall and thread-summed times are the geometric means of the two;
// logTimeRatio (if given) receives log(wall / replicate wall).
RenderRun loadComparedRender(const std::string& radiusDir, const std::string& name,
                             double* logTimeRatio = nullptr);

// Reads an EXR and checks that the named channels exist and hold only finite values (InputError otherwise).
ExrImage loadExrChecked(const std::string& path, const std::vector<std::string>& channels);
Json loadJsonChecked(const std::string& path);

// One claim of METHOD.md section 10.
struct ClaimResult {
    std::string name;
    std::string statistic;  // the measured number(s)
    std::string threshold;  // what it must satisfy
    bool pass = false;
    bool skipped = false;  // not applicable to this profile (counts as pass, printed as SKIP)
    std::string why;       // one sentence: why it passed or failed
};

// Evaluates claims 1-7 on OUT; throws InputError naming the file when an input is missing or malformed.
std::vector<ClaimResult> evaluateClaims(const std::string& out);

// The threshold table (one place): name, value, reason.
struct Threshold {
    const char* name;
    double value;
    const char* reason;
};
const std::vector<Threshold>& thresholdTable();
double thresholdValue(const char* name);

// Standard normal quantile.
double normalQuantile(double probability);
// Student t quantile with dof degrees of freedom (Cornish-Fisher expansion in 1/dof; within 1 % for dof >= 5
// at the tail probabilities used here), and the t of a Bonferroni-corrected family: two-sided (alpha/(2m))
// or one-sided (alpha/m).
double studentQuantile(double probability, double dof);
double bonferroniT(double familyAlpha, int testCount, bool twoSided, double dof);

// Two-pass sample mean and standard deviation (n - 1) of at least 2 values, and the standard error of the
// mean.
struct SampleSummary {
    double mean = 0;
    double stddev = 0;
    double stderrOfMean = 0;
};
SampleSummary summarise(const std::vector<double>& values);

// Side of the pixel blocks of the smoothed sigma map (claim 2).
int blockSize(int width);

// `bdpm-verify report`: OUT/report.html and OUT/error_vs_time.json.
void writeReport(const std::string& out);

}  // namespace verify
}  // namespace bdpm
