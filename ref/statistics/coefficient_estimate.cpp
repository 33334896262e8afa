#include "ref/statistics/coefficient_estimate.h"

#include <algorithm>
#include <fstream>
#include <stdexcept>

#include "ref/core/error.h"
#include "ref/io/run_outputs.h"
#include "ref/io/run_schema.h"

namespace bdpm {
namespace {

using namespace run_schema;

// Parameters that must agree between a resumed run, or two merged ones, and the estimate they extend.
const char* const kSameEstimateKeys[] = {key::kScene,          key::kWidth,      key::kHeight,
                                         key::kRadiusFraction, key::kLightPaths, key::kDiffuseDepth,
                                         key::kDirectLight};

std::string folderFile(const std::string& dir, const char* name) { return dir + "/" + name; }

Json readSummary(const std::string& dir) { return readJsonFile(folderFile(dir, file::kCoeffsJson)); }

// Reads a parameter of a summary, naming the file when it is missing.
const Json& parameterOf(const Json& summary, const char* name, const std::string& path) {
    try {
        return summary.at(key::kParameters).at(name);
    } catch (const std::runtime_error& error) {
        throw InputError(path, 0, error.what());
    }
}

// coeffs.json's "ranks", 1 where it has none (an estimate made before MPI).
long long ranksOf(const Json& summary) {
    return summary.contains(key::kRanks) && summary.at(key::kRanks).isInteger()
               ? summary.at(key::kRanks).integer()
               : 1;
}

}  // namespace

CoefficientOutputs coefficientOutputs(const VarianceAccumulator& accumulator,
                                      const std::vector<std::string>& objectNames,
                                      const std::vector<int>& objectOfPixel, const Json& parameters,
                                      const Json& iterationRecords, long long iterationsRequested,
                                      bool interrupted) {
    const int pixelCount = accumulator.width() * accumulator.height();
    // Per coefficient: the mean over iterations and its standard error.
    struct Map {
        const char* channel;
        RunningStats PixelVarianceStats::*stats;
        std::vector<double> mean, standardError;
    };
    Map maps[] = {{channel::kV, &PixelVarianceStats::pairVariance, {}, {}},
                  {channel::kB, &PixelVarianceStats::cameraTerm, {}, {}},
                  {channel::kC, &PixelVarianceStats::lightTerm, {}, {}},
                  {channel::kAExact, &PixelVarianceStats::exactA, {}, {}},
                  {channel::kMean, &PixelVarianceStats::luminance, {}, {}}};
    std::vector<double> variance(pixelCount), iterations(pixelCount);
    for (int p = 0; p < pixelCount; ++p) {
        const PixelVarianceStats& pixel = accumulator.pixel(p % accumulator.width(), p / accumulator.width());
        for (Map& map : maps) {
            map.mean.push_back((pixel.*map.stats).mean());
            map.standardError.push_back((pixel.*map.stats).standardError());
        }
        variance[p] = pixel.luminance.variance();
        iterations[p] = static_cast<double>(pixel.luminance.count());
    }
    const std::vector<double>&V = maps[0].mean, &B = maps[1].mean, &C = maps[2].mean, &A = maps[3].mean,
          &mean = maps[4].mean;

    CoefficientOutputs outputs;
    ExrImage& image = outputs.image;
    image.width = accumulator.width();
    image.height = accumulator.height();
    for (const Map& map : maps) {
        addChannel(image, map.channel, map.mean);
        addChannel(image, channel::standardError(map.channel), map.standardError);
    }
    addChannel(image, channel::kVariance, variance);
    addChannel(image, channel::kIterations, iterations);

    Json& summary = outputs.summary;
    summary[key::kCommand] = "estimate";
    summary[key::kParameters] = parameters;
    summary[key::kIterationsRequested] = iterationsRequested;
    summary[key::kIterationsDone] = accumulator.iterationCount();
    summary[key::kInterrupted] = interrupted;
    summary[key::kIterationRecords] = iterationRecords;
    summary[key::kVbar] = imageMean(V);
    summary[key::kBbar] = imageMean(B);
    summary[key::kCbar] = imageMean(C);
    summary[key::kAbarExact] = imageMean(A);
    summary[key::kMeanLuminance] = imageMean(mean);
    summary[key::kMeanVariance] = imageMean(variance);
    summary[key::kRegionV] = regionMeans(objectNames, objectOfPixel, V);
    summary[key::kRegionB] = regionMeans(objectNames, objectOfPixel, B);
    summary[key::kRegionC] = regionMeans(objectNames, objectOfPixel, C);
    summary[key::kRegionAExact] = regionMeans(objectNames, objectOfPixel, A);
    summary[key::kRegionMeanLuminance] = regionMeans(objectNames, objectOfPixel, mean);
    summary[key::kRegionVariance] = regionMeans(objectNames, objectOfPixel, variance);
    // Where the true value is ~0, estimates come out negative: counted, never hidden.
    const NegativeEstimateCounts perIteration = accumulator.negativeEstimates();
    const NegativeEstimateCounts pixelMeans = accumulator.negativeMeans();
    for (const auto& [name, counts] :
         {std::make_pair(key::kPerIteration, perIteration), std::make_pair(key::kPixelMeans, pixelMeans)}) {
        Json& entry = summary[key::kNegativeEstimates][name];
        entry[channel::kV] = counts.pairVariance;
        entry[channel::kB] = counts.cameraTerm;
        entry[channel::kC] = counts.lightTerm;
    }
    addRegionLabels(image, summary, objectNames, objectOfPixel);
    return outputs;
}

void writeCoefficientOutputs(const std::string& dir, const VarianceAccumulator& accumulator,
                             const CoefficientOutputs& outputs) {
    writeRunOutputs(dir, file::kCoeffsExr, file::kCoeffsPng, file::kCoeffsJson, outputs.image, channel::kMean,
                    outputs.summary);
    accumulator.save(folderFile(dir, file::kCoeffsState));
}

void checkSameEstimate(const Json& expected, const Json& actual, const std::string& what) {
    for (const char* name : kSameEstimateKeys) {
        if (!expected.contains(name) || !actual.contains(name))
            throw InputError(what + ": parameter '" + name + "' is missing");
        if (expected.at(name).dump(0) != actual.at(name).dump(0))
            throw InputError(what + ": parameter '" + name + "' is " + actual.at(name).dump(0) +
                             ", the estimate has " + expected.at(name).dump(0));
    }
}

SavedEstimate estimateToResume(const std::string& dir, const Json& parameters) {
    const std::string path = folderFile(dir, file::kCoeffsJson);
    const Json summary = readSummary(dir);
    const Json& previous = summary.contains(key::kParameters) ? summary.at(key::kParameters) : Json();
    checkSameEstimate(previous, parameters, path);
    for (const char* name : {key::kSeed, key::kCameraPathCount})
        if (parameterOf(summary, name, path).dump(0) != parameters.at(name).dump(0))
            throw InputError(path + ": --resume needs the same --seed and --camera-paths");
    VarianceAccumulator state = VarianceAccumulator::load(folderFile(dir, file::kCoeffsState));
    // A run killed after writing the summary and before the state has one record more than the state.
    const Json none = Json::array();
    const Json& saved = summary.contains(key::kIterationRecords) ? summary.at(key::kIterationRecords) : none;
    Json records = Json::array();
    for (const Json& record : saved.items())
        if (static_cast<long long>(records.size()) < state.iterationCount()) records.push(record);
    return {std::move(state), previous, records, ranksOf(summary)};
}

bool hasSavedEstimate(const std::string& dir) {
    return std::ifstream(folderFile(dir, file::kCoeffsState)).good();
}

long long requestedIterationsOf(const std::string& dir) {
    if (!std::ifstream(folderFile(dir, file::kCoeffsJson)).good()) return 0;
    const Json summary = readSummary(dir);
    if (!summary.contains(key::kIterationsRequested) || !summary.at(key::kIterationsRequested).isInteger())
        return 0;
    return summary.at(key::kIterationsRequested).integer();
}

SavedEstimate mergeEstimates(const std::vector<std::string>& folders) {
    if (folders.size() < 2) throw InputError("merge: needs at least two estimate folders");
    const Json first = readSummary(folders[0]);
    const std::string firstPath = folderFile(folders[0], file::kCoeffsJson);
    SavedEstimate merged{
        VarianceAccumulator::load(folderFile(folders[0], file::kCoeffsState)),
        first.contains(key::kParameters) ? first.at(key::kParameters) : Json(),
        first.contains(key::kIterationRecords) ? first.at(key::kIterationRecords) : Json::array(),
        ranksOf(first)};
    Json seeds = Json::array();
    seeds.push(parameterOf(first, key::kSeed, firstPath));
    for (size_t k = 1; k < folders.size(); ++k) {
        const std::string path = folderFile(folders[k], file::kCoeffsJson);
        const Json summary = readSummary(folders[k]);
        merged.ranks = std::max(merged.ranks, ranksOf(summary));
        checkSameEstimate(merged.parameters,
                          summary.contains(key::kParameters) ? summary.at(key::kParameters) : Json(), path);
        const Json& seed = parameterOf(summary, key::kSeed, path);
        for (const Json& earlier : seeds.items())
            if (earlier.dump(0) == seed.dump(0))
                throw InputError(path + ": seed " + seed.dump(0) +
                                 " is already merged (the same random numbers would count twice)");
        seeds.push(seed);
        const std::string statePath = folderFile(folders[k], file::kCoeffsState);
        try {
            merged.accumulator.merge(VarianceAccumulator::load(statePath));
        } catch (const std::invalid_argument& error) {
            throw InputError(statePath + ": " + error.what());
        }
        if (summary.contains(key::kIterationRecords))
            for (const Json& record : summary.at(key::kIterationRecords).items())
                merged.iterationRecords.push(record);
    }
    merged.parameters[key::kSeed] = seeds;
    return merged;
}

}  // namespace bdpm
