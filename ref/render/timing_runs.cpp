#include "ref/render/timing_runs.h"

#include <algorithm>
#include <cmath>

#include "ref/core/error.h"
#include "ref/io/run_schema.h"
#include "ref/io/timing_sums_json.h"

namespace bdpm {
namespace {

double clampedMean(const std::vector<double>& X) {
    double sum = 0;
    for (double value : X) sum += std::max(0.0, value);
    return X.empty() ? 0.0 : sum / static_cast<double>(X.size());
}

// k of N_C(p) = k X(p): the mean camera rays over the mean of max(X, 0); throws when X is zero everywhere.
double rayScaleOf(const std::vector<double>& X, double meanCameraRays, const std::string& label) {
    const double Xbar = clampedMean(X);
    const double rayScale = Xbar > 0 ? meanCameraRays / Xbar : 0.0;
    if (!(rayScale > 0)) throw InputError(label + ": the coefficient map is zero everywhere");
    return rayScale;
}

// The settings of one run: N_C(p) = k X(p), stochastically rounded.
RenderSettings runSettingsOf(const RenderSettings& level, const std::vector<double>& X, double rayScale,
                             bool pixelTimers) {
    RenderSettings run = level;
    run.rounding = RoundingRule::Stochastic;
    run.timePixels = pixelTimers;
    run.cameraRays.resize(X.size());
    for (size_t p = 0; p < X.size(); ++p) run.cameraRays[p] = rayScale * std::max(0.0, X[p]);
    return run;
}

// One run of section 5: N_C(p) = k X(p), stochastically rounded, K iterations.
TimingRunMeasurement timingRun(const SceneGeometry& geometry, ThreadPool& pool, const RenderSettings& base,
                               const std::vector<double>& X, const TimingRunSettings& settings,
                               bool pixelTimers, const std::string& label, RunMonitor& monitor) {
    TimingRunMeasurement result;
    result.label = label;
    result.pixelTimers = pixelTimers;
    result.run.rayScale = rayScaleOf(X, settings.meanCameraRays, label);
    const RenderSettings run = runSettingsOf(base, X, result.run.rayScale, pixelTimers);
    BdpmRenderer renderer(geometry, run, pool);
    const std::vector<IterationRecord> records =
        renderIterations(renderer, 0, settings.iterations, label, monitor);
    if (records.empty()) throw InputError(label + ": interrupted before the first iteration");
    for (const IterationRecord& record : records) {
        result.run.cameraTime += record.cameraSeconds;
        result.run.mergeTime += record.mergeSeconds;
        result.run.lightTime += record.lightSeconds;
        result.cameraTimeSum.add(cameraTimeSumFromRun(record.cameraSeconds, result.run.rayScale, 1));
        result.mergeTimeSum.add(
            mergeTimeSumFromRun(record.mergeSeconds, result.run.rayScale, run.lightPathCount, 1));
    }
    result.run.lightPathCount = run.lightPathCount;
    result.run.iterationCount = static_cast<double>(records.size());
    const PixelAccumulators& pixels = renderer.accumulators();
    result.pixels.lightPathCount = run.lightPathCount;
    result.pixels.cameraSeconds = pixels.cameraSeconds;
    result.pixels.mergeSeconds = pixels.mergeSeconds;
    result.pixels.cameraPaths.assign(pixels.cameraPathCount.begin(), pixels.cameraPathCount.end());
    return result;
}

// The per-pixel timers of the A- and B-runs of one level, pooled.
PixelTimerTotals pooled(const TimingRunMeasurement& runA, const TimingRunMeasurement& runB) {
    PixelTimerTotals totals = runA.pixels;
    for (size_t p = 0; p < totals.cameraPaths.size(); ++p) {
        totals.cameraSeconds[p] += runB.pixels.cameraSeconds[p];
        totals.mergeSeconds[p] += runB.pixels.mergeSeconds[p];
        totals.cameraPaths[p] += runB.pixels.cameraPaths[p];
    }
    return totals;
}

std::vector<double> perIteration(const TimingRunMeasurement& measurement) {
    std::vector<double> paths = measurement.pixels.cameraPaths;
    for (double& value : paths) value /= measurement.run.iterationCount;
    return paths;
}

Json spreadJson(const RunningStats& stats) {
    Json spread = Json::object();
    spread[run_schema::key::kSpreadMean] = stats.mean();
    spread[run_schema::key::kSpreadStddev] = std::sqrt(stats.variance());
    spread[run_schema::key::kSpreadIterations] = stats.count();
    return spread;
}

// numerator / denominator key by key over the four hat sums, as "ratio_<key>".
void addRatios(Json& object, const TimingSums& numerator, const TimingSums& denominator) {
    using namespace run_schema::key;
    const std::string prefix = kRatioPrefix;
    object[prefix + kHatAtC] = numerator.hatAtC / denominator.hatAtC;
    object[prefix + kHatAtM] = numerator.hatAtM / denominator.hatAtM;
    object[prefix + kHatBtC] = numerator.hatBtC / denominator.hatBtC;
    object[prefix + kHatBtM] = numerator.hatBtM / denominator.hatBtM;
}

// The A- and B-runs at both levels, with or without per-pixel timers.
struct RunSet {
    TimingRunMeasurement a, b, aLow, bLow;
};

}  // namespace

std::vector<RenderSettings> timingRunSettings(const std::vector<double>& A, const std::vector<double>& B,
                                              const TimingRunSettings& settings) {
    std::vector<RenderSettings> runs;
    RenderSettings low = settings.base;
    low.lightPathCount = settings.lowLightPaths;
    for (const RenderSettings* level : {&settings.base, static_cast<const RenderSettings*>(&low)}) {
        if (level->lightPathCount == 0) continue;
        for (const std::vector<double>* X : {&A, &B})
            for (bool pixelTimers : {false, true})
                runs.push_back(runSettingsOf(
                    *level, *X, rayScaleOf(*X, settings.meanCameraRays, "timing runs"), pixelTimers));
    }
    return runs;
}

TimingMeasurement measureTimingSums(const SceneGeometry& geometry, ThreadPool& pool,
                                    const std::vector<double>& A, const std::vector<double>& B,
                                    const TimingRunSettings& settings, RunMonitor& monitor) {
    if (settings.iterations < 1) throw InputError("timing runs: iterations must be >= 1");
    if (!(settings.meanCameraRays > 0)) throw InputError("timing runs: the mean camera rays must be > 0");
    const bool twoLevels = settings.lowLightPaths > 0;
    if (twoLevels && settings.lowLightPaths >= settings.base.lightPathCount)
        throw InputError("timing runs: the low N_L must be below N_L");
    RenderSettings low = settings.base;
    low.lightPathCount = settings.lowLightPaths;

    // Each run without per-pixel timers is followed at once by its twin with them, so that a slow drift of
    // the machine's speed affects both alike and their ratio shows the timers' own cost.
    TimingMeasurement result;
    RunSet untimed, timed;
    const auto makePair = [&](const RenderSettings& level, const std::vector<double>& X,
                              const std::string& label, TimingRunMeasurement& withoutTimers,
                              TimingRunMeasurement& withTimers) {
        withoutTimers = timingRun(geometry, pool, level, X, settings, false, label, monitor);
        withTimers =
            timingRun(geometry, pool, level, X, settings, true, label + ", per-pixel timers", monitor);
        result.runs.push_back(withoutTimers);
        result.runs.push_back(withTimers);
    };
    makePair(settings.base, A, "timing A-run", untimed.a, timed.a);
    makePair(settings.base, B, "timing B-run", untimed.b, timed.b);
    if (twoLevels) {
        makePair(low, A, "timing A-run, low N_L", untimed.aLow, timed.aLow);
        makePair(low, B, "timing B-run, low N_L", untimed.bLow, timed.bLow);
    }
    const double Abar = clampedMean(A), Bbar = clampedMean(B);
    const auto recover = [&](const RunSet& set) {
        return twoLevels
                   ? recoverTimingSumsTwoLevels(set.a.run, set.aLow.run, set.b.run, set.bLow.run, Abar, Bbar)
                   : recoverTimingSums(set.a.run, set.b.run, Abar, Bbar);
    };

    // The time sums, from the runs without per-pixel timers.
    result.paperSums = recoverTimingSums(untimed.a.run, untimed.b.run, Abar, Bbar);
    result.sums = recover(untimed);
    if (twoLevels) {
        result.queryTimeA = splitQueryCost(untimed.a.run, untimed.aLow.run).queryTimeSum;
        result.queryTimeB = splitQueryCost(untimed.b.run, untimed.bLow.run).queryTimeSum;
    }
    result.cameraPathsA = perIteration(untimed.a);
    result.cameraPathsB = perIteration(untimed.b);
    result.rayScaleA = untimed.a.run.rayScale;
    result.rayScaleB = untimed.b.run.rayScale;
    result.spreadAtC = untimed.a.cameraTimeSum;
    result.spreadAtM = untimed.a.mergeTimeSum;
    result.spreadBtC = untimed.b.cameraTimeSum;
    result.spreadBtM = untimed.b.mergeTimeSum;

    // The maps t_C(p), t_M(p), from the twins with per-pixel timers.
    result.timedSums = recover(timed);
    result.pixelTimes = twoLevels
                            ? pixelTimesTwoLevels(pooled(timed.a, timed.b), pooled(timed.aLow, timed.bLow))
                            : pixelTimesOneLevel(pooled(timed.a, timed.b));
    result.mapSums = timingSumsOfMaps(A, B, result.pixelTimes, result.timedSums.tL);
    return result;
}

Json timingMeasurementJson(const TimingMeasurement& measurement, const TimingRunSettings& settings) {
    using namespace run_schema::key;
    Json summary = Json::object();
    summary[kLightPaths] = settings.base.lightPathCount;
    summary[kIterationsPerRun] = settings.iterations;
    summary[kRayScaleA] = measurement.rayScaleA;
    summary[kRayScaleB] = measurement.rayScaleB;
    addTimingSums(summary, measurement.sums);
    summary[kLightPathsLow] = settings.lowLightPaths;
    summary[kQueryTime][kHatAq] = measurement.queryTimeA;
    summary[kQueryTime][kHatBq] = measurement.queryTimeB;
    addTimingSums(summary[kPaperSingleLevel], measurement.paperSums);
    summary[kSpread][kHatAtC] = spreadJson(measurement.spreadAtC);
    summary[kSpread][kHatAtM] = spreadJson(measurement.spreadAtM);
    summary[kSpread][kHatBtC] = spreadJson(measurement.spreadBtC);
    summary[kSpread][kHatBtM] = spreadJson(measurement.spreadBtM);
    Json& timed = summary[kPixelTimerRuns];
    addTimingSums(timed, measurement.timedSums);
    addRatios(timed[kTimerOverhead], measurement.timedSums, measurement.sums);
    Json& direct = summary[kDirectSums];
    addTimingSums(direct, measurement.mapSums);
    addRatios(direct, measurement.mapSums, measurement.timedSums);
    return summary;
}

Json measuredOnJson(const Ranks& ranks) {
    using namespace run_schema::key;
    const std::string host = Ranks::host();
    Json on = Json::object();
    on[kHost] = host;
    on[kRank] = ranks.rank();
    on[kRanks] = ranks.size();
    on[kNote] = "measured per rank: MPI rank " + std::to_string(ranks.rank()) + " of " +
                std::to_string(ranks.size()) + " made every timing run on " + host +
                ", beside whatever else ran there; the times belong to that machine, so measure again on the "
                "machine that will render (V, B, C travel, times do not: paper_notes.md section 7)";
    return on;
}

std::optional<Json> timingRanksJson(const Json& mine, const Ranks& ranks) {
    using namespace run_schema::key;
    const std::vector<std::string> summaries = ranks.gather(mine.dump(0));
    if (!ranks.isRoot()) return std::nullopt;
    Json index = Json::object();
    index[kCommand] = "timing";
    index[kRanks] = ranks.size();
    index[kNote] =
        "measured per rank: each rank made every timing run on its own machine and wrote its own "
        "timing.json; the sums are not combined, since they belong to the machine that measured them: use "
        "the rank of a machine like the one that will render, or measure there";
    Json list = Json::array();
    for (int rank = 0; rank < ranks.size(); ++rank) {
        const Json summary = parseJsonText(summaries[static_cast<size_t>(rank)],
                                           "the timing.json of MPI rank " + std::to_string(rank));
        Json entry = Json::object();
        entry[kRank] = rank;
        entry[kHost] = summary.at(kMeasuredOn).at(kHost);
        entry[kFolder] = run_schema::file::rankFolder(rank);
        addTimingSums(entry,
                      timingSumsFromJson(summary, "the timing.json of MPI rank " + std::to_string(rank)));
        list.push(entry);
    }
    index[kPerRank] = list;
    return index;
}

}  // namespace bdpm
