// The runs of `bdpm timing` (ref/render/timing_runs.h) and the render loop they share with every command.
// Times are not checked here (speed belongs to benchmarks): what is checked is which runs are made, with
// which rays and which clocks, and how their results are combined.
#include <catch2/catch.hpp>
#include <set>
#include <string>
#include <vector>

#include "ref/core/error.h"
#include "ref/io/run_schema.h"
#include "ref/optimiser/ray_rounding.h"
#include "ref/render/timing_runs.h"
#include "tests/render_test_support.h"

using namespace bdpm;
using namespace bdpm::test;

namespace {

// Counts the calls, and stops a run after `stopAfter` iterations (never when negative).
class CountingMonitor : public RunMonitor {
public:
    explicit CountingMonitor(long long stopAfter = -1) : stopAfter_(stopAfter) {}
    void begin(const std::string& label, long long total) override {
        labels.push_back(label);
        totals.push_back(total);
    }
    bool advance(long long done) override { return stopAfter_ < 0 || done < stopAfter_; }
    void end(long long done) override { ends.push_back(done); }

    std::vector<std::string> labels;
    std::vector<long long> totals, ends;

private:
    long long stopAfter_;
};

struct Maps {
    std::vector<double> A, B;
};

// Coefficient maps with zeros and a negative estimate (clamped to 0 by the runs).
Maps testMaps(int pixels) {
    Maps maps;
    for (int p = 0; p < pixels; ++p) {
        maps.A.push_back(1.0 + p % 3);
        maps.B.push_back(p % 4 == 0 ? -0.5 : 0.25 * (p % 2));
    }
    return maps;
}

// The closed box at 8x6 with its coefficient maps.
struct Setup {
    Scene scene = loadScene("box_closed.scene", 8, 6);
    SceneGeometry geometry{scene};
    Maps maps = testMaps(scene.pixelCount());
};

bool allZero(const std::vector<double>& values) {
    for (double value : values)
        if (value != 0) return false;
    return true;
}

double sumOf(const std::vector<double>& values) {
    double sum = 0;
    for (double value : values) sum += value;
    return sum;
}

}  // namespace

TEST_CASE("render loop: a monitor sees every run and stops it between iterations", "[render][timing]") {
    const Setup setup;
    ThreadPool pool(1);
    BdpmRenderer renderer(setup.geometry, uniformSettings(setup.scene, 50, 1, 0.05, 1, 3), pool);
    CountingMonitor monitor(2);
    int after = 0;
    const std::vector<IterationRecord> records =
        renderIterations(renderer, 5, 10, "loop", monitor, nullptr, [&](const IterationRecord&) { ++after; });
    REQUIRE(records.size() == 2);
    CHECK(records[0].iteration == 5);
    CHECK(records[1].iteration == 6);
    CHECK(after == 2);
    CHECK(monitor.labels == std::vector<std::string>{"loop"});
    CHECK(monitor.totals == std::vector<long long>{10});
    CHECK(monitor.ends == std::vector<long long>{2});
}

TEST_CASE("timing runs: sums from runs without per-pixel timers, maps from the same runs with them",
          "[render][timing]") {
    const Setup setup;
    const Scene& scene = setup.scene;
    const SceneGeometry& geometry = setup.geometry;
    const Maps& maps = setup.maps;
    ThreadPool pool(2);
    TimingRunSettings settings;
    settings.base = uniformSettings(scene, 400, 1, 0.05, 1, 11);
    settings.meanCameraRays = 3;
    settings.iterations = 2;
    settings.lowLightPaths = 40;
    CountingMonitor monitor;
    const TimingMeasurement measurement =
        measureTimingSums(geometry, pool, maps.A, maps.B, settings, monitor);

    // A and B at both N_L, each without and then at once with per-pixel timers.
    REQUIRE(measurement.runs.size() == 8);
    CHECK(monitor.labels.size() == 8);
    for (size_t k = 0; k < 8; ++k) {
        const TimingRunMeasurement& run = measurement.runs[k];
        INFO("run " << run.label);
        CHECK(run.pixelTimers == (k % 2 == 1));
        CHECK(run.run.iterationCount == 2);
        CHECK(run.run.lightPathCount == (k < 4 ? 400 : 40));
        // Without per-pixel timers no pixel clock ran: the totals carry no timer overhead.
        if (!run.pixelTimers) {
            CHECK(allZero(run.pixels.cameraSeconds));
            CHECK(allZero(run.pixels.mergeSeconds));
        } else {
            CHECK(sumOf(run.pixels.cameraSeconds) > 0);
            // The timed twin has the same random numbers, hence exactly the same camera paths.
            CHECK(run.pixels.cameraPaths == measurement.runs[k - 1].pixels.cameraPaths);
        }
    }
    // N_C(p) = k X(p) with k = mean rays / mean(max(X, 0)), stochastically rounded per iteration.
    double Abar = 0;
    for (double a : maps.A) Abar += a / maps.A.size();
    const double kA = settings.meanCameraRays / Abar;
    CHECK(measurement.runs[0].run.rayScale == Approx(kA).epsilon(1e-15));
    CHECK(measurement.rayScaleA == measurement.runs[0].run.rayScale);
    CHECK(measurement.spreadAtC.count() == 2);
    for (int p = 0; p < scene.pixelCount(); ++p) {
        double expected = 0;
        for (int k = 0; k < 2; ++k)
            expected += stochasticRound(kA * maps.A[p], settings.base.seed, k, p) / 2.0;
        REQUIRE(measurement.cameraPathsA[p] == expected);
    }
    CHECK_NOTHROW(validateTimingSums(measurement.sums));
    CHECK(measurement.sums.Abar == Approx(Abar));
    CHECK(measurement.paperSums.hatAtC > 0);
    CHECK(measurement.pixelTimes.cameraTime.size() == static_cast<size_t>(scene.pixelCount()));
    // The maps' sums are those of timingSumsOfMaps over the maps, with the timed runs' t_L.
    const TimingSums mapSums =
        timingSumsOfMaps(maps.A, maps.B, measurement.pixelTimes, measurement.timedSums.tL);
    CHECK(measurement.mapSums.hatAtC == mapSums.hatAtC);
    CHECK(measurement.mapSums.hatBtM == mapSums.hatBtM);

    // timing.json's measurement: every schema key but those the command adds (its own inputs).
    const Json summary = timingMeasurementJson(measurement, settings);
    std::set<std::string> expected;
    for (const std::string& name : run_schema::timingJsonKeys()) expected.insert(name);
    namespace key = run_schema::key;
    for (const char* name : {key::kCommand, key::kCoeffs, key::kScene, key::kADefinition, key::kSmooth,
                             key::kSmoothTolerance, key::kMemory})
        expected.erase(name);
    std::set<std::string> written;
    for (const auto& entry : summary.members()) written.insert(entry.first);
    CHECK(written == expected);
    CHECK(summary.at(key::kLightPathsLow).integer() == 40);
    CHECK(summary.at(key::kPixelTimerRuns).contains(key::kTimerOverhead));
}

TEST_CASE("timing runs: the paper's single pair, and refused settings", "[render][timing]") {
    const Setup setup;
    const SceneGeometry& geometry = setup.geometry;
    const Maps& maps = setup.maps;
    ThreadPool pool(1);
    TimingRunSettings settings;
    settings.base = uniformSettings(setup.scene, 100, 1, 0.05, 1, 2);
    settings.iterations = 1;
    RunMonitor quiet;
    const TimingMeasurement single = measureTimingSums(geometry, pool, maps.A, maps.B, settings, quiet);
    CHECK(single.runs.size() == 4);
    CHECK(single.sums.hatAtC == single.paperSums.hatAtC);
    CHECK(single.sums.hatBtM == single.paperSums.hatBtM);
    CHECK(single.queryTimeA == 0);

    CHECK_THROWS_AS(
        measureTimingSums(geometry, pool, std::vector<double>(maps.A.size(), -1.0), maps.B, settings, quiet),
        InputError);
    TimingRunSettings lowTooHigh = settings;
    lowTooHigh.lowLightPaths = 100;
    CHECK_THROWS_AS(measureTimingSums(geometry, pool, maps.A, maps.B, lowTooHigh, quiet), InputError);
    // Stopped (Ctrl-C) before a run's first iteration: no sum can be formed.
    CountingMonitor stopAtOnce(0);
    CHECK_THROWS_AS(measureTimingSums(geometry, pool, maps.A, maps.B, settings, stopAtOnce), InputError);
}
