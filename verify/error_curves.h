// Speed against error, measured: the error of a render's image at each of its checkpoints against a
// reference image, with the CPU time it took (paper_notes.md section 6, "Measured on renders").
#pragma once

#include <string>
#include <vector>

#include "verify/run_folder.h"

namespace bdpm::verify {

// The errors a user may care about (paper_notes.md section 6): the RMS error over the image, the RMS of the
// error relative to each pixel's brightness, and the RMS error of the worst region.
enum class ErrorMeasure { Rms, RelativeRms, WorstRegion };
const char* errorMeasureName(ErrorMeasure measure);

// The reference an error is measured against: an image and the standard error of each of its pixels, whose
// square is taken off every mean square error.
struct ReferenceImage {
    std::string name;
    std::vector<float> mean, stderrOfMean;
    std::vector<float> objectId;
    int regions = 0;
};
ReferenceImage convergedReference(const RenderRun& converged);

struct ErrorPoint {
    int iterations = 0;
    double cpuSeconds = 0, wallSeconds = 0;
    double error = 0, errorStderr = 0;  // the measure (e.g. RMS) and its standard error
};
struct ErrorCurve {
    std::string name;
    ErrorMeasure measure = ErrorMeasure::Rms;
    std::vector<ErrorPoint> points;
    // The mean square error times the CPU time at the last checkpoint: with noise alone it is the constant
    // of MSE = sigma/t, so the time to reach an error e is sigma/e^2.
    double sigma = 0, sigmaStderr = 0;
    double timeToTarget = 0, timeToTargetStderr = 0;
    bool reached = false;  // a checkpoint already had an error <= the target (else extrapolated)
};

// The error targets of the time-to-target comparisons: 3 % of the mean luminance (RMS, worst region), 3 %
// relative.
constexpr double kErrorTarget = 0.03;

// The brightness floor of the relative error: pixels darker than this fraction of the image mean count as
// that bright, so that the nearly black pixels do not decide it.
constexpr double kRelativeFloor = 0.05;

// Error bars: the squared errors of square blocks of width/16 pixels are compared with their expectation
// (the render's variance over its iterations plus the reference's), and the jackknife over blocks of that
// ratio gives the relative standard error (the expectation removes the image's structure from the blocks).
ErrorCurve errorCurve(const RenderRun& run, const ReferenceImage& reference, ErrorMeasure measure,
                      double target);

}  // namespace bdpm::verify
