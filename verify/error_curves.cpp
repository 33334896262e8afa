#include "verify/error_curves.h"

#include <algorithm>
#include <cmath>

#include "ref/core/error.h"

namespace bdpm::verify {

const char* errorMeasureName(ErrorMeasure measure) {
    switch (measure) {
        case ErrorMeasure::Rms:
            return "RMS error";
        case ErrorMeasure::RelativeRms:
            return "relative RMS error";
        case ErrorMeasure::WorstRegion:
            return "worst-region RMS error";
    }
    return "";
}

ReferenceImage convergedReference(const RenderRun& converged) {
    ReferenceImage reference;
    reference.name = "converged BDPM image";
    reference.mean = converged.mean;
    reference.stderrOfMean = converged.meanStderr;
    reference.objectId = converged.objectId;
    reference.regions = static_cast<int>(converged.objects.size());
    return reference;
}

ErrorCurve errorCurve(const RenderRun& run, const ReferenceImage& reference, ErrorMeasure measure,
                      double target) {
    if (reference.mean.size() != run.mean.size())
        throw InputError(run.folder, 0, "size differs from the reference " + reference.name);
    ErrorCurve curve;
    curve.name = run.name;
    curve.measure = measure;
    const size_t pixels = run.mean.size();
    std::vector<char> valid(pixels);
    double meanLuminance = 0;
    int validCount = 0;
    for (size_t p = 0; p < pixels; ++p) {
        valid[p] = run.valid(p) && reference.objectId[p] >= 0;
        if (valid[p]) meanLuminance += reference.mean[p], ++validCount;
    }
    if (validCount == 0) throw InputError(run.folder, 0, "no pixel to measure an error on");
    meanLuminance /= validCount;
    const double floor = kRelativeFloor * meanLuminance;
    // The weight of each pixel's squared error in the measure, and the group (region) it is averaged in.
    std::vector<double> weight(pixels, 0.0);
    std::vector<int> group(pixels, 0);
    for (size_t p = 0; p < pixels; ++p) {
        if (!valid[p]) continue;
        weight[p] = measure == ErrorMeasure::RelativeRms
                        ? 1 / std::pow(std::max<double>(reference.mean[p], floor), 2)
                        : 1.0;
        group[p] = measure == ErrorMeasure::WorstRegion ? static_cast<int>(reference.objectId[p]) : 0;
    }
    const int groups = measure == ErrorMeasure::WorstRegion ? reference.regions : 1;
    const int side = std::max(2, run.width / 16);
    const int blocksX = (run.width + side - 1) / side, blocks = blocksX * ((run.height + side - 1) / side);
    for (const CheckpointData& checkpoint : run.checkpoints) {
        // Per group: observed and expected weighted squared error, in total and per block.
        std::vector<double> observed(groups, 0), expected(groups, 0), noise(groups, 0), counts(groups, 0);
        std::vector<std::vector<double>> blockObserved(groups, std::vector<double>(blocks, 0)),
            blockExpected(groups, std::vector<double>(blocks, 0));
        for (size_t p = 0; p < pixels; ++p) {
            if (!valid[p]) continue;
            const double difference = checkpoint.mean[p] - reference.mean[p];
            const double referenceNoise = double(reference.stderrOfMean[p]) * reference.stderrOfMean[p];
            const double o = weight[p] * difference * difference;
            const double e = weight[p] * (run.variance(p) / checkpoint.iterations + referenceNoise);
            const int g = group[p];
            const int block =
                static_cast<int>((p / run.width) / side) * blocksX + static_cast<int>((p % run.width) / side);
            observed[g] += o, expected[g] += e, noise[g] += weight[p] * referenceNoise, counts[g] += 1;
            blockObserved[g][block] += o, blockExpected[g][block] += e;
        }
        // The group with the largest mean square error (one group unless WorstRegion).
        int worst = -1;
        double worstMse = -INFINITY;
        for (int g = 0; g < groups; ++g) {
            if (counts[g] < 16) continue;
            const double mse = (observed[g] - noise[g]) / counts[g];
            if (mse > worstMse) worstMse = mse, worst = g;
        }
        if (worst < 0) continue;
        // Jackknife over blocks of observed/expected.
        const std::vector<double>& bo = blockObserved[worst];
        const std::vector<double>& be = blockExpected[worst];
        std::vector<double> leaveOut;
        for (int b = 0; b < blocks; ++b)
            if (be[b] > 0) leaveOut.push_back((observed[worst] - bo[b]) / (expected[worst] - be[b]));
        Replicated ratio{observed[worst] / expected[worst], leaveOut};
        const double mse = std::max(0.0, worstMse);
        const double mseStderr = ratio.standardError() * expected[worst] / counts[worst];
        ErrorPoint point;
        point.iterations = checkpoint.iterations;
        point.cpuSeconds = checkpoint.cpuSeconds;
        point.wallSeconds = checkpoint.wallSeconds;
        point.error = std::sqrt(mse);
        point.errorStderr = point.error > 0 ? mseStderr / (2 * point.error) : std::sqrt(mseStderr);
        curve.points.push_back(point);
        curve.reached = curve.reached || (point.error <= target && point.error > 0);
        curve.sigma = mse * checkpoint.cpuSeconds;
        curve.sigmaStderr = mseStderr * checkpoint.cpuSeconds;
    }
    if (target > 0) {
        curve.timeToTarget = curve.sigma / (target * target);
        curve.timeToTargetStderr = curve.sigmaStderr / (target * target);
    }
    return curve;
}

}  // namespace bdpm::verify
