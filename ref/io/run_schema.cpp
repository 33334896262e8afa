#include "ref/io/run_schema.h"

#include <array>
#include <cstdint>
#include <utility>

namespace bdpm::run_schema {

namespace {

// splitmix64's output function.
uint64_t mixBits(uint64_t z) {
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

// The block's permutation: position in the block -> batch.
std::array<int, kVarianceBatches> blockPermutation(long long block) {
    std::array<int, kVarianceBatches> batchAt;
    for (int j = 0; j < kVarianceBatches; ++j) batchAt[j] = j;
    uint64_t state = mixBits(static_cast<uint64_t>(block) ^ 0x5ca1ab1e0ddba11ULL);
    for (int j = kVarianceBatches - 1; j > 0; --j) {
        state += 0x9e3779b97f4a7c15ULL;
        // Lemire's multiply-shift: uniform on [0, j] up to 2^-32.
        const uint64_t pick = ((mixBits(state) >> 32) * static_cast<uint64_t>(j + 1)) >> 32;
        std::swap(batchAt[j], batchAt[pick]);
    }
    return batchAt;
}

}  // namespace

int varianceBatchOf(long long iteration) {
    return blockPermutation(iteration / kVarianceBatches)[iteration % kVarianceBatches];
}

std::string file::rankFolder(int rank) { return "rank" + std::to_string(rank); }

std::string channel::varianceBatch(int batch) { return "variance_batch" + std::to_string(batch); }

std::string channel::standardError(const std::string& name) { return name + "_stderr"; }

std::string channel::checkpointMean(int iterations) { return "mean_at_" + std::to_string(iterations); }

std::vector<std::string> renderChannels(bool timePixels) {
    using namespace channel;
    std::vector<std::string> names = {kMean,       kVariance, kMeanStderr, kCameraPaths, kCameraPathsTarget,
                                      kIterations, kObjectId};
    for (int batch = 0; batch < kVarianceBatches; ++batch) names.push_back(varianceBatch(batch));
    if (timePixels) names.insert(names.end(), {kCameraTime, kMergeTime});
    return names;
}

std::vector<std::string> referenceChannels() {
    using namespace channel;
    return {kMean, kVariance, kMeanStderr, kSamples, kObjectId};
}

std::vector<std::string> coefficientChannels() {
    using namespace channel;
    std::vector<std::string> names = {kV, kB, kC, kAExact, kMean, kVariance, kIterations, kObjectId};
    for (const char* name : {kV, kB, kC, kAExact, kMean}) names.push_back(standardError(name));
    return names;
}

std::vector<std::string> predictedChannels() {
    using namespace channel;
    return {kVarianceExact,       kVariancePaper, kVariancePaperExactA,
            kVarianceNoLightTerm, kCameraPaths,   kObjectId};
}

std::vector<std::string> timingChannels() {
    using namespace channel;
    return {kCameraTime, kMergeTime, kCameraPathsA, kCameraPathsB, kObjectId};
}

std::vector<std::string> optimalChannels() {
    using namespace channel;
    return {kCameraRaysReal, kCameraRaysPaper, kCameraRaysFractional, kObjectId};
}

std::vector<std::string> renderJsonKeys() {
    using namespace key;
    return {kCommand,
            kMemberName,
            kParameters,
            kCameraMap,
            kCheckpoints,
            kIterationsRequested,
            kIterationsDone,
            kInterrupted,
            kIterationRecords,
            kMeanLuminance,
            kMeanVariance,
            kMeanCameraRaysUsed,
            kRegionMeanLuminance,
            kRegionMeanVariance,
            kObjects,
            kMemory};
}

std::vector<std::string> referenceJsonKeys() {
    using namespace key;
    return {kCommand,  kScene,       kSamplesRequested, kSamplesDone,         kSeed,    kThreads,
            kRayCount, kInterrupted, kMeanLuminance,    kRegionMeanLuminance, kObjects, kMemory};
}

std::vector<std::string> coefficientJsonKeys() {
    using namespace key;
    return {kCommand,
            kParameters,
            kIterationsRequested,
            kIterationsDone,
            kInterrupted,
            kIterationRecords,
            kVbar,
            kBbar,
            kCbar,
            kAbarExact,
            kMeanLuminance,
            kMeanVariance,
            kRegionV,
            kRegionB,
            kRegionC,
            kRegionAExact,
            kRegionMeanLuminance,
            kRegionVariance,
            kNegativeEstimates,
            kObjects,
            kMemory,
            kRanks};
}

std::vector<std::string> timingJsonKeys() {
    using namespace key;
    return {kCommand,    kCoeffs,           kScene,     kADefinition,    kSmooth,        kSmoothTolerance,
            kLightPaths, kIterationsPerRun, kRayScaleA, kRayScaleB,      kLightPathTime, kAbar,
            kBbar,       kHatAtC,           kHatAtM,    kHatBtC,         kHatBtM,        kLightPathsLow,
            kQueryTime,  kPaperSingleLevel, kSpread,    kPixelTimerRuns, kDirectSums,    kMemory};
}

std::vector<std::string> optimalJsonKeys() {
    using namespace key;
    return {kCommand,
            kCoeffs,
            kTiming,
            kEps,
            kCameraRaysMin,
            kCameraRaysMax,
            kADefinition,
            kSmooth,
            kSmoothTolerance,
            kLightPathTime,
            kAbar,
            kBbar,
            kHatAtC,
            kHatAtM,
            kHatBtC,
            kHatBtM,
            kSigmaInf,
            kLightPathsInf,
            kCameraRaysForTolerance,
            kMeanCameraRays,
            kMeanCameraRaysClamped,
            kLightPathsReal,
            kLightPaths,
            kLightPathsClamped,
            kSigmaPredicted,
            kTauPredicted,
            kMeanCameraRaysPaperRounding,
            kNegativePixels,
            kEmptyPixels,
            kLightTermKept,
            kTimingMaps,
            kObjective,
            kRelativeFloor,
            kVarianceModel,
            kPredicted};
}

std::vector<std::string> iterationRecordKeys() {
    using namespace key;
    return {kIteration,       kLightSeconds,     kCameraSeconds,   kMergeSeconds,
            kLightCpuSeconds, kCameraCpuSeconds, kMergeCpuSeconds, kWallSeconds,
            kLightRays,       kPhotons,          kCameraPathCount, kCameraRays,
            kShadowRays,      kQueries,          kPhotonsTested,   kPhotonsFound};
}

std::vector<std::string> runParameterKeys() {
    using namespace key;
    return {
        kOptions,    kScene,        kWidth,       kHeight, kSceneSize, kRadiusFraction, kRadius,
        kLightPaths, kDiffuseDepth, kDirectLight, kSeed,   kThreads,   kRounding,       kMeanCameraRaysTarget,
        kPipeline};
}

}  // namespace bdpm::run_schema
